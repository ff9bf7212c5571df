"""The λ-calculus translator on the source experiments' sentences, pronouns, ambiguity, errors and domains."""

from __future__ import annotations

import pytest

from rbp_babyai.vocabulary import VOCABULARY
from rbp_lambda import LambdaTranslator
from rbp_lambda.categories import parse_category, semantic_type
from rbp_lambda.lexicon import LexiconError, default_lexicon, load_lexicon
from rbp_lambda.readings import equivalent
from rbp_lambda.terms import TASK, App, Const, E, Lam, T, Var, arrow, normalize
from rbp_lambda.termsyntax import parse_term
from rbplatform import plugins
from rbplatform.logic import parse
from rbplatform.translate import TranslationError
from rbplatform.vocabulary import Vocabulary


@pytest.fixture(scope="module")
def lam() -> LambdaTranslator:
    return LambdaTranslator()


def readings(lam: LambdaTranslator, text: str, vocabulary=VOCABULARY) -> list[tuple[str, float]]:
    return [(str(r.formula), r.score) for r in lam.translate(text, vocabulary).readings]


def same(a, b) -> bool:
    return parse(str(a)) == parse(str(b))


# --- the calculus ---------------------------------------------------------------------------------------


def test_beta_reduction_records_every_step():
    sig = default_lexicon().signature
    then = parse_term(r"\B:c. \A:c. \k:t. A(B(k))", sig)
    go = parse_term(r"\k:t. F(and(at(box), k))", sig)
    steps: list[str] = []
    result = normalize(App(App(App(then, go), go), Const("true", T)), steps.append)
    assert str(result) == "F(and(at(box), F(and(at(box), true))))"
    assert len(steps) == 5 and all("→β" in s for s in steps)


def test_substitution_avoids_capture():
    # (λx.λy.x) y  must not become  λy.y
    term = App(Lam("x", E, Lam("y", E, Var("x"))), Var("y"))
    result = normalize(term)
    assert isinstance(result, Lam) and result.var != "y" and result.body == Var("y")


def test_categories_and_their_types():
    assert semantic_type(parse_category(r"(S\S)/S")) == arrow(TASK, TASK, TASK)
    assert semantic_type(parse_category("P[a]/NP")) == arrow(E, T)


def test_lexicon_terms_are_type_checked():
    data = {
        "constants": {"at": "e -> t"},
        "entries": [{"words": "go to", "cat": "S/NP", "sem": r"\x:e. at(x)"}],
    }
    with pytest.raises(LexiconError, match="has type e -> t, but category S/NP needs e -> t -> t"):
        load_lexicon(data)


# --- the source experiments' sentences ------------------------------------------------------------------


def test_go_to_a_box_and_immediately_open_it(lam):
    (best, score), *others = readings(lam, "go to a box and immediately open it")
    assert same(best, "F(at_box & X opened_box)") and score > 0.9
    assert [f for f, _ in others] == [str(parse("F at_box & X opened_box"))]


def test_pick_up_keep_until_then_drop(lam):
    translation = lam.translate("pick up a key and keep it until you reach a box, then drop it", VOCABULARY)
    assert same(translation.formula, "F(picked_up_key & (carrying_key U (at_box & F !carrying_key)))")
    assert translation.readings[0].score > 0.5
    assert any("it (word 7) ↦ key (word 4)" in line for line in translation.derivation)
    assert any("it (word 16) ↦ key (word 4)" in line for line in translation.derivation)


def test_and_then_is_only_sequential(lam):
    assert readings(lam, "go to a grey ball and then reach a grey key") == [
        (str(parse("F(at_grey_ball & F at_grey_key)")), 1.0)
    ]


def test_and_has_both_readings_any_order_first(lam):
    (first, s1), (second, s2) = readings(lam, "go to a grey ball and reach a grey key")
    assert same(first, "F at_grey_ball & F at_grey_key")
    assert same(second, "F(at_grey_ball & F at_grey_key)")
    assert s1 > s2 and s1 + s2 == pytest.approx(1.0)


def test_baby_language_comma_then_scopes_over_and(lam):
    text = "put the red ball next to the blue key and pick up the green box, then open the door on your left"
    best = lam.translate(text, VOCABULARY).formula
    gold = (
        "X F(put_red_ball_next_to_blue_key & F opened_door_left)"
        " & F(picked_up_green_box & F opened_door_left)"
    )
    assert same(best, gold)


@pytest.mark.parametrize(
    ("text", "gold"),
    [
        ("go to the red ball", "F at_red_ball"),
        ("pick up a purple key", "F picked_up_purple_key"),
        ("open the yellow door behind you", "F opened_yellow_door_behind"),
        ("put the ball in front of you next to a grey box", "X F put_ball_front_next_to_grey_box"),
        ("pick up the red object", "F picked_up_red_object"),
        ("go to a box, then pick up the key", "F(at_box & F picked_up_key)"),
        ("go to a box after you pick up the key", "F(picked_up_key & F at_box)"),
        ("never go to the red door", "G !at_red_door"),
        ("do not go to the red door until you pick up the key", "!at_red_door U picked_up_key"),
        ("always carry the key", "G carrying_key"),
        ("eventually go to the door", "F at_door"),
        ("whenever you are at a door, open it", "G(at_door -> F opened_door)"),
        ("go to the ball or go to the box", "F at_ball | F at_box"),
        ("go to the red key, then pick it up", "F(at_red_key & F picked_up_red_key)"),
        (
            "go to the red door and pick up the key, then open it",
            "F(at_red_door & F opened_red_door) & F(picked_up_key & F opened_red_door)",
        ),
    ],
)
def test_sentences(lam, text, gold):
    assert same(lam.translate(text, VOCABULARY).formula, gold)


# --- pronouns -------------------------------------------------------------------------------------------


def test_pronoun_takes_the_last_compatible_referent(lam):
    # "open it": the key cannot be opened, so "it" is the door
    t = lam.translate("go to the red door, then pick up a key, then open it", VOCABULARY)
    assert same(t.formula, "F(at_red_door & F(picked_up_key & F opened_red_door))")
    # "drop it": the box was only reached, the key is what was held
    t = lam.translate("pick up the key, then go to the box, then drop it", VOCABULARY)
    assert same(t.formula, "F(picked_up_key & F(at_box & F !carrying_key))")


def test_them_prefers_a_plural_referent(lam):
    t = lam.translate("go to the keys, then go to the ball, then pick them up", VOCABULARY)
    assert same(t.formula, "F(at_key & F(at_ball & F picked_up_key))")


def test_pronoun_without_referent_points_at_it(lam):
    with pytest.raises(TranslationError) as err:
        lam.translate("pick it up", VOCABULARY)
    assert err.value.word == "it" and "nothing is mentioned before it" in err.value.reason


# --- errors ---------------------------------------------------------------------------------------------


def test_unknown_word_points_at_it(lam):
    with pytest.raises(TranslationError) as err:
        lam.translate("go to the red bal", VOCABULARY)
    assert err.value.span == (14, 17) and err.value.word == "bal" and "'ball'" in err.value.reason


def test_words_that_do_not_fit_point_at_the_first_misfit(lam):
    with pytest.raises(TranslationError) as err:
        lam.translate("go to the ball the box", VOCABULARY)
    assert err.value.word == "the" and err.value.span == (15, 18)


def test_incomplete_instruction(lam):
    with pytest.raises(TranslationError, match="not a complete instruction") as err:
        lam.translate("the red ball", VOCABULARY)
    assert err.value.span == (0, 12)


# --- plain domains and the plugin ---------------------------------------------------------------------


def test_plain_vocabulary_by_english_names(lam):
    rooms = Vocabulary.from_mapping({"red_room": "red room", "landmark_1": ["landmark 1", "first landmark"]})
    assert same(
        lam.translate("go to the red room, then visit the first landmark", rooms).formula,
        "F(red_room & F landmark_1)",
    )
    assert same(
        lam.translate("avoid the red room until you reach landmark 1", rooms).formula,
        "!red_room U landmark_1",
    )


def test_plain_vocabulary_named_like_babyai_atoms(lam):
    vocab = Vocabulary.from_atoms(["at_red_ball", "picked_up_key", "put_ball_next_to_grey_box"])
    t = lam.translate("go to the red ball, then put the ball next to a grey box", vocab)
    assert same(t.formula, "F(at_red_ball & X F put_ball_next_to_grey_box)")
    with pytest.raises(TranslationError, match="no proposition") as err:
        lam.translate("go to the blue key", vocab)
    assert err.value.word == "go to the blue key"


def test_registered_as_a_plugin():
    translator = plugins.load("translators", "lambda")()
    assert translator.name == "lambda"
    assert translator.translate("go to the ball", VOCABULARY).as_dict()["formula"] == "F at_ball"


# --- ambiguity kept, equivalent readings merged ----------------------------------------------------------


def test_language_equivalent_readings_are_merged(lam):
    # both bracketings of the concurrent "and"s mean the same; only the sequential mixtures differ
    t = lam.translate("go to the ball and go to the box and go to the key", VOCABULARY)
    formulas = [r.formula for r in t.readings]
    assert len(set(formulas)) == len(formulas)
    assert equivalent(str(formulas[0]), "F at_ball & F at_box & F at_key")
    assert not any(equivalent(str(f), str(g)) for i, f in enumerate(formulas) for g in formulas[:i])
    assert any(line.startswith("merged (same language): ") for line in t.derivation)
    assert sum(r.score for r in t.readings) == pytest.approx(1.0)
    assert t.extra["analyses"] > len(t.readings)


def test_derivation_shows_lexicon_beta_steps_and_grounding(lam):
    d = lam.translate("go to a box and immediately open it", VOCABULARY).derivation
    assert d[0] == "lexicon: 'go to' ⊢ P[a]/NP : λx.at(x)"
    assert any("→β" in line for line in d)
    assert "ground: it (word 8) ↦ box (word 4)" in d
    assert "ground: opened(box) ↦ opened_box" in d
    assert d[-1] == f"formula: {parse('F(at_box & X opened_box)')}"


# --- the evaluation harness: every BabyAI level ------------------------------------------------------------


def test_every_babyai_level_translates_with_the_verifiers_meaning(lam):
    from rbp_babyai.dataset import babyai_levels, build
    from rbplatform.translator_eval import Example, evaluate_translator

    levels = babyai_levels()
    rows = build(levels, seeds=3)
    examples = [Example(r["nl"], r["ltl"], r["category"], i + 1) for i, r in enumerate(rows)]
    for vocabulary in (VOCABULARY, None):  # the BabyAI fluents, and the gold atoms named by their words
        report = evaluate_translator(lam, examples, vocabulary)
        assert report.accuracy == 1.0, report.render()
    assert {ex.category for ex in examples} == set(levels)
