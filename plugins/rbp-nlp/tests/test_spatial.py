"""Spatial relations between noun phrases become composable referent descriptors (BabyAI)."""

from __future__ import annotations

from pathlib import Path

import pytest

from rbplatform.translator_eval import evaluate_translator, load_dataset
from rbplatform.vocabulary import Vocabulary

from .test_pipeline import assert_means

DATA = Path(__file__).resolve().parents[3] / "data" / "eval"

CRD = [
    (
        "pick up the key to the left of the red door and put it next to the box between the two balls",
        "F(picked_up[key::isleftof(red_door)]"
        " & X F put_next_to[key::isleftof(red_door),box::isbetween(ball,ball)])",
    ),
    # a chain: the subject of "behind" is the landmark of "to the left of"
    (
        "go to the ball to the left of the box behind the red key",
        "F at[ball::isleftof(box::isbehind(red_key))]",
    ),
    # a relative clause, and a landmark that is a pronoun
    ("go to the box that is below the red ball", "F at[box::isbelow(red_ball)]"),
    (
        "go to the red key, then pick up the ball to the left of it",
        "F(at_red_key & F picked_up[ball::isleftof(red_key)])",
    ),
    ("never go to the box behind the red door", "G !at[box::isbehind(red_door)]"),
    # "on the left" is still BabyAI's location; "on the left of X" is a relation
    ("go to the ball on the left", "F at_ball_left"),
    ("go to the ball on the left of the box", "F at[ball::isleftof(box)]"),
    ("pick up the key behind you", "F picked_up_key_behind"),
    # where the agent itself goes: a spatial atom, for bolts
    ("never go between the two doors", "G !agent::isbetween(door,door)"),
    ("stay between the two boxes until you pick up the key", "agent::isbetween(box,box) U picked_up_key"),
    (
        "go to the red ball and never pass between the two doors",
        "F at_red_ball & G !agent::isbetween(door,door)",
    ),
]


@pytest.mark.parametrize(("sentence", "expected"), CRD)
def test_spatial_relations_become_descriptors(translator, babyai, sentence, expected):
    assert_means(translator, babyai, sentence, expected)


def test_a_domain_without_comparators_keeps_its_reading(translator):
    rooms = Vocabulary.from_mapping({"red_room": "red room", "blue_room": "blue room"})
    t = translator.translate("go to the red room behind the blue room", rooms)
    assert "::" not in str(t.formula)


@pytest.mark.parametrize(("split", "at_least"), [("dev", 0.95), ("heldout", 0.9)])
def test_the_descriptor_set(translator, babyai, split, at_least):
    """``data/eval/crd_<split>.jsonl`` (72 instructions, 42 dev / 30 held-out): 42/42 and 30/30 when
    measured; the bound leaves room for a changed model, not for a broken rule."""
    report = evaluate_translator(translator, load_dataset(DATA / f"crd_{split}.jsonl"), babyai, warm_up=False)
    assert report.accuracy >= at_least, report.failures[:5]
