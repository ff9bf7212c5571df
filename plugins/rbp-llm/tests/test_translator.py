"""The ``llm`` translator: its two stages, repairs, refusals, corrections and votes — against scripted HTTP
servers for exact conversations, and against the real llama.cpp server for the whole protocol."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from rbp_llm.grammar import formula_grammar
from rbp_llm.translator import LLMTranslator, vote
from rbplatform import plugins
from rbplatform.logic import parse
from rbplatform.translate import TranslationError
from rbplatform.vocabulary import Vocabulary

from .conftest import completion

ROOMS = Vocabulary.from_mapping(
    {"red_room": "red room", "blue_room": "blue room", "kitchen": ["kitchen", "cooking room"]},
    name="rooms",
    english={"red_room": "be in the red room", "blue_room": "be in the blue room"},
)


def llm(url: str, **options) -> LLMTranslator:
    return LLMTranslator(base_url=url, k=0, lift=False, **options)


def test_votes_group_formulas_by_language_not_by_string():
    formulas = [
        parse(f)
        for f in ("F red_room & F blue_room", "F(red_room & F blue_room)", "F blue_room & F red_room")
    ]
    assert [(str(f), n) for f, n in vote(formulas)] == [
        ("F red_room & F blue_room", 2),
        ("F(red_room & F blue_room)", 1),
    ]


def test_stage_two_grounds_the_open_propositions_of_stage_one(scripted):
    url, seen = scripted([(200, completion("F cooking_area")), (200, completion("F kitchen"))])
    t = llm(url, samples=1).translate("go to the cooking area", ROOMS)
    assert str(t.formula) == "F kitchen"
    first, second = (r["body"] for r in seen)
    assert first["messages"][-1]["content"] == "Instruction: go to the cooking area"
    assert first["grammar"] == formula_grammar(None)
    assert second["grammar"] == formula_grammar(ROOMS)
    system = second["messages"][0]["content"]
    assert "- red_room: be in the red room" in system and "- kitchen: “kitchen” or “cooking room”" in system
    assert second["messages"][1]["content"].endswith("Formula: F cooking_area")
    assert t.extra["llm"]["samples"][0]["stage1"] == "F cooking_area"
    assert t.derivation[-2:] == ("stage 1: F cooking_area", "stage 2: F kitchen")


def test_stage_two_is_skipped_when_stage_one_used_the_domains_propositions(scripted):
    url, seen = scripted([(200, completion("F red_room"))])
    assert str(llm(url, samples=1).translate("go to the red room", ROOMS).formula) == "F red_room"
    assert len(seen) == 1


def test_an_invalid_answer_is_quoted_back_to_the_model(scripted):
    url, seen = scripted(
        [(200, completion("F (red_room &")), (200, completion("F bathroom")), (200, completion("F red_room"))]
    )
    t = llm(url, samples=1, stages=1, constraint="none").translate("go to the red room", ROOMS)
    assert str(t.formula) == "F red_room"
    second, third = (r["body"]["messages"] for r in seen[1:])
    assert second[-2] == {"role": "assistant", "content": "F (red_room &"}
    assert second[-1]["content"].startswith("That is not a valid formula:")
    assert "unknown fluent 'bathroom'" in third[-1]["content"]
    assert t.extra["llm"]["samples"][0]["answers"] == ["F (red_room &", "F bathroom", "F red_room"]


def test_no_valid_answer_within_the_rounds_is_a_translation_error(scripted):
    url, seen = scripted([(200, completion("F bathroom"))])
    with pytest.raises(TranslationError, match=r"no valid formula in 2 samples of 2 tries each.*bathroom"):
        llm(url, samples=2, stages=1, repair_rounds=1).translate("go to the bathroom", ROOMS)
    assert len(seen) == 4


def test_a_model_that_answers_none_refuses_the_sentence(scripted):
    url, _ = scripted([(200, completion("NONE"))])
    with pytest.raises(TranslationError, match="cannot state this"):
        llm(url, samples=3).translate("sing a song", ROOMS)


def test_a_cut_off_answer_is_repaired(scripted):
    url, seen = scripted([(200, completion("F(red_room & F", "length")), (200, completion("F blue_room"))])
    assert str(llm(url, samples=1, stages=1).translate("go to the blue room", ROOMS).formula) == "F blue_room"
    assert "cut off" in seen[1]["body"]["messages"][-1]["content"]


def test_a_correction_continues_the_conversation(scripted):
    url, seen = scripted([(200, completion("F red_room")), (200, completion("F blue_room"))])
    translator = llm(url, samples=1)
    first = translator.translate("go to the room", ROOMS)
    again = translator.revise("go to the room", ROOMS, [(first, "the blue one, not the red one")])
    assert str(again.formula) == "F blue_room"
    messages = seen[1]["body"]["messages"]
    assert messages[-3:-1] == [
        {"role": "user", "content": "Instruction: go to the room"},
        {"role": "assistant", "content": "F red_room"},
    ]
    assert "the blue one, not the red one" in messages[-1]["content"]
    assert again.extra["llm"]["corrections"] == ["the blue one, not the red one"]


def test_a_split_vote_is_an_ambiguous_translation_scored_by_share(scripted):
    answers = ["F red_room", "F(red_room)", "F blue_room"]
    url, seen = scripted([(200, completion(a)) for a in answers])
    t = llm(url, samples=3).translate("go to a room", ROOMS)
    assert [(str(r.formula), round(r.score, 3)) for r in t.readings] == [
        ("F red_room", 0.667),
        ("F blue_room", 0.333),
    ]
    assert t.extra["llm"]["votes"] == [2, 1]
    assert [r["body"]["seed"] for r in seen] == [0, 1, 2]
    assert [r["body"]["temperature"] for r in seen] == [0.0, 0.7, 0.7]


def test_options_are_checked_when_the_translator_is_made():
    with pytest.raises(Exception, match="constraint must be one of gbnf, json_schema, none"):
        LLMTranslator(constraint="regex")
    with pytest.raises(Exception, match="stages must be 1 or 2"):
        LLMTranslator(stages=3)


def test_words_are_needed_before_the_server_is_asked():
    with pytest.raises(TranslationError, match="no words"):
        LLMTranslator(base_url="http://127.0.0.1:1/v1").translate(" ?! 12", ROOMS)


# -- the real llama.cpp server with the tiny random model --------------------------------------------------


def test_every_answer_of_the_real_server_parses_over_the_domain(llama_server):
    t = LLMTranslator(base_url=llama_server.base_url, k=0, samples=6, stages=1, max_tokens=64)
    try:
        result = t.translate("go to the red room, then the kitchen", ROOMS)
    except TranslationError as exc:  # the random model may refuse (NONE) or run out of tokens: say which
        pytest.fail(f"the tiny model gave no formula: {exc}")
    samples = result.extra["llm"]["samples"]
    assert [s["seed"] for s in samples] == [0, 1, 2, 3, 4, 5]
    for s in samples:
        if s["formula"] is not None:
            assert parse(s["formula"]).atoms <= set(ROOMS.propositions)
    assert sum(r.score for r in result.readings) == pytest.approx(
        sum(s["formula"] is not None for s in samples) / 6
    )
    assert re.fullmatch(r"[0-9a-f]{64}", result.extra["llm"]["prompt_sha256"])


def test_the_real_server_gives_the_same_record_for_the_same_seeds(llama_server):
    def answers(seed: int) -> list[list[str]]:
        t = LLMTranslator(base_url=llama_server.base_url, k=0, samples=2, seed=seed, stages=1, max_tokens=64)
        try:
            return [s["answers"] for s in t.translate("go to the blue room", ROOMS).extra["llm"]["samples"]]
        except TranslationError as exc:
            return [[str(exc)]]

    assert answers(5) == answers(5)


def test_the_nearest_examples_of_the_shipped_pool_are_earlier_turns(scripted):
    url, seen = scripted([(200, completion("F picked_up_purple_key"))])
    babyai = plugins.load("fluents", "babyai").vocabulary()
    t = LLMTranslator(base_url=url, k=3, samples=1, lift=False).translate("pick up the purple key", babyai)
    assert str(t.formula) == "F picked_up_purple_key" and len(seen) == 1
    ids = t.extra["llm"]["examples"]
    assert len(ids) == 3 and all(i.startswith("babyai-") for i in ids)
    messages = seen[0]["body"]["messages"]
    assert [m["role"] for m in messages] == ["system"] + ["user", "assistant"] * 3 + ["user"]
    nearest = messages[-3]["content"]  # the most similar example comes last, next to the instruction
    assert "purple" in nearest and "key" in nearest and messages[-2]["content"].startswith("F ")


def test_a_correction_in_rbp_translate_interactive_reprompts_the_model(scripted, tmp_path):
    url, seen = scripted([(200, completion("F red_room")), (200, completion("F blue_room"))])
    rooms = tmp_path / "rooms.json"
    rooms.write_text(json.dumps({a: list(names) for a, names in ROOMS.propositions.items()}))
    options = [f"base_url={url}", "k=0", "samples=1"]
    command = [sys.executable, "-m", "rbplatform.cli", "translate", "--interactive", "go to the room"]
    command += ["--translator", "llm", "--vocabulary", str(rooms), "--format", "json"]
    command += [arg for option in options for arg in ("--option", option)]
    done = subprocess.run(command, input="the blue one, not the red one\ny\n", capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["formula"] == "F blue_room"
    assert [i["formula"] for i in result["interaction"]] == ["F red_room", "F blue_room"]
    assert result["llm"]["corrections"] == ["the blue one, not the red one"]
    correction = seen[1]["body"]["messages"][-1]["content"]
    assert correction.startswith("That is not what I meant: the blue one, not the red one")


def test_a_lifted_sentence_is_translated_over_placeholders_and_grounded_back(scripted):
    url, seen = scripted([(200, completion("F(a & F b)"))])
    t = LLMTranslator(base_url=url, k=0, samples=1).translate("go to the red room, then the kitchen", ROOMS)
    assert str(t.formula) == "F(red_room & F kitchen)"
    body = seen[0]["body"]
    assert body["messages"][-1]["content"] == "Instruction: go to A, then B"
    assert 'atom ::= "a" | "b"' in body["grammar"]
    assert [(r["words"], r["grounded"]) for r in t.extra["referents"]] == [
        ("the red room", "red_room"),
        ("the kitchen", "kitchen"),
    ]
    assert t.extra["llm"]["samples"][0]["stage1"] == "F(a & F b)"


def test_lifted_examples_teach_the_structure_and_never_the_sentence_itself(scripted):
    url, seen = scripted([(200, completion("F(at_a & F opened_b)"))])
    babyai = plugins.load("fluents", "babyai").vocabulary()
    text = "go to the green box, then open the red door"
    t = LLMTranslator(base_url=url, k=4, samples=1).translate(text, babyai)
    assert str(t.formula) == "F(at_green_box & F opened_red_door)"
    messages = seen[0]["body"]["messages"]
    assert messages[-1]["content"] == "Instruction: go to A, then open B"
    shown = messages[1:-1]
    colours = re.compile(r"\b(red|green|blue|purple|yellow|grey)\b")
    assert len(shown) == 8 and not any(colours.search(m["content"]) for m in shown)
    for answer in (m["content"] for m in shown if m["role"] == "assistant"):  # objects are placeholders
        assert all(re.search(r"(^|_)[a-h](_|$)", atom) for atom in parse(answer).atoms), answer


def test_a_vote_below_min_agreement_is_an_error_that_lists_the_readings(scripted):
    answers = ["F red_room", "F blue_room", "F(red_room)"]
    url, _ = scripted([(200, completion(a)) for a in answers])
    assert llm(url, samples=3, min_agreement=0.6).translate("go to a room", ROOMS).readings[0].score > 0.6
    url, _ = scripted([(200, completion(a)) for a in ["F red_room", "F blue_room", "F kitchen"]])
    with pytest.raises(
        TranslationError, match=r"1 of 3 votes, below min_agreement 0.6 \(readings: F red_room ×1"
    ):
        llm(url, samples=3, min_agreement=0.6).translate("go to a room", ROOMS)


def test_a_referent_the_domain_cannot_ground_is_refused_before_the_model_is_asked(scripted):
    url, seen = scripted([(200, completion("F at_a"))])
    babyai = plugins.load("fluents", "babyai").vocabulary()
    with pytest.raises(TranslationError, match=r"'the big ball' has a word .* \(the closest object: ball\)"):
        LLMTranslator(base_url=url, k=0, samples=1).translate("pick up the big ball", babyai)
    assert seen == []
