"""``rbp translate --interactive``: the person checks a translation before it is used, and corrects it.

The dialogue shows the formula, what each of its atoms means (the referents), the subgoals of its minimal
DFA in English and, for an ambiguous sentence, every reading with a trace that tells the top two apart; then
it asks. Everything it shows and asks goes to ``ask``/``show`` (the CLI: standard error), so the accepted
translation is the only thing the command writes on standard output.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from rbplatform.errors import RbpError
from rbplatform.translate import Reading, Translation, Translator
from rbplatform.vocabulary import Vocabulary

QUESTION = "Is this what you mean? [y]es, [n]o, or type a correction (or a reading's number): "
WHAT_CHANGES = "What should change? "
NOT_CONFIRMED = "no translation was confirmed"

Ask = Callable[[str], "str | None"]  # prompt -> the answer without its newline, or None at end of input


def task_structure(formula: Any, vocabulary: Vocabulary) -> str:
    """The subgoal sequence of ``formula``'s minimal DFA in English ("I should …, then ….")."""
    from rbplatform.logic import compile_dfa
    from rbplatform.logic.render import explain

    try:
        return explain(compile_dfa(formula), vocabulary.describe)
    except RbpError as exc:
        return f"(no task structure: {exc})"


def trace_english(trace: Sequence[Sequence[str]], vocabulary: Vocabulary) -> str:
    """A trace as steps in English: "first: be at the box; then: none of the referents"."""
    steps = [" and ".join(vocabulary.describe(a) for a in step) or "none of the referents" for step in trace]
    return "; ".join(f"{'first' if i == 0 else 'then'}: {s}" for i, s in enumerate(steps))


def difference_english(first: Reading, second: Reading, vocabulary: Vocabulary) -> str | None:
    """The shortest trace on which two readings disagree, and which one it satisfies; None if none."""
    from rbplatform.logic import compile_dfa
    from rbplatform.logic.equivalence import shortest_difference

    try:
        trace = shortest_difference(first.formula, second.formula)
    except RbpError as exc:
        return f"(cannot compare them: {exc})"
    if trace is None:
        return None
    atoms = sorted(first.formula.atoms | second.formula.atoms)
    yes, no = (1, 2) if compile_dfa(first.formula, atoms=atoms).accepts(trace) else (2, 1)
    return f"{trace_english(trace, vocabulary)} — reading {yes} is satisfied, reading {no} is not"


def describe(t: Translation, vocabulary: Vocabulary) -> str:
    """What the person checks: formula, referents, task structure, and the readings when ambiguous."""
    lines = [f"formula: {t.formula}", "referents:"]
    atoms = sorted(set().union(*(r.formula.atoms for r in t.readings)))
    lines += [f"  {a}: {vocabulary.describe(a)}" for a in atoms] or ["  (none)"]
    lines.append(f"task: {task_structure(t.formula, vocabulary)}")
    if t.ambiguous:
        lines.append(f"readings ({len(t.readings)}):")
        for k, r in enumerate(t.readings, 1):
            lines += [
                f"  {k}. {r.score:.3f}  {r.formula}",
                f"     task: {task_structure(r.formula, vocabulary)}",
            ]
        diff = difference_english(t.readings[0], t.readings[1], vocabulary)
        if diff:
            lines.append(f"readings 1 and 2 differ on: {diff}")
    return "\n".join(lines)


def choose(t: Translation, k: int) -> Translation:
    """``t`` with its ``k``-th reading (from 1) first, the others after it in their order."""
    chosen = t.readings[k - 1]
    return replace(t, readings=(chosen, *(r for r in t.readings if r is not chosen)))


def retry(
    translator: Translator, text: str, vocabulary: Vocabulary, history: Sequence[tuple[Translation, str]]
) -> Translation:
    """The translator's ``revise`` of the sentence ``text`` (optional: it sees the history, the last
    correction included) or, without one, the last correction translated as a rephrased sentence."""
    revise = getattr(translator, "revise", None)
    if callable(revise):
        return revise(text, vocabulary, tuple(history))
    return translator.translate(history[-1][1], vocabulary)


def dialogue(
    translator: Translator,
    vocabulary: Vocabulary,
    text: str,
    ask: Ask,
    show: Callable[[str], None],
    max_rounds: int = 5,
) -> tuple[Translation, list[dict[str, str]]] | None:
    """Translate ``text``, show it and ask until the person accepts a translation (returned with the
    history: one ``{"answer", "formula"}`` per question answered) or gives up: end of input, two empty
    answers in a row, or ``max_rounds`` questions without a yes (None)."""
    current = translator.translate(text, vocabulary)
    history: list[tuple[Translation, str]] = []
    interaction: list[dict[str, str]] = []
    for round_ in range(max_rounds):
        show(("\n" if round_ else "") + describe(current, vocabulary))
        answer = _answer(ask, QUESTION)
        if answer is None:
            return None
        entry = {"answer": answer, "formula": str(current.formula)}
        interaction.append(entry)
        if answer.lower() in ("y", "yes"):
            return current, interaction
        if answer.isdigit() and 1 <= int(answer) <= len(current.readings):
            chosen = choose(current, int(answer))
            entry["formula"] = str(chosen.formula)
            return chosen, interaction
        if answer.lower() in ("n", "no"):
            answer = _answer(ask, WHAT_CHANGES)
            if answer is None:
                return None
            entry["answer"] = answer
        history.append((current, answer))
        try:
            current = retry(translator, text, vocabulary, history)
        except RbpError as exc:
            entry["error"] = str(exc)
            show(f"the correction could not be translated: {exc}\n(keeping the previous translation)")
    show(f"no yes after {max_rounds} rounds")
    return None


def _answer(ask: Ask, prompt: str) -> str | None:
    """The next non-empty answer, stripped; an empty line asks again, and a second one (or the end of the
    input) gives None."""
    for _ in range(2):
        answer = ask(prompt)
        if answer is None:
            return None
        if answer.strip():
            return answer.strip()
    return None
