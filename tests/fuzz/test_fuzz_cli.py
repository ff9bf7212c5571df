"""Fuzzing the streaming commands ``rbp compile -`` and ``rbp translate -``: one JSON object per non-blank
line, in order, each a result or ``{..., "error": ...}``; the stream goes on after a bad line, the exit status
is 1 when one failed, and nothing that looks like a traceback reaches standard error."""

from __future__ import annotations

import io
import json
import os
import re
import subprocess
import sys
import time

from hypothesis import given
from hypothesis import strategies as st

from rbplatform.cli import main
from rbplatform.logic import parse

from ..logic.strategies import formulas
from .fuzzing import PHRASES, SENTENCES, TOKENS, fuzz_settings, load_translator

INTERNAL = "internal error (please report it): "
# lines: no line breaks inside (the in-process stdin splits on "\n" only, a real one on "\r" too)
NO_BREAKS = st.characters(exclude_categories=(), exclude_characters="\n\r")


def _line(strategy: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    return strategy.map(lambda text: text.replace("\n", " ").replace("\r", " "))


formula_lines = st.one_of(
    formulas("abc", max_leaves=6).map(str),
    _line(st.lists(st.sampled_from(TOKENS), max_size=16).map(" ".join)),
    st.text(NO_BREAKS, max_size=40),
    st.just(""),
    st.just("   "),
)
sentence_lines = st.one_of(
    st.sampled_from(SENTENCES),
    _line(st.lists(st.sampled_from(PHRASES), max_size=14).map(" ".join)),
    st.text(NO_BREAKS, max_size=40),
    st.just(""),
)


def run_stream(monkeypatch, capsys, argv: list[str], lines: list[str]) -> tuple[int, list[dict], str]:
    """``main(argv)`` with ``lines`` on standard input: the exit status, the JSON rows, standard error."""
    monkeypatch.setattr(sys, "stdin", io.StringIO("".join(f"{line}\n" for line in lines)))
    code = main(argv)
    out, err = capsys.readouterr()
    return code, [json.loads(row) for row in out.splitlines()], err


def check_rows(lines: list[str], rows: list[dict], key: str, err: str) -> int:
    """One row per non-blank line, in order, a result or a clean error; returns how many failed."""
    expected = [line.strip() if key == "formula" else line for line in lines if line.strip()]
    assert len(rows) == len(expected), (lines, rows)
    failed = 0
    for line, row in zip(expected, rows, strict=True):
        if "error" in row:
            failed += 1
            assert set(row) == {key, "error"} and row[key] == line, row
            assert row["error"] and not row["error"].startswith(INTERNAL), row
        elif key == "formula":
            assert parse(row["formula"]) is parse(line) and len(row["transitions"]) == row["num_states"]
        else:
            assert row["text"] == line and parse(row["formula"]) is not None
    assert "Traceback" not in err and "Error:" not in err, err
    return failed


@fuzz_settings(60)
@given(st.lists(formula_lines, min_size=1, max_size=30))
def test_compile_stream_answers_every_line(monkeypatch, capsys, lines):
    code, rows, err = run_stream(monkeypatch, capsys, ["compile", "-", "--max-states", "2000"], lines)
    failed = check_rows(lines, rows, "formula", err)
    assert code == (1 if failed else 0)


@fuzz_settings(60)
@given(st.lists(sentence_lines, min_size=1, max_size=30))
def test_translate_stream_answers_every_line(monkeypatch, capsys, lines):
    argv = ["translate", "-", "--translator", "cfg", "--fluents", "babyai"]
    code, rows, err = run_stream(monkeypatch, capsys, argv, lines)
    failed = check_rows(lines, rows, "text", err)
    assert code == (1 if failed else 0)


def test_a_stream_where_every_line_succeeds_exits_with_status_0(monkeypatch, capsys):
    argv = ["translate", "-", "--translator", "cfg", "--fluents", "babyai"]
    assert run_stream(monkeypatch, capsys, argv, ["go to a box", "", "open a door"])[0] == 0
    assert run_stream(monkeypatch, capsys, ["compile", "-"], ["F a", " ", "G b"])[0] == 0


def test_translate_stream_with_the_lambda_translator(monkeypatch, capsys):
    lines = [*SENTENCES, " and ".join(["go to a ball"] * 9), "fetch", "", "go to a box"]
    argv = ["translate", "-", "--translator", "lambda", "--fluents", "babyai"]
    code, rows, err = run_stream(monkeypatch, capsys, argv, lines)
    assert check_rows(lines, rows, "text", err) >= 2 and code == 1
    assert "formula" in rows[-1]


def test_a_line_separator_in_a_sentence_does_not_split_its_json_line(monkeypatch, capsys):
    """Regression: rows were written with U+2028 (and U+0085, U+2029) raw, which str.splitlines() and
    JSON-lines readers take for line breaks (found by the fuzzer with "0\u2028")."""
    argv = ["translate", "-", "--translator", "cfg", "--fluents", "babyai"]
    code, rows, _ = run_stream(monkeypatch, capsys, argv, ["0\u2028", "go to\x85 a box\u2029"])
    assert code == 1 and [r["text"] for r in rows] == ["0\u2028", "go to\x85 a box\u2029"]


def test_undecodable_bytes_fail_on_their_line(monkeypatch, capsys):
    """Regression: with a strict decoder (PYTHONIOENCODING=utf-8:strict) an invalid UTF-8 byte raised
    UnicodeDecodeError out of the stream, with a traceback, losing the lines before it too."""
    data = b"go to a box\nopen \xff door\nopen a door\n"
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data), encoding="utf-8", errors="strict"))
    assert main(["translate", "-", "--translator", "cfg", "--fluents", "babyai"]) == 1
    out, err = capsys.readouterr()
    rows = [json.loads(row) for row in out.splitlines()]
    assert err == "" and [r["text"] for r in rows] == ["go to a box", "open \udcff door", "open a door"]
    assert rows[1]["error"].startswith(r"'\udcff' is not a word of the Baby Language")


def test_a_bug_on_one_line_is_an_error_line_and_the_stream_goes_on(monkeypatch, capsys):
    """A translator that raises something else than its TranslationError (here on purpose) gets an error line
    that says so, and the next line is translated."""
    cfg = load_translator("cfg")

    class Buggy:
        name = "buggy"

        def translate(self, text, vocabulary):
            if "box" in text:
                raise TypeError("no boxes today")
            return cfg.translate(text, vocabulary)

    monkeypatch.setattr("rbplatform.cli.translate.translator_from", lambda args: Buggy())
    argv = ["translate", "-", "--translator", "buggy", "--fluents", "babyai"]
    code, rows, err = run_stream(monkeypatch, capsys, argv, ["go to a ball", "go to a box", "open a door"])
    assert code == 1 and err == ""
    assert rows[1] == {"text": "go to a box", "error": f"{INTERNAL}TypeError: no boxes today"}
    assert [parse(r["formula"]) for r in (rows[0], rows[2])] == [parse("F at_ball"), parse("F opened_door")]


def test_a_bug_while_compiling_one_line_is_an_error_line(monkeypatch, capsys):
    from rbplatform.cli import compile as compile_cmd

    real = compile_cmd._record

    def record(text, args):
        if text == "F b":
            raise KeyError("b")
        return real(text, args)

    monkeypatch.setattr(compile_cmd, "_record", record)
    code, rows, err = run_stream(monkeypatch, capsys, ["compile", "-"], ["F a", "F b", "G c"])
    assert code == 1 and err == ""
    assert rows[1] == {"formula": "F b", "error": f"{INTERNAL}KeyError: 'b'"}
    assert [r["formula"] for r in rows] == ["F a", "F b", "G c"] and rows[2]["num_states"] == 2


def test_a_formula_too_big_to_compile_answers_with_an_error_line(monkeypatch, capsys):
    """The compiler's state bound stops a formula whose DFA is exponential, on its line."""
    huge = "G(a -> " + "X " * 25 + "b)"  # remembers the last 25 steps: 2**25 states
    start = time.process_time()
    code, rows, err = run_stream(monkeypatch, capsys, ["compile", "-"], [huge, "F a"])
    assert time.process_time() - start < 20
    assert err == "" and code == 1 and "max_states=100000" in rows[0]["error"] and rows[1]["num_states"] == 2


NASTY = [
    "F a",
    "!" * 3000 + "a",  # too deep: was a RecursionError traceback that ended the stream
    " & ".join(["a"] * 1000),
    "(" * 2000 + "a" + ")" * 2000,
    "G(a -> F b",
    "a" * 100_000,
    "end",
    "a ; b",
    "<X a>b",
    "\x00\x01\x02",
    "\ufeffF a",
    "F a\r",  # a line of its own: the real stdin reads "\r" as a line break
    "𝔸 & 🙂",
    "a W b M c",
    "  G b  ",
]


def test_the_installed_command_over_nasty_lines():
    """A real process, real bytes (an invalid UTF-8 byte too): every line answers, none ends the stream."""
    data = ("\n".join(NASTY) + "\n").encode() + b"F \xff c\nX a\n"
    proc = subprocess.run(
        [sys.executable, "-m", "rbplatform.cli", "compile", "-"],
        input=data,
        capture_output=True,
        timeout=300,
        check=False,
        env={**os.environ, "PYTHONIOENCODING": "utf-8:strict"},  # undecodable input must not end the stream
    )
    assert proc.stderr == b"", proc.stderr.decode(errors="replace")[-2000:]
    lines = re.split(r"\r\n|\r|\n", data.decode(errors="surrogateescape"))
    rows = [json.loads(row) for row in proc.stdout.decode().splitlines()]
    assert check_rows(lines, rows, "formula", "") == 11 and proc.returncode == 1
    errors = {r["formula"][:20]: r["error"] for r in rows if "error" in r}
    assert "nested too deeply" in errors["!" * 20] and "nested too deeply" in errors["a & a & a & a & a & "]
    assert "unexpected character '\\udcff'" in errors["F \udcff c"]
    ok = [r["formula"] for r in rows if "error" not in r]
    assert ok == ["F a", "a", "a" * 100_000, "F a", "G b", "X a"]
