"""The meaning of each rule: exact formulas (the logic core's printer) and the derivation shown to people."""

import pytest

from rbplatform.logic import parse
from rbplatform.translate import Translation


@pytest.mark.parametrize(
    ("sentence", "formula"),
    [
        # Clause: state fluent for go-to, event fluents where the verifier checks an action
        ("go to the red ball", "F at_red_ball"),
        ("go to a door", "F at_door"),
        ("pick up the red object", "F picked_up_red_object"),
        ("pick up a key", "F picked_up_key"),
        ("open the door on your left", "F opened_door_left"),
        ("open a yellow door in front of you", "F opened_yellow_door_front"),
        ("go to the green box behind you", "F at_green_box_behind"),
        ("go to the ball on your right", "F at_ball_right"),
        # a drop never counts at the first step the verifier checks the clause
        ("put the red ball next to the blue key", "X F put_red_ball_next_to_blue_key"),
        ("put a key on your left next to a door", "X F put_key_left_next_to_door"),
        # Sent1: both, in either order
        ("go to a key and open the red door", "F at_key & F opened_red_door"),
        ("go to a key and go to a key", "F at_key"),
        # Sent: A, then B = A completes, B at that step or later; "B after you A" is the same
        ("open the purple door, then open the red door", "F (opened_purple_door & F opened_red_door)"),
        ("open the purple door after you open the red door", "F (opened_red_door & F opened_purple_door)"),
        ("go to a ball, then put a box next to a key", "F (at_ball & X F put_box_next_to_key)"),
        # "A and B, then C": both before C
        (
            "pick up a ball and go to a box, then open a door",
            "F (picked_up_ball & F opened_door) & F (at_box & F opened_door)",
        ),
        (
            "open a door after you pick up a ball and go to a box",
            "F (picked_up_ball & F opened_door) & F (at_box & F opened_door)",
        ),
        (
            "go to a ball and go to a box, then go to a key and go to a door",
            "F (at_ball & (F at_key & F at_door)) & F (at_box & (F at_key & F at_door))",
        ),
    ],
)
def test_meaning(cfg, babyai, sentence, formula):
    t = cfg.translate(sentence, babyai)
    assert isinstance(t, Translation)
    assert t.formula is parse(formula)
    assert len(t.readings) == 1 and t.readings[0].score == 1.0


def test_article_does_not_change_the_meaning(cfg, babyai):
    assert (
        cfg.translate("go to a red ball", babyai).formula
        is cfg.translate("go to the red ball", babyai).formula
    )


def test_translation_fields(cfg, babyai):
    t = cfg.translate(
        "put the red box next to a grey door and open a purple door after you pick up a key", babyai
    )
    assert t.translator == "cfg"
    assert t.atoms == ["opened_purple_door", "picked_up_key", "put_red_box_next_to_grey_door"]
    d = t.as_dict()
    assert d["formula"] == str(t.formula) and parse(d["formula"]) is t.formula
    assert d["readings"] == [{"formula": d["formula"], "score": 1.0}]


def test_derivation_is_the_annotated_parse_tree(cfg, babyai):
    t = cfg.translate("pick up a ball and go to the box on your left, then open a door", babyai)
    expected = [  # (node and its words, its meaning, note); meanings print as the logic core prints them
        (
            "Sent -> before 'pick up a ball and go to the box on your left, then open a door'",
            "F (picked_up_ball & F opened_door) & F (at_box_left & F opened_door)",
            "",
        ),
        (
            "  Sent1 -> both 'pick up a ball and go to the box on your left'",
            "F picked_up_ball & F at_box_left",
            "  (completes first)",
        ),
        ("    Clause -> pick_up 'pick up a ball'", "picked_up_ball", ""),
        ("      Descr -> descr_not_door 'a ball'", "ball", ""),
        ("    Clause -> go_to 'go to the box on your left'", "at_box_left", ""),
        ("      Descr -> descr_not_door 'the box on your left'", "box_left", ""),
        ("  Sent1 -> one 'open a door'", "F opened_door", "  (completes second)"),
        ("    Clause -> open 'open a door'", "opened_door", ""),
        ("      Descr -> descr_door 'a door'", "door", ""),
    ]
    assert t.derivation == tuple(f"{node} ⇒ {parse(meaning)}{note}" for node, meaning, note in expected)


def test_derivation_keeps_the_words_as_written(cfg, babyai):
    t = cfg.translate("Go to THE Red Ball", babyai)
    assert t.derivation[0] == f"Sent -> single 'Go to THE Red Ball' ⇒ {parse('F at_red_ball')}"


def test_factory_rejects_options():
    from rbp_cfg import CfgTranslator

    with pytest.raises(TypeError, match="takes no options"):
        CfgTranslator(beam=3)
