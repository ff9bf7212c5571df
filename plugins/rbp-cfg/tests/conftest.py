"""A BabyAI-like object vocabulary built from the contract alone (the plugin's tests need no other plugin)."""

import pytest

from rbplatform.vocabulary import ObjectVocabulary

TEMPLATES = {
    "at": "at_{0}",
    "carrying": "carrying_{0}",
    "open": "open_{0}",
    "next_to": "{0}_next_to_{1}",
    "picked_up": "picked_up_{0}",
    "opened": "opened_{0}",
    "put_next_to": "put_{0}_next_to_{1}",
}


@pytest.fixture(scope="session")
def babyai() -> ObjectVocabulary:
    return ObjectVocabulary(
        name="babyai",
        colors=("red", "green", "blue", "purple", "yellow", "grey"),
        types=("ball", "box", "key", "door", "object"),
        locations=("left", "right", "front", "behind"),
        templates=TEMPLATES,
    )


@pytest.fixture(scope="session")
def cfg():
    from rbp_cfg import CfgTranslator

    return CfgTranslator()
