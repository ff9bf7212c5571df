"""Referring expressions found, grounded and lifted out (``rbplatform.referents``), for plain and object
vocabularies, and lifted formulas put back."""

from __future__ import annotations

import pytest

from rbplatform import plugins
from rbplatform.logic import parse
from rbplatform.referents import (
    find_referents,
    lift,
    lift_formula,
    lower,
    placeholder_vocabulary,
    unresolved_error,
)
from rbplatform.vocabulary import Vocabulary

CLEANUP = Vocabulary.from_mapping(
    {
        "red_room": ["red room", "pink room"],
        "blue_room": ["blue room", "purple room"],
        "blue_room_with_chair": ["blue room with chair"],
        "landmark_1": ["landmark 1"],
    }
)


@pytest.fixture(scope="module")
def babyai():
    return plugins.load("fluents", "babyai").vocabulary()


@pytest.mark.parametrize(
    ("sentence", "lifted", "grounded"),
    [
        ("go to the pink room", "go to A", ["red_room"]),
        ("go to blue avoiding red", "go to A avoiding B", ["blue_room", "red_room"]),
        ("enter the blue room with chair", "enter A", ["blue_room_with_chair"]),
        ("reach landmark one, then the purple room", "reach A, then B", ["landmark_1", "blue_room"]),
        ("go to the room", "go to the room", []),  # a word every proposition shares names none
        ("red, then blue, then red again", "A, then B, then A again", ["red_room", "blue_room"]),
    ],
)
def test_propositions_are_named_by_the_words_that_tell_them_apart(sentence, lifted, grounded):
    out = lift(sentence, CLEANUP)
    assert out.text == lifted
    assert list(out.placeholders.values()) == grounded


def test_a_partial_name_prefers_the_proposition_it_covers_best_and_keeps_the_score():
    (blue,) = find_referents("go to blue", CLEANUP)
    assert (blue.value, blue.words, blue.kind) == ("blue_room", "blue", "atom")
    assert blue.score == pytest.approx(1 / 2)


@pytest.mark.parametrize(
    ("sentence", "lifted", "objects"),
    [
        ("put the purple key next to the purple ball", "put A next to B", ["purple_key", "purple_ball"]),
        (
            "go to the red ball on your left, then pick up a key",
            "go to A, then pick up B",
            ["red_ball_left", "key"],
        ),
        ("open the door in front of you", "open A", ["door_front"]),
        (
            "pick up the grey box behind you and the blue boxes",
            "pick up A and B",
            ["grey_box_behind", "blue_box"],
        ),
        ("go to the box, then open the box", "go to A, then open A", ["box"]),
    ],
)
def test_objects_are_colour_type_and_location(babyai, sentence, lifted, objects):
    out = lift(sentence, babyai)
    assert (out.text, list(out.placeholders.values()), out.kind) == (lifted, objects, "object")


def test_a_lifted_formula_goes_back_to_the_domain_and_an_example_lifts_only_whole(babyai):
    out = lift("put the purple key next to the purple ball, then go to a box", babyai)
    gold = parse("F(put_purple_key_next_to_purple_ball & F at_box)")
    lifted = lift_formula(gold, out, babyai)
    assert str(lifted) == "F(put_a_next_to_b & F at_c)"
    assert lower(lifted, out) is gold
    assert lift_formula(parse("F at_red_ball"), out, babyai) is None  # an object the sentence does not name
    domain = placeholder_vocabulary(out, babyai)
    assert all(a in domain for a in lifted.atoms) and "at_red_ball" not in domain
    rooms = lift("go to the pink room", CLEANUP)
    assert lift_formula(parse("F red_room & G !blue_room"), rooms, CLEANUP) is None
    assert str(lower(parse("F a & G !a"), rooms)) == "F red_room & G !red_room"


def test_words_that_fit_several_groundings_or_none_are_unresolved_not_guessed(babyai):
    chairs = Vocabulary.from_mapping({"red_room_with_chair": "red room with chair", "blue_room": "blue room",
                                      "green_room_with_chair": "green room with chair"})  # fmt: skip
    out = lift("bring the chair to the blue room", chairs)
    assert out.text == "bring the chair to A"
    (chair,) = out.unresolved
    assert (chair.words, chair.value, chair.alternatives) == (
        "the chair",
        None,
        ("green_room_with_chair", "red_room_with_chair"),
    )
    error = unresolved_error(out.text, chair, chairs)
    assert "'the chair' means: green_room_with_chair or red_room_with_chair" in str(error) and error.span == (
        6,
        15,
    )
    big = lift("go to the big red box and the key", babyai)
    assert big.text == "go to the big red box and A" and big.unresolved[0].alternatives == ("red_box",)
    assert "the closest object: red_box" in str(unresolved_error(big.text, big.unresolved[0], babyai))
    assert not lift("go to the red box", babyai).unresolved


@pytest.mark.parametrize(
    ("sentence", "lifted", "objects"),
    [
        (
            "pick up the key to the left of the red door and put it next to the box between the two balls",
            "pick up A and put it next to B",
            ["key::isleftof(red_door)", "box::isbetween(ball,ball)"],
        ),
        (
            "go to the ball to the left of the box behind the red key",
            "go to A",
            ["ball::isleftof(box::isbehind(red_key))"],
        ),
        ("go to the box that is below the red ball", "go to A", ["box::isbelow(red_ball)"]),
        (
            "pick up the green ball between the box and the key",
            "pick up A",
            ["green_ball::isbetween(box,key)"],
        ),
        (
            "go to the ball in front of you, then the box in front of the door",
            "go to A, then B",
            ["ball_front", "box::isinfrontof(door)"],
        ),
    ],
)
def test_a_referent_takes_its_spatial_relations_along(babyai, sentence, lifted, objects):
    out = lift(sentence, babyai)
    assert (out.text, list(out.placeholders.values())) == (lifted, objects)


def test_a_lifted_formula_over_related_objects_lowers_to_descriptor_atoms(babyai):
    out = lift(
        "pick up the key to the left of the red door, then put it next to the box between two balls", babyai
    )
    assert out.placeholders == {"a": "key::isleftof(red_door)", "b": "box::isbetween(ball,ball)"}
    lowered = lower(parse("F(picked_up_a & X F put_a_next_to_b)"), out, babyai)
    assert str(lowered) == (
        "F(picked_up[key::isleftof(red_door)]"
        " & X F put_next_to[key::isleftof(red_door),box::isbetween(ball,ball)])"
    )
    gold = parse("F at[key::isleftof(red_door)] & G !at_box")
    assert str(
        lift_formula(gold, lift("go to the key left of the red door and avoid the box", babyai), babyai)
    ) == ("F at_a & G !at_b")
