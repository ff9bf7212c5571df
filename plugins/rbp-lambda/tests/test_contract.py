"""The λ-calculus translator against rbplatform's shared translator contract (``rbplatform.testing``)."""

from __future__ import annotations

from rbplatform.testing import TranslatorContract


class TestLambdaTranslator(TranslatorContract):
    plugin = "lambda"
    fluents = "babyai"
    sentences = (
        ("go to a box and immediately open it", "F(at_box & X opened_box)"),
        (
            "pick up a key and keep it until you reach a box, then drop it",
            "F(picked_up_key & (carrying_key U (at_box & F !carrying_key)))",
        ),
        ("go to a grey ball and then reach a grey key", "F(at_grey_ball & F at_grey_key)"),
        ("never go to the red door", "G !at_red_door"),
        ("whenever you are at a door, open it", "G(at_door -> F opened_door)"),
        ("go to the red key, then pick it up", "F(at_red_key & F picked_up_red_key)"),
        ("put the ball in front of you next to a grey box", "X F put_ball_front_next_to_grey_box"),
        ("go to the ball or go to the box", "F at_ball | F at_box"),
    )
    untranslatable = ("pick it up", "go to the red bal", "go to the ball the box", "the red ball")
