"""Trace files and the sample a learner sees: exact words, the two additions, and clean errors."""

from __future__ import annotations

import json

import pytest

from rbplatform import plugins
from rbplatform.learning import (
    LearningError,
    TraceFileError,
    describe_trace,
    load_learner,
    parse_traces,
    prepare,
    read_traces,
    trace_line,
)
from rbplatform.logic import compile_dfa


def _lines(*records: dict) -> list[str]:
    return [json.dumps(r) for r in records]


def test_a_missing_label_is_an_experts_accepted_trace(tmp_path) -> None:
    path = tmp_path / "t.jsonl"
    path.write_text(trace_line([["b", "a"], []], True) + "\n\n" + '{"trace": [], "label": false}\n')
    assert path.read_text().splitlines()[0] == '{"trace": [["a", "b"], []], "label": true}'
    first, second = read_traces(path)
    assert first.steps == (frozenset({"a", "b"}), frozenset()) and first.label and first.where == f"{path}:1"
    assert second.steps == () and not second.label and second.where == f"{path}:3"
    assert parse_traces(['{"trace": [["a"]]}'])[0].label is True


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("{nope", "f.jsonl:2: not JSON: Expecting property name"),
        ("[1]", r'f.jsonl:2: expected an object \{"trace"'),
        ('{"trace": [["a"]], "lable": true}', r"f.jsonl:2: unknown key\(s\) \['lable'\]"),
        ('{"trace": [["a"]], "label": "yes"}', "f.jsonl:2: label must be true or false, not 'yes'"),
        ('{"trace": [["a"]], "label": 1}', "f.jsonl:2: label must be true or false, not 1"),
        ('{"trace": "a"}', "f.jsonl:2: trace must be a list of steps"),
        ('{"trace": [["a"], "b"]}', "f.jsonl:2: step 2 must be a list of the atoms true, not 'b'"),
        ('{"trace": [["a", "At"]]}', r"f.jsonl:2: step 1: 'At' is not an atom name"),
        ('{"trace": [["true"]]}', r"f.jsonl:2: step 1: 'true' is not an atom name"),
    ],
)
def test_a_bad_line_is_named_by_file_and_line(line: str, message: str) -> None:
    with pytest.raises(TraceFileError, match=message):
        parse_traces(['{"trace": [["a"]]}', line], "f.jsonl")


def test_unreadable_and_empty_files() -> None:
    with pytest.raises(TraceFileError, match=r"cannot read /no/such\.jsonl: No such file or directory"):
        read_traces("/no/such.jsonl")
    with pytest.raises(TraceFileError, match=r"e\.jsonl: no traces"):
        parse_traces(["", "  "], "e.jsonl")


def test_the_sample_is_words_of_valuations_over_the_atoms() -> None:
    traces = parse_traces(
        _lines({"trace": [["a"], ["b"]]}, {"trace": [["c"]], "label": False}, {"trace": [["a"], ["b"]]})
    )
    sample = prepare(traces)
    assert sample.atoms == ("a", "b", "c")
    assert sample.positive == ((1, 2),) and sample.negative == ((4,),)  # a = bit 0, b = 1, c = 2
    assert sample.counts == {
        "traces": 3,
        "accepted": 2,
        "rejected": 1,
        "positive_words": 1,
        "negative_words": 1,
        "added_words": 0,
    }
    assert prepare(traces, ["c", "b", "a", "d"]).positive == ((4, 2),)
    with pytest.raises(
        TraceFileError, match=r"<traces>:2: atom\(s\) \['c'\] are not in the alphabet \['a', 'b'\]"
    ):
        prepare(traces, ["a", "b"])


def test_prefix_closed_negatives_add_every_prefix_of_a_rejected_trace() -> None:
    traces = parse_traces(
        _lines({"trace": [["a"], ["b"], ["b"]]}, {"trace": [["b"], ["a"], []], "label": False})
    )
    sample = prepare(traces, prefix_closed_negatives=True)
    assert sample.negative == ((), (2,), (2, 1), (2, 1, 0))
    assert sample.counts["added_words"] == 3
    assert sample.where[(2, 1)] == "a prefix of <traces>:2 (--prefix-closed-negatives)"
    clash = parse_traces(_lines({"trace": [["a"]]}, {"trace": [["a"], ["b"]], "label": False}), "c.jsonl")
    with pytest.raises(
        TraceFileError,
        match=r"the accepted trace at c\.jsonl:1 is a prefix of the trace at c\.jsonl:2, but "
        r"--prefix-closed-negatives says every prefix of a rejected trace is rejected",
    ):
        prepare(clash, prefix_closed_negatives=True)


def test_goal_at_end_rejects_the_proper_prefixes_of_accepted_traces() -> None:
    expert = parse_traces(_lines({"trace": [["a"], [], ["b"]]}, {"trace": [["b"], ["a"], ["b"]]}))
    with pytest.raises(
        TraceFileError, match=r"no trace is rejected: .*give --goal-at-end for an expert's traces"
    ):
        prepare(expert)
    sample = prepare(expert, goal_at_end=True)
    assert sample.positive == ((1, 0, 2), (2, 1, 2))
    assert sample.negative == ((), (1,), (1, 0), (2,), (2, 1))
    longer = parse_traces(_lines({"trace": [["a"]]}, {"trace": [["a"], ["b"]]}))
    with pytest.raises(
        TraceFileError, match="but --goal-at-end says an accepted trace reaches its goal only at its last"
    ):
        prepare(longer, goal_at_end=True)


def test_a_domain_refuses_traces_outside_it_and_drops_added_words_outside_it() -> None:
    domain = compile_dfa("G !(a & b) & (a R !c)")  # never a and b at once; no c before an a
    traces = parse_traces(
        _lines({"trace": [["a"], ["c"]]}, {"trace": [["b"], ["b"]], "label": False}), "d.jsonl"
    )
    sample = prepare(traces, domain=domain, prefix_closed_negatives=True)
    assert sample.atoms == ("a", "b", "c")
    assert sample.negative == ((), (2,), (2, 2))
    outside = parse_traces(_lines({"trace": [["b"], ["a", "b"]]}), "d.jsonl")
    with pytest.raises(
        TraceFileError, match=r"d.jsonl:1: the trace leaves the domain at step 2 \(\['a', 'b'\]\)"
    ):
        prepare(outside, domain=domain)
    with pytest.raises(TraceFileError, match=r"the domain mentions \['c'\], which are not in the alphabet"):
        prepare(traces, ["a", "b"], domain=domain)


def test_same_trace_with_both_labels_names_both_lines() -> None:
    traces = parse_traces(
        _lines({"trace": [["a"]]}, {"trace": [["b"]], "label": False}, {"trace": [["a"]], "label": False}),
        "x.jsonl",
    )
    with pytest.raises(
        TraceFileError, match=r"the traces at x\.jsonl:1 and x\.jsonl:3 are the same but labelled differently"
    ):
        prepare(traces)


def test_describe_trace_reads_each_step_in_the_domains_english() -> None:
    describe = plugins.load("fluents", "corridor").vocabulary().describe
    assert describe_trace([["at_red"], [], ["at_blue", "at_end"]], describe) == (
        "step 1: make red cell true; step 2: no atom holds; step 3: make blue cell true and make end true"
    )
    assert describe_trace([], describe) == "the empty trace"


def test_an_unknown_learner_is_a_plugin_error_naming_the_group() -> None:
    with pytest.raises(plugins.PluginError, match=r"no plugin named 'rpnii' in group 'rbplatform\.learners'"):
        load_learner("rpnii")
    assert isinstance(LearningError("x"), Exception)


def test_goal_at_end_refuses_a_rejected_trace_that_extends_an_accepted_one() -> None:
    traces = parse_traces(_lines({"trace": [["a"]]}, {"trace": [["a"], ["b"]], "label": False}), "g.jsonl")
    assert prepare(traces).negative == ((1, 2),)  # without the option: any language may do that
    with pytest.raises(
        TraceFileError,
        match=r"the rejected trace at g\.jsonl:2 extends the accepted trace at g\.jsonl:1, but --goal-at-end "
        "says a goal once met stays met",
    ):
        prepare(traces, goal_at_end=True)
    assert prepare(traces[:1], goal_at_end=True).goal_at_end
