"""The evaluation harness: language equivalence, shortest distinguishing traces, data sets and reports."""

import json
import re

import pytest

from rbplatform.logic import DFA, distinguishing_trace, parse
from rbplatform.translate import Reading, Translation, TranslationError
from rbplatform.translator_eval import (
    DatasetError,
    Example,
    compare,
    dataset_vocabulary,
    evaluate_translator,
    load_dataset,
)


class Table:
    """A translator that answers from a table (and fails on sentences it does not know)."""

    name = "table"

    def __init__(self, answers: dict[str, list[str]]):
        self.answers = answers

    def translate(self, text, vocabulary):
        if text not in self.answers:
            raise TranslationError("not in the table", text, (0, len(text)))
        readings = tuple(Reading(parse(f), 1.0 / (i + 1)) for i, f in enumerate(self.answers[text]))
        return Translation(text, readings, self.name)


# --- language equivalence -----------------------------------------------------------------------------


def test_shortest_distinguishing_trace_of_hand_built_dfas():
    # last letter has a (states: 0 = last lacked a, 1 = last had a) vs. F a (0 = not yet, 1 = seen)
    last_a = DFA.from_table(["a"], [[0, 1], [0, 1]], [1])
    ever_a = DFA.from_table(["a"], [[0, 1], [1, 1]], [1])
    assert distinguishing_trace(last_a, ever_a) == [["a"], []]
    assert distinguishing_trace(ever_a, ever_a) is None


def test_the_empty_trace_does_not_count():
    g_a = DFA.from_table(["a"], [[2, 1], [2, 1], [2, 2]], [0, 1])  # accepts the empty trace too
    g_a_nonempty = DFA.from_table(["a"], [[2, 1], [2, 1], [2, 2]], [1])
    assert distinguishing_trace(g_a, g_a_nonempty) is None


def test_a_difference_back_at_the_initial_pair_is_found():
    even = DFA.from_table(["a"], [[1, 1], [0, 0]], [0])  # non-empty traces of even length
    nothing = DFA.from_table(["a"], [[0, 0]], [])
    assert distinguishing_trace(even, nothing) == [[], []]


def test_compare_formulas():
    assert compare("F (a & F b)", "F a & F b") == (False, [["b"], ["a"]], "translation")
    assert compare("F a & F b", "F (a & F b) | F (b & F a)") == (True, None, None)
    assert compare("G !a", "!a U b") == (False, [[]], "gold")
    # an extra atom that changes nothing is fine; one that does is not
    assert compare("F a", "F a | (F a & b)")[0]
    assert compare("F a", "F a & F c") == (False, [["a"]], "gold")


# --- data sets ----------------------------------------------------------------------------------------


def write(tmp_path, lines: list[str]):
    path = tmp_path / "set.jsonl"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_load_dataset(tmp_path):
    path = write(
        tmp_path,
        ['{"nl": "go to a", "ltl": "F at_a", "category": "c1", "seed": 3}', "", '{"nl": "x", "ltl": "G b"}'],
    )
    a, b = load_dataset(path)
    assert a == Example("go to a", "F at_a", "c1", 1, {"seed": 3})
    assert (b.category, b.line) == ("(none)", 3)


@pytest.mark.parametrize(
    ("lines", "message"),
    [
        (['{"nl": "a", "ltl": "F a"}', "{oops"], "set.jsonl:2: not JSON (Expecting property name"),
        (['{"nl": "a"}'], "set.jsonl:1: an example needs string fields 'nl' and 'ltl' (missing ['ltl'])"),
        (["[1, 2]"], "set.jsonl:1: an example needs string fields 'nl' and 'ltl' (missing ['nl', 'ltl'])"),
        ([""], "has no examples"),
    ],
)
def test_bad_datasets(tmp_path, lines, message):
    with pytest.raises(DatasetError, match=re.escape(message)):
        load_dataset(write(tmp_path, lines))


def test_missing_dataset(tmp_path):
    with pytest.raises(DatasetError, match=r"cannot read data set .*nope\.jsonl: No such file"):
        load_dataset(tmp_path / "nope.jsonl")


def test_bad_gold_is_named_by_line():
    with pytest.raises(DatasetError, match="line 7: the gold formula does not parse"):
        dataset_vocabulary([Example("x", "F (a &", line=7)])


def test_dataset_vocabulary_names_atoms_by_their_words():
    vocab = dataset_vocabulary([Example("x", "F red_room & G !at_blue_door"), Example("y", "F red_room")])
    assert dict(vocab.propositions) == {"at_blue_door": ("at blue door",), "red_room": ("red room",)}


# --- reports ------------------------------------------------------------------------------------------


def test_report():
    examples = [
        Example("one then two", "F (a & F b)", "seq", 1),
        Example("one and two", "F a & F b", "conj", 2, {"alternatives": ["F (a & F b)"]}),
        Example("both", "F a & F b", "conj", 3),
        Example("unknown", "F a", "conj", 4),
    ]
    table = Table(
        {
            "one then two": ["F (a & F b)"],
            "one and two": ["F (a & F b)", "F a & F b"],  # wrong first reading, right second one
            "both": ["F (b & F a) | F (a & F b)"],
        }
    )
    report = evaluate_translator(table, examples, dataset="demo")
    assert (report.total, report.correct, report.accuracy) == (4, 2, 0.5)
    assert report.categories() == {
        "conj": {"total": 3, "correct": 1, "accuracy": 1 / 3, "answered": 2, "precision": 0.5},
        "seq": {"total": 1, "correct": 1, "accuracy": 1.0, "answered": 1, "precision": 1.0},
    }
    # three answered, two of them right: a refusal lowers coverage, a wrong formula precision
    assert (report.answered, report.coverage, report.precision) == (3, 0.75, 2 / 3)
    d = report.as_dict()
    assert d["any_reading_accuracy"] == 0.75 and d["errors"] == 1
    assert (d["answered"], d["coverage"], d["precision"]) == (3, 0.75, 2 / 3)
    assert d["failures"] == [
        {
            "line": 2,
            "nl": "one and two",
            "gold": "F a & F b",
            "category": "conj",
            "correct": False,
            "formula": str(parse("F (a & F b)")),
            "readings": 2,
            "trace": [["b"], ["a"]],
            "accepted_by": "gold",
            "matches_alternative": str(parse("F (a & F b)")),
        },
        {
            "line": 4,
            "nl": "unknown",
            "gold": "F a",
            "category": "conj",
            "correct": False,
            "error": "not in the table (column 1, 'unknown')\n  unknown\n  ^^^^^^^",
        },
    ]
    assert d["sentences_per_second"] > 0 and set(d["latency_ms"]) == {"median", "p95", "max", "mean"}
    json.dumps(d)  # the JSON output is serialisable
    text = report.render()
    assert text.splitlines()[0] == "translator table on demo: 2/4 correct (50.0%), 1 untranslatable"
    assert text.splitlines()[1] == "answered 3/4 (coverage 75.0%), of which 2 right (precision 66.7%)"
    assert "  conj  1/3  33.3%  (precision 50.0% of 2 answered)" in text
    assert "    shortest distinguishing trace: {b}, {a} (accepted by the gold only)" in text
    assert "    error: not in the table (column 1, 'unknown')" in text
