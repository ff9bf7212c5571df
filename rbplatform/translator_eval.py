"""Semantic evaluation of a translator (``rbp eval``): is each translation's language the gold's?

A data set is JSON Lines, one example per line: ``{"nl": "...", "ltl": "<gold formula>"}`` with an optional
``category`` (and any other fields, kept). A translation is correct when its minimal DFA and the gold's are
language-equivalent on non-empty traces, over the union of both formulas' atoms (so a translation that
mentions an extra fluent is wrong unless the fluent makes no difference). For every wrong translation the
report gives the shortest trace on which the two disagree.

>>> from rbplatform import plugins
>>> cfg = plugins.load("translators", "cfg")()   # the Baby Language grammar (plugin rbp-cfg)
>>> examples = [Example("go to a box", "F at_box"), Example("pick up a key", "F at_key")]
>>> report = evaluate_translator(cfg, examples, plugins.load("fluents", "babyai").vocabulary())
>>> report.correct, report.total, report.failures[0].formula, report.failures[0].trace
(1, 2, 'F picked_up_key', [['at_key']])
"""

from __future__ import annotations

import contextlib
import json
import statistics
import time
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rbplatform.errors import RbpError
from rbplatform.translate import Translator
from rbplatform.vocabulary import Vocabulary

if TYPE_CHECKING:
    from rbplatform.logic import Formula
    from rbplatform.logic.equivalence import Trace

NO_CATEGORY = "(none)"


class DatasetError(RbpError):
    """A data set file that cannot be read, naming the file and line."""


@dataclass(frozen=True)
class Example:
    """One line of a data set."""

    nl: str
    ltl: str
    category: str = NO_CATEGORY
    line: int = 0
    fields: dict[str, Any] = field(default_factory=dict)


def load_dataset(path: str | Path) -> list[Example]:
    """Read a JSON Lines data set; blank lines are skipped, every other line needs ``nl`` and ``ltl``."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise DatasetError(f"cannot read data set {path}: {exc.strerror}") from None
    examples = []
    for number, raw in enumerate(lines, 1):
        if not raw.strip():
            continue
        try:
            row = json.loads(raw)
        except json.JSONDecodeError as exc:
            raise DatasetError(f"{path}:{number}: not JSON ({exc.msg}, column {exc.colno})") from None
        missing = [k for k in ("nl", "ltl") if not isinstance(row, dict) or not isinstance(row.get(k), str)]
        if missing:
            raise DatasetError(
                f"{path}:{number}: an example needs string fields 'nl' and 'ltl' (missing {missing})"
            )
        extra = {k: v for k, v in row.items() if k not in ("nl", "ltl", "category")}
        examples.append(Example(row["nl"], row["ltl"], str(row.get("category", NO_CATEGORY)), number, extra))
    if not examples:
        raise DatasetError(f"data set {path} has no examples")
    return examples


def dataset_vocabulary(examples: Iterable[Example]) -> Vocabulary:
    """Every proposition of the gold formulas, each named by its words (``red_room`` -> "red room")."""
    atoms: set[str] = set()
    for ex in examples:
        atoms |= _gold(ex).atoms
    return Vocabulary.from_atoms(atoms, name="the data set's propositions")


def _gold(ex: Example) -> Formula:
    from rbplatform.logic import FormulaSyntaxError

    try:
        return _parse(ex.ltl)
    except FormulaSyntaxError as exc:
        raise DatasetError(f"line {ex.line}: the gold formula does not parse: {exc}") from None


@lru_cache(maxsize=8192)
def _parse(text: str) -> Formula:
    from rbplatform.logic import parse

    return parse(text)


def compare(gold: str, candidate: str) -> tuple[bool, Trace | None, str | None]:
    """(equivalent, shortest distinguishing trace, which side accepts it: "gold" or "translation")."""
    from rbplatform.logic import evaluate, shortest_difference

    f, g = _parse(gold), _parse(candidate)
    trace = shortest_difference(f, g)
    if trace is None:
        return True, None, None
    return False, trace, "gold" if evaluate(f, [set(s) for s in trace]) else "translation"


# --- the report --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Outcome:
    """How one example went."""

    example: Example
    correct: bool
    formula: str | None = None
    error: str | None = None
    trace: Trace | None = None
    accepted_by: str | None = None
    any_reading_correct: bool = False
    readings: int = 0
    seconds: float = 0.0
    alternative: str | None = None  # the data set's alternative reading that the translation matches

    def as_dict(self) -> dict[str, Any]:
        out = {
            "line": self.example.line,
            "nl": self.example.nl,
            "gold": self.example.ltl,
            "category": self.example.category,
            "correct": self.correct,
        }
        if self.error is not None:
            out["error"] = self.error
        else:
            out["formula"] = self.formula
            out["readings"] = self.readings
        if self.trace is not None:
            out["trace"] = self.trace
            out["accepted_by"] = self.accepted_by
        if self.alternative is not None:
            out["matches_alternative"] = self.alternative
        return out


@dataclass(frozen=True)
class Report:
    """Accuracy, per-category accuracy, failures and speed of one translator on one data set."""

    translator: str
    dataset: str
    outcomes: tuple[Outcome, ...]
    translate_seconds: float
    total_seconds: float

    @property
    def total(self) -> int:
        return len(self.outcomes)

    @property
    def correct(self) -> int:
        return sum(o.correct for o in self.outcomes)

    @property
    def accuracy(self) -> float:
        return self.correct / self.total if self.total else 0.0

    @property
    def answered(self) -> int:
        """Examples the translator gave a formula for (the rest it refused with an error)."""
        return sum(o.error is None for o in self.outcomes)

    @property
    def coverage(self) -> float:
        return self.answered / self.total if self.total else 0.0

    @property
    def precision(self) -> float:
        """Of the examples it answered, the fraction answered right: a wrong formula trains a wrong bolt,
        so a translator should refuse rather than guess."""
        return self.correct / self.answered if self.answered else 0.0

    @property
    def failures(self) -> list[Outcome]:
        return [o for o in self.outcomes if not o.correct]

    @property
    def sentences_per_second(self) -> float:
        return self.total / self.translate_seconds if self.translate_seconds > 0 else float("inf")

    def latency_ms(self) -> dict[str, float]:
        """Median, 95th percentile and maximum time per sentence, in milliseconds."""
        times = sorted(o.seconds * 1e3 for o in self.outcomes)
        p95 = times[min(len(times) - 1, int(0.95 * len(times)))]
        return {
            "median": statistics.median(times),
            "p95": p95,
            "max": times[-1],
            "mean": statistics.fmean(times),
        }

    def categories(self) -> dict[str, dict[str, float]]:
        totals, rights, answers = Counter(), Counter(), Counter()
        for o in self.outcomes:
            totals[o.example.category] += 1
            rights[o.example.category] += o.correct
            answers[o.example.category] += o.error is None
        return {
            c: {
                "total": totals[c],
                "correct": rights[c],
                "accuracy": rights[c] / totals[c],
                "answered": answers[c],
                "precision": rights[c] / answers[c] if answers[c] else 0.0,
            }
            for c in sorted(totals)
        }

    def as_dict(self, max_failures: int | None = None) -> dict[str, Any]:
        failures = self.failures[:max_failures] if max_failures is not None else self.failures
        return {
            "translator": self.translator,
            "dataset": self.dataset,
            "total": self.total,
            "correct": self.correct,
            "accuracy": self.accuracy,
            "any_reading_accuracy": sum(o.any_reading_correct for o in self.outcomes) / max(1, self.total),
            "errors": sum(o.error is not None for o in self.outcomes),
            "answered": self.answered,
            "coverage": self.coverage,
            "precision": self.precision,
            "sentences_per_second": self.sentences_per_second,
            "latency_ms": self.latency_ms(),
            "translate_seconds": self.translate_seconds,
            "total_seconds": self.total_seconds,
            "categories": self.categories(),
            "failures": [o.as_dict() for o in failures],
        }

    def render(self, max_failures: int = 20) -> str:
        """The report for people."""
        lat = self.latency_ms()
        lines = [
            f"translator {self.translator} on {self.dataset}: {self.correct}/{self.total} correct "
            f"({100 * self.accuracy:.1f}%), {sum(o.error is not None for o in self.outcomes)} untranslatable",
            f"answered {self.answered}/{self.total} (coverage {100 * self.coverage:.1f}%), of which "
            f"{self.correct} right (precision {100 * self.precision:.1f}%)",
            f"speed: {self.sentences_per_second:.0f} sentences/s; latency median {lat['median']:.3f} ms, "
            f"p95 {lat['p95']:.3f} ms, max {lat['max']:.3f} ms",
        ]
        cats = self.categories()
        if len(cats) > 1:
            width = max(len(c) for c in cats)
            lines.append("per category:")
            lines += [
                f"  {c.ljust(width)}  {int(s['correct'])}/{int(s['total'])}  {100 * s['accuracy']:.1f}%"
                f"  (precision {100 * s['precision']:.1f}% of {int(s['answered'])} answered)"
                for c, s in cats.items()
            ]
        failures = self.failures
        if failures:
            shown = f", the first {max_failures}" if len(failures) > max_failures else ""
            lines.append(f"failures ({len(failures)}{shown}):")
        for o in failures[:max_failures]:
            lines.append(f"  line {o.example.line}: {o.example.nl}")
            lines.append(f"    gold:  {o.example.ltl}")
            if o.error is not None:
                lines.append("    error: " + o.error.replace("\n", "\n           "))
                continue
            lines.append(f"    got:   {o.formula}")
            if o.trace is not None:
                steps = ", ".join("{" + ", ".join(s) + "}" for s in o.trace)
                lines.append(
                    f"    shortest distinguishing trace: {steps} (accepted by the {o.accepted_by} only)"
                )
            if o.alternative is not None:
                lines.append(f"    (equivalent to the data set's alternative reading {o.alternative})")
        return "\n".join(lines)


def evaluate_translator(
    translator: Translator,
    examples: Sequence[Example],
    vocabulary: Vocabulary | None = None,
    dataset: str = "<examples>",
    warm_up: bool = True,
) -> Report:
    """Translate every example and check it against its gold; ``vocabulary`` defaults to the gold atoms'.

    Latency is per ``translate`` call, after one untimed ``warm_up`` call; the DFA checks are not timed.
    An example may list ``alternatives`` (other acceptable readings of an ambiguous sentence): a wrong
    translation that is equivalent to one of them is reported as such, and still counted wrong.
    """
    from rbplatform.translate import TranslationError

    start = time.perf_counter()
    vocabulary = vocabulary if vocabulary is not None else dataset_vocabulary(examples)
    if warm_up and examples:  # one untimed call: a translator may build its parser or load models lazily
        with contextlib.suppress(TranslationError):
            translator.translate(examples[0].nl, vocabulary)
    outcomes = []
    translating = 0.0
    for ex in examples:
        gold = str(_gold(ex))
        t0 = time.perf_counter()
        try:
            translation = translator.translate(ex.nl, vocabulary)
        except TranslationError as exc:
            dt = time.perf_counter() - t0
            translating += dt
            outcomes.append(Outcome(ex, False, error=str(exc), seconds=dt))
            continue
        dt = time.perf_counter() - t0
        translating += dt
        formulas = [str(r.formula) for r in translation.readings]
        correct, trace, side = compare(gold, formulas[0])
        any_ok = correct or any(compare(gold, f)[0] for f in formulas[1:])
        alternative = None
        if not correct:
            alternatives = [str(_parse(a)) for a in ex.fields.get("alternatives", ())]
            alternative = next((a for a in alternatives if compare(a, formulas[0])[0]), None)
        outcomes.append(
            Outcome(ex, correct, formulas[0], None, trace, side, any_ok, len(formulas), dt, alternative)
        )
    name = getattr(translator, "name", type(translator).__name__)
    return Report(name, dataset, tuple(outcomes), translating, time.perf_counter() - start)
