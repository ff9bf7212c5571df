"""Fuzzing the three translators: any text gives a Translation or a TranslationError that points into the
text, within a few seconds of CPU, never another exception."""

from __future__ import annotations

import json

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from rbplatform.logic import Formula, parse
from rbplatform.logic.equivalence import equivalent
from rbplatform.logic.parser import MAX_DEPTH
from rbplatform.translate import Translation, TranslationError

from .fuzzing import PHRASES, SENTENCES, cpu_bounded, fuzz_settings, load_translator

TRANSLATORS = ("cfg", "lambda", "nlp")
CPU_SECONDS = {"cfg": 2.0, "lambda": 5.0, "nlp": 10.0}
EXAMPLES = {"cfg": 300, "lambda": 200, "nlp": 60}

word_soup = st.lists(st.sampled_from(PHRASES), max_size=24).map(" ".join)
mangled = st.builds(
    lambda words, cut, extra, at: " ".join(words[:at] + extra + words[at + cut :]),
    st.sampled_from(SENTENCES).map(str.split),
    st.integers(0, 3),
    st.lists(st.sampled_from(PHRASES), max_size=3),
    st.integers(0, 20),
)
any_text = st.text(st.characters(exclude_categories=()), max_size=120)
sentences = st.one_of(word_soup, mangled, any_text)

LONG = (
    "go to the red ball " * 200,
    " and ".join(["go to a ball"] * 9),  # every bracketing of "and": the lambda chart blew up (see below)
    ", then ".join(["go to a ball and pick up a key"] * 10),
    "do not " * 60 + "go to a ball",
    "x" * 5000,
    ". " * 500,
)


def check(name: str, text: str, vocabulary) -> Translation | TranslationError:
    """Translate with ``name``; the result must be a well-formed Translation or a TranslationError."""
    translator = load_translator(name)
    try:
        t = cpu_bounded(CPU_SECONDS[name], translator.translate, text, vocabulary)
    except TranslationError as exc:
        assert exc.text == text and exc.reason and "internal error" not in exc.reason, exc
        if exc.span is not None:
            start, end = exc.span
            assert 0 <= start <= end <= len(text), (exc.span, text)  # inside the text, as the contract says
        return exc
    assert isinstance(t, Translation) and t.readings, text
    assert all(isinstance(r.formula, Formula) for r in t.readings)
    row = t.as_dict()
    json.dumps(row)
    assert parse(row["formula"]) is t.formula
    assert all(atom in vocabulary for atom in t.atoms), t.atoms
    return t


@pytest.mark.parametrize("name", TRANSLATORS)
def test_any_text_gives_a_translation_or_a_translation_error(name, babyai):
    load_translator(name)  # skips the nlp translator without its models

    @fuzz_settings(EXAMPLES[name])
    @given(sentences)
    @example("")
    @example("   ")
    @example("go to the red ball.")
    def fuzz(text):
        check(name, text, babyai)

    fuzz()


@pytest.mark.parametrize(
    "text", LONG, ids=["repeated", "and-chain", "and-comma-then-chain", "negations", "word", "dots"]
)
@pytest.mark.parametrize("name", TRANSLATORS)
def test_long_inputs_answer_within_bounds(name, text, babyai):
    check(name, text, babyai)


# --- regressions


def test_lambda_refuses_a_sentence_too_ambiguous_to_analyse(babyai):
    """Regression: nine clauses joined by "and" took 4 s (ten: over a minute): each bracketing is read."""
    with pytest.raises(TranslationError) as info:
        cpu_bounded(3.0, load_translator("lambda").translate, " and ".join(["go to a ball"] * 9), babyai)
    assert info.value.reason.startswith("too long or too ambiguous to analyse: the readings of this phrase")
    assert info.value.span[0] == 0


def test_lambda_refuses_a_sentence_whose_meaning_grows_exponentially(babyai):
    """Each "A and B, then ..." copies the continuation into both conjuncts: 10 of them took 5 s of CPU."""
    text = ", then ".join(["go to a ball and pick up a key"] * 9)  # 89 words, under the word limit
    with pytest.raises(TranslationError) as info:
        cpu_bounded(3.0, load_translator("lambda").translate, text, babyai)
    assert "too ambiguous" in info.value.reason


def test_lambda_refuses_more_than_100_words(babyai):
    """Regression: the chart is cubic in the words ("never" x 400 took seconds) and "do not" x 400 ended in
    RecursionError."""
    text = "do not " * 400 + "go to a ball"
    with pytest.raises(TranslationError) as info:
        load_translator("lambda").translate(text, babyai)
    assert info.value.reason.startswith("the sentence is too long: 804 words, the lambda translator reads at")
    assert info.value.span == (350, 352) and info.value.word == "do"  # the 101st word


def test_lambda_still_reads_long_sentences_within_its_limits(babyai):
    t = load_translator("lambda").translate(", then ".join(["go to a ball"] * 16), babyai)  # 94 words
    assert str(t.formula).count("F") == 16


def test_nlp_refuses_counts_it_cannot_unroll(babyai):
    """Regression: "exactly 1000000 times" built a formula of a million nested eventualities (it hung)."""
    with pytest.raises(TranslationError) as info:
        cpu_bounded(10.0, load_translator("nlp").translate, "go to a ball exactly 1000000 times", babyai)
    assert info.value.reason == "'1000000 times': counts above 10 are not supported"
    assert info.value.word == "1000000"


def test_nlp_reads_a_superscript_digit_as_no_count(babyai):
    """Regression: a count was read when "²".isdigit(), but int("²") raises ValueError."""
    check("nlp", "go to a ball ² times", babyai)


def test_nlp_refuses_more_than_100_words(babyai):
    with pytest.raises(TranslationError) as info:
        load_translator("nlp").translate(". " * 500, babyai)
    assert info.value.reason.startswith(
        "the sentence is too long: 500 words, the nlp translator reads at most"
    )
    assert info.value.span == (200, 201)


def test_nlp_says_when_the_meaning_nests_too_deeply(babyai):
    """A formula deeper than the parser's limit was reported as "internal error: built an invalid formula"."""
    text = ", then ".join(f"go to a {x} exactly 10 times" for x in ("ball", "box", "key", "door"))
    with pytest.raises(TranslationError) as info:
        load_translator("nlp").translate(text, babyai)
    assert info.value.reason.startswith(f"the sentence's meaning nests more than {MAX_DEPTH} operators deep")


@pytest.mark.parametrize(
    ("text", "gold"),
    [
        ("pick up no key", "G !picked_up_key"),
        ("open no door, then go to a box", "G !opened_door & F at_box"),
        ("leave no box", "G !at_box"),
        ('NicK" o No"1F key10:$B00/&"A0', "G !picked_up_key"),  # the fuzzer's find: "nick no key"
    ],
)
def test_nlp_reads_an_object_named_only_negatively_as_a_guard(text, gold, babyai):
    """Regression: "pick up no key" built the formula "F()" (an empty condition to reach), and "leave no box"
    "F(!())", which the translator reported as "internal error: built an invalid formula"; "go to no box"
    already meant G !at_box."""
    assert equivalent(check("nlp", text, babyai).formula, gold)


def test_nlp_splits_a_run_on_command_next_to_a_contraction(babyai):
    """Regression: splitting the run-on "go to the red ball pick up the key" rebuilt every sentence with new
    word ids, which made the multi-word token "don't" of the next sentence a word without a tag, and stanza's
    parser raised ValueError("POS not run before depparse!") (found as "go to red go to . don't")."""
    t = check("nlp", "go to the red ball pick up the key. don't open the door", babyai)
    assert equivalent(t.formula, "F(at_red_ball & F picked_up_key) & G !opened_door")
    check("nlp", "go to red go to . don't", babyai)


def test_nlp_while_avoiding_nothing_of_the_domain_guards_nothing():
    """Regression, from the drone-planning sentences: "while avoiding going through any other objects" names
    nothing of the domain, and the translator built "G(!(None))" ("internal error: built an invalid
    formula"); "and" already dropped such a clause."""
    from rbplatform.vocabulary import Vocabulary

    drone = Vocabulary.from_mapping({"landmark_1": "landmark one", "second_floor": "second floor"}, name="d")
    t = check("nlp", "go to landmark one while avoiding going through any other objects", drone)
    assert t.formula is parse("F landmark_1")
    t = check("nlp", "go to landmark one while avoiding the second floor", drone)
    assert equivalent(t.formula, "F landmark_1 & G !second_floor")
