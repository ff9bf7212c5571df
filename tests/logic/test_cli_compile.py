"""``rbp compile``: the JSON contract, JSON lines from standard input, the other formats, errors."""

from __future__ import annotations

import io
import json
import subprocess
import sys

import pytest

from rbplatform.cli import main


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["compile", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_contract(capsys):
    code, out, _ = run_cli(capsys, "G(a -> F b)")
    assert code == 0
    record = json.loads(out)
    seconds = record.pop("compile_seconds")
    assert isinstance(seconds, float) and 0 <= seconds < 10
    assert record == {
        "formula": "G(a -> F b)",
        "atoms": ["a", "b"],
        "num_states": 2,
        "initial": 0,
        "accepting": [0],
        "dead": [],
        "transitions": [[0, 1, 0, 0], [1, 1, 0, 0]],
    }


def test_formula_is_printed_back_in_canonical_form(capsys):
    _, out, _ = run_cli(capsys, "(a) U ((b))", "--format", "json")
    assert json.loads(out)["formula"] == "a U b"


def test_atoms_option(capsys):
    _, out, _ = run_cli(capsys, "F a", "--atoms", "b,a")
    record = json.loads(out)
    assert record["atoms"] == ["b", "a"] and record["transitions"] == [[0, 0, 1, 1], [1, 1, 1, 1]]


def test_malformed_formula_gives_a_caret_and_a_nonzero_exit(capsys):
    code, out, err = run_cli(capsys, "G(a -> F b")
    assert code == 2 and out == ""
    lines = err.strip().split("\n")
    assert lines[0] == "rbp compile: error: unexpected end of formula; expected ')' at column 11"
    assert lines[1:] == ["  G(a -> F b", "            ^"]


def test_stdin_gives_one_json_object_per_line_and_errors_inline(capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdin", io.StringIO("F a\nG(a ->\n\nX a & b\n"))
    code, out, _ = run_cli(capsys, "-")
    assert code == 1  # one line failed
    records = [json.loads(line) for line in out.splitlines()]
    assert [r["formula"] for r in records] == ["F a", "G(a ->", "X a & b"]
    assert records[0]["num_states"] == 2 and records[2]["num_states"] == 4
    assert set(records[1]) == {"formula", "error"} and "column 7" in records[1]["error"]


def test_max_states_error_is_reported(capsys):
    code, _, err = run_cli(capsys, " & ".join(f"F a{i}" for i in range(9)), "--max-states", "20")
    assert code == 2 and "max_states=20" in err


@pytest.mark.parametrize(("fmt", "start"), [("dot", "digraph DFA {"), ("text", "3 states over atoms a, b")])
def test_other_formats(capsys, fmt, start):
    code, out, _ = run_cli(capsys, "F(a & X F b)", "--format", fmt)
    assert code == 0 and out.startswith(start)


def test_svg_to_a_file(capsys, tmp_path):
    target = tmp_path / "dfa.svg"
    code, out, _ = run_cli(capsys, "a U b", "--format", "svg", "--out", str(target))
    assert code == 0 and out == ""
    assert "<svg" in target.read_text()


def test_stdin_lines_through_the_installed_command(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "rbplatform.cli", "compile", "-"],
        input="G(a -> F b)\nF(\n",
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    lines = proc.stdout.splitlines()
    assert proc.returncode == 1 and len(lines) == 2
    assert json.loads(lines[0])["transitions"] == [[0, 1, 0, 0], [1, 1, 0, 0]]
    assert "error" in json.loads(lines[1])


def test_a_fluents_plugins_vocabulary_checks_the_atoms_and_gives_the_english(capsys):
    code, out, _ = run_cli(capsys, "F(at_red & X F at_end)", "--fluents", "corridor", "--format", "text")
    assert code == 0
    assert out.splitlines()[-1] == "I should make red cell true, then make end true."
    code, _, err = run_cli(capsys, "F at_rde", "--fluents", "corridor")
    assert code == 2
    assert err.startswith("rbp compile: error: unknown fluent 'at_rde' in the corridor fluents; did you mean")
    assert "at_red" in err
