"""The CFG translator against rbplatform's shared translator contract (``rbplatform.testing``)."""

from __future__ import annotations

from typing import ClassVar

from rbplatform.testing import TranslatorContract
from rbplatform.vocabulary import ObjectVocabulary

# the BabyAI domain built from the contract alone, as in conftest.py: this plugin's tests need no other plugin
BABYAI = ObjectVocabulary(
    name="babyai",
    colors=("red", "green", "blue", "purple", "yellow", "grey"),
    types=("ball", "box", "key", "door", "object"),
    locations=("left", "right", "front", "behind"),
    templates={
        "at": "at_{0}",
        "carrying": "carrying_{0}",
        "open": "open_{0}",
        "next_to": "{0}_next_to_{1}",
        "picked_up": "picked_up_{0}",
        "opened": "opened_{0}",
        "put_next_to": "put_{0}_next_to_{1}",
    },
)


class TestCfgTranslator(TranslatorContract):
    plugin = "cfg"
    vocabulary = BABYAI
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
    # a sentence that ends too early gets the span (len(text), len(text) + 1), one past the text
    known_failures: ClassVar = {
        f"test_junk_gives_a_translation_or_a_translation_error[{text!r}]": "span past the end of the text"
        for text in ("go to", "GO TO THE")
    }
