"""The CFG translator against rbplatform's shared translator contract (``rbplatform.testing``)."""

from __future__ import annotations

import pytest

from rbplatform.testing import TranslatorContract
from rbplatform.vocabulary import ObjectVocabulary


class TestCfgTranslator(TranslatorContract):
    plugin = "cfg"

    @pytest.fixture(scope="class")
    def domain(self, babyai: ObjectVocabulary) -> ObjectVocabulary:
        """The BabyAI domain of conftest.py, built from the contract alone: no other plugin is needed."""
        return babyai

    sentences = (
        ("go to the red ball", "F at_red_ball"),
        ("open the door on your left", "F opened_door_left"),
        ("put the red ball next to the blue key", "X F put_red_ball_next_to_blue_key"),
        ("go to a key and open the red door", "F at_key & F opened_red_door"),
        ("open the purple door after you open the red door", "F(opened_red_door & F opened_purple_door)"),
        (
            "pick up a ball and go to a box, then open a door",
            "F(picked_up_ball & F opened_door) & F(at_box & F opened_door)",
        ),
        ("Go  To The RED ball ,then open a door", "F(at_red_ball & F opened_door)"),
    )
    untranslatable = (
        "fetch the ball",
        "pick up the red door",
        "open the red ball",
        "go to the redball",
        "go to a ball and open a door and open a door",
    )
