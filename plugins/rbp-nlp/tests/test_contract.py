"""The NLP translator against rbplatform's shared translator contract (``rbplatform.testing``).

It needs stanza's English models, found as ``conftest.py`` finds them: ``$RBP_STANZA_DIR``, else
``../shared/models/stanza-en``; without them the tests skip.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

from rbplatform.testing import TranslatorContract

SHARED_MODELS = Path(__file__).resolve().parents[3] / ".." / "shared" / "models" / "stanza-en"


class TestNLPTranslator(TranslatorContract):
    plugin = "nlp"
    fluents = "babyai"
    sentences = (
        ("go to the red ball", "F at_red_ball"),
        ("pick up a blue key, then go to the red door", "F(picked_up_blue_key & F at_red_door)"),
        ("go to a box and immediately open it", "F(at_box & X opened_box)"),
        (
            "pick up a key and keep it until you reach a box, then drop it",
            "F(picked_up_key & (carrying_key U (at_box & F !carrying_key)))",
        ),
        ("grab the grey key", "F picked_up_grey_key"),
        ("go to the gray crate", "F at_grey_box"),
    )
    untranslatable = ("pick up the big ball", "pick it up")

    @classmethod
    def translator_options(cls) -> dict[str, Any]:
        directory = os.environ.get("RBP_STANZA_DIR") or (SHARED_MODELS if SHARED_MODELS.is_dir() else None)
        if directory is None:
            pytest.skip(
                "no stanza models: set RBP_STANZA_DIR (the Makefile points it at ../shared/models/stanza-en)"
            )
        return {"model_dir": str(Path(directory).resolve())}
