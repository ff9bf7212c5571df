"""The pipeline on key sentences: each translation must be DFA-equivalent to the expected formula."""

from __future__ import annotations

import time

import pytest

from rbplatform.translate import TranslationError
from rbplatform.translator_eval import compare


def assert_means(translator, vocabulary, sentence: str, expected: str) -> None:
    translation = translator.translate(sentence, vocabulary)
    same, trace, side = compare(expected, str(translation.formula))
    assert same, (
        f"{sentence!r} -> {translation.formula}, expected {expected}; they differ on {trace} "
        f"(accepted by the {side} only)\n" + "\n".join(translation.derivation)
    )


BABYAI = [
    ("go to the red ball", "F at_red_ball"),
    ("pick up a blue key, then go to the red door", "F(picked_up_blue_key & F at_red_door)"),
    ("open a door and pick up the key in front of you", "F opened_door & F picked_up_key_front"),
    (
        "put the red ball next to the green box after you open the door on your left",
        "F(opened_door_left & X F put_red_ball_next_to_green_box)",
    ),
    ("go to a box and immediately open it", "F(at_box & X opened_box)"),
    (
        "pick up a key and keep it until you reach a box, then drop it",
        "F(picked_up_key & (carrying_key U (at_box & F !carrying_key)))",
    ),
    ("pick up the ball, then put it next to the red box", "F(picked_up_ball & X F put_ball_next_to_red_box)"),
    ("go to the box next to the key", "F(at_box & box_next_to_key)"),
    ("grab the grey key", "F picked_up_grey_key"),  # a WordNet/VerbNet synonym of "pick up"
    ("go to the gray crate", "F at_grey_box"),  # colour and noun synonyms
]

ROOMS = [
    # sequences
    ("go to the red room, then go to the blue room", "F(red_room & F blue_room)"),
    ("go to the red room. after that, go to the blue room", "F(red_room & F blue_room)"),
    ("go to the blue room. before that, go to the red room", "F(red_room & F blue_room)"),
    (
        "go to the red room, then the green room, and finally the blue room",
        "F(red_room & F(green_room & F blue_room))",
    ),
    ("go through the blue room to the green room", "F(blue_room & F green_room)"),
    # until, while, unless, any order, either/or
    ("stay in the red room until you see the blue room", "red_room U blue_room"),
    ("go to the red room while avoiding the yellow room", "F red_room & G !yellow_room"),
    (
        "avoid the yellow room unless you are in the green room",
        "(!yellow_room U green_room) | G !yellow_room",
    ),
    ("go to the red room and the blue room in any order", "F red_room & F blue_room"),
    ("go to either the red room or the blue room", "F(red_room | blue_room)"),
    (
        "go through the red or yellow room to get to the green room",
        "F((red_room | yellow_room) & F green_room)",
    ),
    # negation
    ("never go to the yellow room", "G !yellow_room"),
    ("do not enter the yellow room", "G !yellow_room"),
    ("go to the blue room without entering the yellow room", "F blue_room & G !yellow_room"),
    ("go to the green room but avoid the blue room", "F green_room & G !blue_room"),
    ("keep out of the yellow room until you reach the green room", "!yellow_room U green_room"),
    ("do not go to the blue room until you have visited the red room", "!blue_room U red_room"),
    ("go through the room that is not yellow to the green room", "F green_room & G !yellow_room"),
    # always, counting
    ("always stay on the first floor", "G first_floor"),
    ("visit landmark 1 at least twice", "F(landmark_1 & F(!landmark_1 & F landmark_1))"),
    ("visit the first landmark at most once", "!F(landmark_1 & F(!landmark_1 & F landmark_1))"),
    (
        "go to the blue room only after visiting the red room",
        "F(red_room & F blue_room) & (!blue_room U red_room)",
    ),
    # triggers, immediacy
    ("whenever you enter the red room, go to the green room", "G(red_room -> F green_room)"),
    ("go to the red room and immediately go to the blue room", "F(red_room & X blue_room)"),
    # pronouns, caused motion
    ("go to the red room and then go there again", "F(red_room & F(!red_room & F red_room))"),
    ("go to the red room and push the chair into the blue room", "F(red_room & F blue_room_with_chair)"),
]

# crowd-written commands: no punctuation, typos, ellipsis, the object under other names
CROWD = [
    ("avoid yellow find green", "F green_room & G !yellow_room"),  # a run-on command, split before parsing
    (
        "go to the blue room keep going and stop when you reach the green room",
        "F(blue_room & F green_room)",
    ),
    ("go to the blue room and make sure to go through the green room", "F(blue_room & F green_room)"),
    ("go to red room and then green room", "F(red_room & F green_room)"),
    ("go through the green and to the blue", "F(green_room & F blue_room)"),
    ("go to the green room but do not go to yellow", "F green_room & G !yellow_room"),
    ("never follow the red path to reach the blue room", "F blue_room & G !red_room"),
    ("go over towards the blue room and up through it to the green room", "F(blue_room & F green_room)"),
    (
        "enter into the room that is not green and continue through that room into the blue room",
        "F blue_room & G !green_room",
    ),
    ("get to the green room through the red room", "F(red_room & F green_room)"),
    ("take the red or yellow room into the green room", "F((red_room | yellow_room) & F green_room)"),
    (
        "move into the green room while being sure to pass through the blue room",
        "F(blue_room & F green_room)",
    ),
    ("go to the red room and push the box into the blue room", "F(red_room & F blue_room_with_chair)"),
    (
        "move to the red room then move with the object to the blue room",
        "F(red_room & F blue_room_with_chair)",
    ),
    ("push the backpack in from the red room into the blue room", "F(red_room & F blue_room_with_chair)"),
    ("go to the red room locate the chair push to the blue room", "F(red_room & F blue_room_with_chair)"),
    (
        "go to the red room room and push the chair over and push it into the blue room",
        "F(red_room & F blue_room_with_chair)",
    ),
]


@pytest.mark.parametrize(("sentence", "expected"), BABYAI)
def test_babyai_sentences(translator, babyai, sentence, expected):
    assert_means(translator, babyai, sentence, expected)


@pytest.mark.parametrize(("sentence", "expected"), ROOMS)
def test_temporal_language(translator, rooms, sentence, expected):
    assert_means(translator, rooms, sentence, expected)


@pytest.mark.parametrize(("sentence", "expected"), CROWD)
def test_crowd_written_commands(translator, rooms, sentence, expected):
    assert_means(translator, rooms, sentence, expected)


def test_run_on_split_is_in_the_derivation(translator, rooms):
    t = translator.translate("go to the red room push the chair into the blue room", rooms)
    assert "run-on command split into 2 sentences" in t.derivation
    assert compare("F(red_room & F blue_room_with_chair)", str(t.formula))[0]
    assert "run-on" not in "\n".join(translator.translate("go to the red room", rooms).derivation)


def test_inflected_words_and_third_person(translator, rooms):
    assert_means(
        translator,
        rooms,
        "the robot goes to the red room and then it enters the blue room",
        "F(red_room & F blue_room)",
    )
    assert_means(
        translator, rooms, "visited the red room then visiting the green room", "F(red_room & F green_room)"
    )


def test_derivation_shows_every_stage(translator, babyai):
    t = translator.translate("pick up the ball, then put it next to the red box", babyai)
    text = "\n".join(t.derivation)
    assert "parse: pick/VERB root" in text
    assert "restored subject 'you' of 'pick' (imperative)" in text
    assert "pronoun 'it' -> 'the ball'" in text
    assert "tree: then(" in text and text.endswith(str(t.formula)) is False  # formula line is the raw string
    assert t.translator == "nlp" and t.atoms == ["picked_up_ball", "put_ball_next_to_red_box"]


def test_heuristic_and_keeps_the_other_reading(translator, rooms):
    t = translator.translate("go to the red room and push the chair into the blue room", rooms)
    assert t.ambiguous and t.readings[0].score > t.readings[1].score
    assert compare("F red_room & F blue_room_with_chair", str(t.readings[1].formula))[0]


@pytest.mark.parametrize(
    ("sentence", "reason", "word"),
    [
        ("go to the purple room", "names nothing in rooms", "to the purple room"),
        ("go to the room", "is ambiguous: it names", "room"),
        ("pick it up", "refers to nothing mentioned before it", "it"),
        ("the red room", "found no instruction", None),
    ],
)
def test_errors_point_at_the_words(translator, rooms, sentence, reason, word):
    with pytest.raises(TranslationError) as err:
        translator.translate(sentence, rooms)
    assert reason in err.value.reason
    if word is not None:
        assert err.value.word is not None and word in err.value.word


def test_unknown_property_in_babyai_is_an_error(translator, babyai):
    with pytest.raises(TranslationError, match="'big' is not a property objects have in babyai") as err:
        translator.translate("pick up the big ball", babyai)
    assert err.value.span is not None


def test_loads_once_and_translates_fast(translator, rooms):
    assert translator.load() is translator.load()
    sentence = "go through the red or yellow room to get to the green room"
    translator.translate(sentence, rooms)
    start = time.perf_counter()
    for _ in range(5):
        translator.translate(sentence, rooms)
    per_sentence = (time.perf_counter() - start) / 5
    assert per_sentence < 0.5, f"{per_sentence * 1000:.0f} ms per sentence"  # budget 50 ms; CI machines vary
