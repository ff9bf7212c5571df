"""``rbp learn-bolt``: the exact JSON shape, formats, --compare in English, and errors as one JSON line."""

from __future__ import annotations

import itertools
import json

import pytest

from rbplatform.cli import main
from rbplatform.learning import trace_line
from rbplatform.logic import DFA, compile_dfa, equivalent, load_dfa

TARGET = "F(at_red & X F at_blue)"
DOMAIN = "G !(at_red & at_blue)"  # the traces below: one colour at a time


@pytest.fixture
def traces(tmp_path):
    """Every corridor-like trace of up to 3 steps (one colour cell at a time), labelled by the target."""
    dfa = compile_dfa(TARGET)
    path = tmp_path / "traces.jsonl"
    steps = [[], ["at_red"], ["at_blue"]]
    words = [w for k in range(4) for w in itertools.product(steps, repeat=k)]
    path.write_text("".join(trace_line(w, dfa.accepts([set(s) for s in w])) + "\n" for w in words))
    return path


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["learn-bolt", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_the_answer_is_the_compile_shape_plus_timing_and_provenance(capsys, traces) -> None:
    code, out, _ = _run(capsys, traces, "--compare", TARGET, "--domain", DOMAIN)
    assert code == 0
    record = json.loads(out)
    assert list(record) == [
        "atoms",
        "num_states",
        "initial",
        "accepting",
        "dead",
        "transitions",
        "learn_seconds",
        "provenance",
        "comparison",
    ]
    assert record["atoms"] == ["at_blue", "at_red"] and record["num_states"] == 3
    assert record["comparison"] == {"target": TARGET, "equivalent": True, "trace": None}
    assert record["provenance"] == {
        "algorithm": "rpni",
        "options": {},
        "traces": 40,
        "accepted": 8,
        "rejected": 32,
        "positive_words": 8,
        "negative_words": 32,
        "added_words": 0,
        "source": str(traces),
        "domain": DOMAIN,
        "prefix_closed_negatives": False,
        "goal_at_end": False,
    }
    assert isinstance(record["learn_seconds"], float)
    learned = DFA.from_dict(record)  # reads back as it was written
    assert equivalent(learned, TARGET, DOMAIN) and not equivalent(learned, TARGET)
    assert learned.extra["provenance"]["algorithm"] == "rpni"


def test_out_file_loads_as_a_dfa_and_text_explains_a_difference_in_english(capsys, traces, tmp_path) -> None:
    out_file = tmp_path / "learned.json"
    code, out, _ = _run(capsys, traces, "--algorithm", "edsm", "--out", out_file)
    assert (code, out) == (0, "")
    assert equivalent(load_dfa(out_file), TARGET, DOMAIN)
    code, out, _ = _run(capsys, traces, "--compare", "F at_blue", "--format", "text", "--fluents", "corridor")
    assert code == 0 and out.startswith("3 states over atoms at_blue, at_red; initial 0; accepting [2]")
    assert out.endswith(
        "Not equivalent to F at_blue: the target accepts and the learned bolt rejects the shortest trace "
        "that tells them apart, step 1: make blue cell true.\n"
    )
    code, out, _ = _run(capsys, traces, "--format", "dot")
    assert code == 0 and out.startswith("digraph DFA {")


def test_an_expert_and_a_domain_and_the_active_learner(capsys, tmp_path) -> None:
    expert = tmp_path / "expert.jsonl"
    expert.write_text('{"trace": [["at_red"], [], ["at_blue"]]}\n{"trace": [[], ["at_red"], ["at_blue"]]}\n')
    domain = "G !(at_red & at_blue)"
    code, out, _ = _run(capsys, expert, "--goal-at-end", "--domain", domain)
    assert code == 0 and json.loads(out)["provenance"]["added_words"] == 5
    code, out, _ = _run(capsys, expert, "--algorithm", "lstar", "--oracle", TARGET, "--domain", domain)
    record = json.loads(out)
    assert code == 0 and equivalent(DFA.from_dict(record), TARGET, domain)
    assert record["provenance"]["options"] == {"oracle": TARGET}


@pytest.mark.parametrize(
    ("lines", "args", "message"),
    [
        ('{"trace": [["a"]], "label": "no"}\n', (), "{f}:1: label must be true or false, not 'no'"),
        (
            '{"trace": [["a"]]}\n{"trace": [["a"]], "label": false}\n',
            (),
            "the traces at {f}:1 and {f}:2 are the",
        ),
        (
            '{"trace": [["a", "b"]]}\n{"trace": [], "label": false}\n',
            ("--domain", "G !(a & b)"),
            "{f}:1: the trace leaves the domain at step 1",
        ),
        ('{"trace": [["a"]]}\n', (), "no trace is rejected"),
        (
            '{"trace": [["a"]]}\n{"trace": [], "label": false}\n',
            ("--algorithm", "nope"),
            "no plugin named 'nope' in group 'rbplatform.learners'",
        ),
        (
            '{"trace": [["a"]]}\n{"trace": [], "label": false}\n',
            ("--option", "x"),
            "--option takes KEY=VALUE, not 'x'",
        ),
        (
            '{"trace": [["a"]]}\n{"trace": [], "label": false}\n',
            ("--domain", "G(a"),
            "unexpected end of formula",
        ),
        (
            '{"trace": [["a"]]}\n{"trace": [], "label": false}\n',
            ("--fluents", "corridor"),
            "unknown fluent 'a'",
        ),
    ],
)
def test_bad_input_is_one_json_error_and_status_2(capsys, tmp_path, lines, args, message) -> None:
    path = tmp_path / "bad.jsonl"
    path.write_text(lines)
    code, out, err = _run(capsys, path, *args)
    assert code == 2 and err == ""
    (record,) = [json.loads(line) for line in out.splitlines()]
    assert list(record) == ["error"] and message.format(f=path) in record["error"]


def test_a_missing_file_in_text_format_is_the_usual_error_line(capsys, tmp_path) -> None:
    code, out, err = _run(capsys, tmp_path / "none.jsonl", "--format", "text")
    assert code == 2 and out == ""
    assert err == f"rbp learn-bolt: error: cannot read {tmp_path / 'none.jsonl'}: No such file or directory\n"
