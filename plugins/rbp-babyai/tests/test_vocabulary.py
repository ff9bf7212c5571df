"""The BabyAI vocabulary: atoms parsed into predicates and object descriptions, and read in English."""

from __future__ import annotations

import pytest

from rbp_babyai.vocabulary import VOCABULARY, parse_atom
from rbplatform.logic import compile_dfa
from rbplatform.logic.render import explain
from rbplatform.vocabulary import ObjectDescription, UnknownAtomError


@pytest.mark.parametrize(
    ("atom", "english"),
    [
        ("at_red_ball", "be at the red ball"),
        ("carrying_key", "be carrying the key"),
        ("open_blue_door", "have the blue door open"),
        ("opened_door_left", "have opened the door on the left"),
        ("picked_up_grey_box", "have picked up the grey box"),
        ("put_ball_next_to_grey_box", "have put the ball next to the grey box"),
        ("ball_next_to_key", "have the ball next to the key"),
        ("red_room", "make red room true"),
    ],
)
def test_atoms_read_in_english(atom, english):
    assert VOCABULARY.describe(atom) == english


def test_every_split_of_a_two_object_atom_is_tried():
    atom = parse_atom("put_key_left_next_to_blue_door")
    assert atom.predicate == "put_next_to"
    assert atom.objects == (ObjectDescription("key", loc="left"), ObjectDescription("door", "blue"))
    assert parse_atom("ball_next_to_key").predicate == "next_to"
    with pytest.raises(UnknownAtomError, match="did you mean"):
        parse_atom("at_red_bal")


def test_a_dfa_explained_in_babyai_english():
    dfa = compile_dfa("F(at_blue_box & !carrying_key & F open_red_door)")
    assert explain(dfa, VOCABULARY.describe) == (
        "I should be at the blue box and not be carrying the key, then have the red door open."
    )
