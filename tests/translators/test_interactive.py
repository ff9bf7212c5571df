"""``rbp translate --interactive``: the person checks the translation (referents, subgoals, readings) and
accepts it, picks a reading or corrects it; only the accepted translation goes to standard output."""

from __future__ import annotations

import json
import os
import pty
import select
import subprocess
import sys
import time
from typing import ClassVar

import pytest

from rbplatform.cli import main
from rbplatform.cli.interactive import QUESTION, WHAT_CHANGES, dialogue
from rbplatform.logic import parse
from rbplatform.translate import Reading, Translation, TranslationError, Translator
from rbplatform.vocabulary import Vocabulary

RBP = [sys.executable, "-m", "rbplatform.cli", "translate", "--interactive", "--translator", "cfg"]
BABYAI = ["--fluents", "babyai"]
PROMPT = "Is this what you mean?"
TIMEOUT = 60.0  # seconds for one answer of the command (start-up included) on a loaded machine


class Terminal:
    """``rbp`` with its stdin and stderr on a real pseudo-terminal and its stdout on a pipe."""

    def __init__(self, *args: str):
        master, slave = pty.openpty()
        self.master = master
        self.proc = subprocess.Popen(
            [*RBP, *args], stdin=slave, stdout=subprocess.PIPE, stderr=slave, close_fds=True
        )
        os.close(slave)
        self.screen = ""

    def expect(self, text: str) -> str:
        """Read the terminal until ``text`` appears after what was read before; the new part."""
        start = len(self.screen)
        deadline = time.monotonic() + TIMEOUT
        while text not in self.screen[start:]:
            left = deadline - time.monotonic()
            if left <= 0 or not self._read(left):
                raise AssertionError(f"{text!r} did not appear; the terminal shows:\n{self.screen[start:]}")
        return self.screen[start:]

    def type(self, keys: str) -> None:
        os.write(self.master, keys.encode())

    def finish(self) -> tuple[int, str]:
        """The exit status and the standard output, the rest of the terminal read into ``screen``."""
        try:
            out, _ = self.proc.communicate(timeout=TIMEOUT)
        finally:
            self.proc.kill()
        while self._read(0.5):
            pass
        os.close(self.master)
        return self.proc.returncode, out.decode()

    def _read(self, timeout: float) -> bool:
        ready, _, _ = select.select([self.master], [], [], timeout)
        if not ready:
            return False
        try:
            data = os.read(self.master, 4096)
        except OSError:  # EIO: the command closed the terminal
            return False
        self.screen += data.decode(errors="replace").replace("\r\n", "\n")
        return bool(data)


def test_the_person_sees_referents_and_subgoals_and_accepts():
    term = Terminal("go to a box and open the red door", *BABYAI)
    shown = term.expect(PROMPT)
    assert f"formula: {parse('F at_box & F opened_red_door')}" in shown
    assert "referents:\n  at_box: be at the box\n  opened_red_door: have opened the red door\n" in shown
    assert "task: I should " in shown and "be at the box" in shown.split("task: ")[1]
    term.type("y\n")
    status, out = term.finish()
    assert status == 0
    assert out.splitlines()[:2] == [
        f"formula: {parse('F at_box & F opened_red_door')}",
        "atoms: at_box, opened_red_door",
    ]
    assert PROMPT not in out and "referents" not in out  # stdout carries the accepted translation only


def test_a_correction_is_translated_shown_and_accepted_with_its_history():
    term = Terminal("go to the red ball", *BABYAI, "--format", "json")
    assert "at_red_ball: be at the red ball" in term.expect(PROMPT)
    term.type("go to the blue ball\n")
    again = term.expect(PROMPT)
    assert "formula: F at_blue_ball\n" in again and "at_blue_ball: be at the blue ball" in again
    assert "task: I should be at the blue ball." in again
    term.type("yes\n")
    status, out = term.finish()
    assert status == 0
    row = json.loads(out)
    assert parse(row["formula"]) is parse("F at_blue_ball") and row["text"] == "go to the blue ball"
    assert row["interaction"] == [
        {"answer": "go to the blue ball", "formula": "F at_red_ball"},
        {"answer": "yes", "formula": "F at_blue_ball"},
    ]


def test_no_then_a_correction():
    term = Terminal("open the door", *BABYAI, "--format", "json")
    term.expect(PROMPT)
    term.type("n\n")
    term.expect(WHAT_CHANGES.strip())
    term.type("open the yellow door\n")
    assert "formula: F opened_yellow_door" in term.expect(PROMPT)
    term.type("y\n")
    status, out = term.finish()
    assert status == 0
    assert [e["answer"] for e in json.loads(out)["interaction"]] == ["open the yellow door", "y"]


def test_end_of_input_without_a_yes_confirms_nothing():
    term = Terminal("go to the red ball", *BABYAI)
    term.expect(PROMPT)
    term.type("go to\n")  # a correction that fails: shown, and the dialogue goes on with the old translation
    shown = term.expect(PROMPT)
    assert "the correction could not be translated: the sentence ends too early" in shown
    assert "formula: F at_red_ball" in shown
    term.type("\x04")  # Ctrl-D: the end of the terminal's input
    status, out = term.finish()
    assert status == 1 and out == ""
    assert term.screen.rstrip().endswith("rbp translate: no translation was confirmed")


def test_through_a_pipe_only_the_result_is_on_stdout():
    proc = subprocess.run(
        [*RBP, "go to a box and open a door", *BABYAI, "--format", "json"],
        input="y\n",
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    row = json.loads(proc.stdout)  # the whole of stdout is the one JSON line
    assert parse(row["formula"]) is parse("F at_box & F opened_door")
    assert row["interaction"] == [{"answer": "y", "formula": row["formula"]}]
    assert "referents:" in proc.stderr and f"{QUESTION}y\n" in proc.stderr  # answers echoed after prompts


def test_the_sentence_must_not_be_stdin(capsys):
    assert main(["translate", "-", "--interactive", "--translator", "cfg", *BABYAI]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rbp translate: error: --interactive reads its answers from standard input")
    assert err.count("\n") == 1


def test_help_names_the_flags(capsys):
    with pytest.raises(SystemExit):
        main(["translate", "--help"])
    out = capsys.readouterr().out
    assert "--interactive" in out and "--max-rounds" in out


# ------------------------------------------------------------------------ the dialogue, in process

VOCAB = Vocabulary.from_atoms(["a", "b"], english={"a": "be at the box", "b": "have opened the box"})


def answers(*lines: str):
    """An ``ask`` that answers ``lines`` in turn, then reaches the end of input; it records the prompts."""
    it = iter(lines)

    def ask(prompt: str) -> str | None:
        ask.prompts.append(prompt)
        return next(it, None)

    ask.prompts = []
    return ask


class Ambiguous:
    """Two readings of "go to a box and immediately open it"; corrections are sentences of ``table``."""

    name = "ambiguous"
    table: ClassVar[dict[str, str]] = {"go to a box": "F a", "open a box": "F b"}

    def translate(self, text: str, vocabulary: Vocabulary) -> Translation:
        if text in self.table:
            return Translation(text, (Reading(parse(self.table[text])),), self.name)
        if text == "go to a box and immediately open it":
            readings = (Reading(parse("F(a & X b)"), 0.9), Reading(parse("F a & X b"), 0.1))
            return Translation(text, readings, self.name)
        raise TranslationError("not a sentence of the table", text, (0, len(text)))


def test_readings_with_a_distinguishing_trace_and_a_choice():
    shown: list[str] = []
    result = dialogue(Ambiguous(), VOCAB, "go to a box and immediately open it", answers("2"), shown.append)
    assert result is not None
    translation, interaction = result
    assert translation.formula is parse("F a & X b") and len(translation.readings) == 2
    assert interaction == [{"answer": "2", "formula": str(parse("F a & X b"))}]
    text = shown[0]
    assert "referents:\n  a: be at the box\n  b: have opened the box\n" in text
    assert "task: I should be at the box, then have opened the box." in text
    assert f"  1. 0.900  {parse('F(a & X b)')}" in text and f"  2. 0.100  {parse('F a & X b')}" in text
    assert (
        "readings 1 and 2 differ on: first: none of the referents; "
        "then: be at the box and have opened the box — reading 2 is satisfied, reading 1 is not"
    ) in text


def test_giving_up():
    sentence = "go to a box and immediately open it"
    assert dialogue(Ambiguous(), VOCAB, sentence, answers("", ""), print) is None  # two empty lines
    assert dialogue(Ambiguous(), VOCAB, sentence, answers("n", "", ""), print) is None
    ask = answers("", "go to a box", "open a box", "y")
    assert dialogue(Ambiguous(), VOCAB, sentence, ask, print, max_rounds=2) is None  # no yes in 2 rounds
    assert ask.prompts == [QUESTION] * 3  # the "y" is never read
    # a failed correction keeps the previous translation, and the error is in the history
    translation, interaction = dialogue(Ambiguous(), VOCAB, sentence, answers("fetch it", "1"), print)
    assert translation.formula is parse("F(a & X b)")
    assert interaction[0]["error"].startswith("not a sentence of the table")


class Reviser(Ambiguous):
    """A translator with ``revise``: it sees every earlier translation with the correction given to it."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, list[tuple[str, str]]]] = []

    def revise(self, text: str, vocabulary: Vocabulary, history) -> Translation:
        self.calls.append((text, [(t.text, correction) for t, correction in history]))
        return Translation(text, (Reading(parse("F b" if len(history) == 1 else "F(a & F b)")),), self.name)


def test_revise_receives_the_history():
    reviser = Reviser()
    assert isinstance(reviser, Translator) and isinstance(Ambiguous(), Translator)  # revise is optional
    ask = answers("only the opening", "n", "first the box, then open it", "y")
    translation, interaction = dialogue(reviser, VOCAB, "go to a box and immediately open it", ask, print)
    assert translation.formula is parse("F(a & F b)")
    sentence = "go to a box and immediately open it"
    assert reviser.calls == [  # the sentence itself is revised; the corrections are the history
        (sentence, [(sentence, "only the opening")]),
        (sentence, [(sentence, "only the opening"), (sentence, "first the box, then open it")]),
    ]
    assert [e["answer"] for e in interaction] == ["only the opening", "first the box, then open it", "y"]
    assert [e["formula"] for e in interaction] == [str(parse("F(a & X b)")), "F b", str(parse("F(a & F b)"))]
