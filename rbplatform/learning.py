"""Bolts learned from traces: labelled traces, the sample a learner sees, and the learners' contract.

A *trace file* holds JSON lines ``{"trace": [[atoms true at step 1], [at step 2], ...], "label": true}``;
a missing label means an expert's trace, i.e. accepted. Steps are the fluents after each action, as a bolt
reads them (``docs/bolts.md``); ``[]`` is the empty trace.

:func:`prepare` turns traces into a :class:`Sample` of accepted and rejected *words* (tuples of valuation
ints over ``atoms``: bit ``i`` set iff ``atoms[i]`` is true), with two optional additions that make learning
from few traces work:

* ``prefix_closed_negatives``: for a co-safety goal (once satisfied, it stays satisfied: ``F(a & F b)``)
  no prefix of a rejected trace can be accepted, so every prefix of a rejected trace, the empty one
  included, is added as rejected;
* ``goal_at_end``: each accepted trace reaches its goal only at its last step (an expert that stops as soon
  as it is done), so every proper prefix of an accepted trace, the empty one included, is rejected — what
  lets a learner use expert-only positives. The goal, once met, stays met (co-safety): :func:`learn` makes
  the learned DFA's accepting states absorbing (the traces never show what follows the goal, and without
  this a minimal DFA may read "the goal holds at the last step" instead of "the goal was reached").

A *domain* (a DFA of the traces the environment can produce: columns cleared one at a time, never
uncleared) restricts everything: a trace outside it is an error, added words outside it are dropped (they
cannot happen, so any answer on them is right), and learners and comparisons may treat every trace
outside it as a don't-care (:func:`rbplatform.logic.equivalence.shortest_difference`).

Learners are plugins of the entry-point group ``rbplatform.learners``: ``factory(**options) -> Learner``,
``learner.learn(sample, atoms, domain) -> DFA``. :func:`learn` checks the options, times the learner, checks
its DFA agrees with every word of the sample and returns it minimal, with its provenance.

>>> traces = parse_traces(['{"trace": [["a"], ["b"]]}', '{"trace": [["b"]], "label": false}'])
>>> sample = prepare(traces, prefix_closed_negatives=True)
>>> sample.atoms, sample.positive, sample.negative
(('a', 'b'), ((1, 2),), ((), (2,)))
"""

from __future__ import annotations

import inspect
import json
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from rbplatform import plugins
from rbplatform.errors import RbpError

if TYPE_CHECKING:
    from rbplatform.logic import DFA, Formula

Word = tuple[int, ...]
TRACE_KEYS = frozenset({"trace", "label"})


class TraceFileError(RbpError):
    """A trace file that cannot be read, or traces that contradict each other or the options."""


class LearningError(RbpError):
    """A learner that cannot run as asked, or whose DFA disagrees with its sample."""


@dataclass(frozen=True)
class LabelledTrace:
    """One trace: the atoms true at each step, its label, and where it was read (``file:line``)."""

    steps: tuple[frozenset[str], ...]
    label: bool
    where: str = "trace"

    @property
    def atoms(self) -> frozenset[str]:
        return frozenset().union(*self.steps)


# ----------------------------------------------------------------------------------------- reading


def parse_traces(lines: Iterable[str], name: str = "<traces>") -> list[LabelledTrace]:
    """The traces of JSON lines (blank lines skipped); errors name ``name:line``."""
    traces = [_parse_line(line, f"{name}:{i}") for i, line in enumerate(lines, 1) if line.strip()]
    if not traces:
        raise TraceFileError(
            f'{name}: no traces (one JSON object a line: {{"trace": [[...], ...], "label": ...}})'
        )
    return traces


def read_traces(path: str | Path) -> list[LabelledTrace]:
    """The traces of a JSON-lines file (see the module docstring)."""
    try:
        with open(path, encoding="utf-8") as f:
            return parse_traces(f, str(path))
    except (OSError, UnicodeDecodeError) as exc:
        raise TraceFileError(f"cannot read {path}: {getattr(exc, 'strerror', None) or exc}") from None


def _parse_line(line: str, where: str) -> LabelledTrace:
    from rbplatform.logic.syntax import is_atom_name

    try:
        data = json.loads(line)
    except json.JSONDecodeError as exc:
        raise TraceFileError(f"{where}: not JSON: {exc}") from None
    if not isinstance(data, dict) or "trace" not in data:
        raise TraceFileError(f'{where}: expected an object {{"trace": [[atoms], ...], "label": true|false}}')
    unknown = sorted(set(data) - TRACE_KEYS)
    if unknown:
        raise TraceFileError(f"{where}: unknown key(s) {unknown}; a trace has 'trace' and 'label'")
    label = data.get("label", True)
    if not isinstance(label, bool):
        raise TraceFileError(f"{where}: label must be true or false, not {label!r}")
    steps = data["trace"]
    if not isinstance(steps, list):
        raise TraceFileError(
            f"{where}: trace must be a list of steps (lists of the atoms true), not {steps!r}"
        )
    out = []
    for i, step in enumerate(steps, 1):
        if not isinstance(step, list):
            raise TraceFileError(f"{where}: step {i} must be a list of the atoms true, not {step!r}")
        for atom in step:
            if not is_atom_name(atom):
                raise TraceFileError(f"{where}: step {i}: {atom!r} is not an atom name ([a-z][a-z0-9_]*)")
        out.append(frozenset(step))
    return LabelledTrace(tuple(out), label, where)


def trace_line(steps: Sequence[Iterable[str]], label: bool) -> str:
    """One line of a trace file (atoms sorted), e.g. what ``rbp-eval --record`` writes."""
    return json.dumps({"trace": [sorted(step) for step in steps], "label": bool(label)})


# ------------------------------------------------------------------------------------------ sample


@dataclass(frozen=True)
class Sample:
    """What a learner learns from: accepted and rejected words over ``atoms`` (sorted, no duplicates).

    ``where`` maps each word to the trace it came from (``file:line``, or how it was added).
    """

    atoms: tuple[str, ...]
    positive: tuple[Word, ...]
    negative: tuple[Word, ...]
    counts: dict[str, int] = field(default_factory=dict)
    where: dict[Word, str] = field(default_factory=dict, repr=False, compare=False)
    goal_at_end: bool = False

    def labelled(self) -> list[tuple[Word, bool]]:
        """Every word with its label, accepted first."""
        return [(w, True) for w in self.positive] + [(w, False) for w in self.negative]

    @property
    def letters(self) -> tuple[int, ...]:
        """The valuations that occur in some word, sorted."""
        return tuple(sorted({v for w, _ in self.labelled() for v in w}))


def encode(steps: Iterable[Iterable[str]], atoms: Sequence[str]) -> Word:
    """A trace as a word of valuation ints over ``atoms``."""
    position = {a: i for i, a in enumerate(atoms)}
    return tuple(sum(1 << position[a] for a in step) for step in steps)


def decode(word: Word, atoms: Sequence[str]) -> list[list[str]]:
    """A word as the atoms true at each step."""
    return [[a for i, a in enumerate(atoms) if v >> i & 1] for v in word]


def prepare(
    traces: Sequence[LabelledTrace],
    atoms: Sequence[str] | None = None,
    domain: DFA | None = None,
    *,
    prefix_closed_negatives: bool = False,
    goal_at_end: bool = False,
    both_labels: bool = True,
) -> Sample:
    """The sample of ``traces`` over ``atoms`` (default: the atoms they use and the domain's, sorted).

    Raises :class:`TraceFileError` for an atom outside ``atoms``, a trace outside ``domain``, one word with
    both labels (named with both traces and the option that added one), and — with ``both_labels``, for
    passive learners — a sample with no accepted or no rejected word (any one-state DFA would fit it).
    """
    seen = frozenset().union(*(t.atoms for t in traces))
    atoms = tuple(atoms) if atoms is not None else tuple(sorted(seen | set(domain.atoms if domain else ())))
    if domain is not None:
        domain = _domain_over(domain, atoms)
    labels: dict[Word, tuple[bool, str]] = {}
    for t in traces:
        outside = sorted(t.atoms - set(atoms))
        if outside:
            raise TraceFileError(f"{t.where}: atom(s) {outside} are not in the alphabet {list(atoms)}")
        word = encode(t.steps, atoms)
        if domain is not None:
            _check_in_domain(word, domain, t.where, atoms)
        _add(labels, word, t.label, t.where, None)
    explicit = len(labels)
    for word, (label, where) in list(labels.items()):
        if prefix_closed_negatives and not label:
            for i in range(len(word)):
                _add_derived(labels, word[:i], where, "--prefix-closed-negatives", domain)
        if goal_at_end and label:
            for i in range(len(word)):
                _add_derived(labels, word[:i], where, "--goal-at-end", domain)
    positive = tuple(sorted(w for w, (label, _) in labels.items() if label))
    negative = tuple(sorted(w for w, (label, _) in labels.items() if not label))
    if goal_at_end:
        _check_goal_stays_met(labels, set(positive), negative)
    if both_labels and (not positive or not negative):
        which = "accepted" if not positive else "rejected"
        hint = " (label failures false, or give --goal-at-end for an expert's traces)" if positive else ""
        raise TraceFileError(f"no trace is {which}: every one-state DFA would fit the traces{hint}")
    counts = {
        "traces": len(traces),
        "accepted": sum(t.label for t in traces),
        "rejected": sum(not t.label for t in traces),
        "positive_words": len(positive),
        "negative_words": len(negative),
        "added_words": len(labels) - explicit,
    }
    origin = {w: where for w, (_, where) in labels.items()}
    return Sample(atoms, positive, negative, counts, origin, goal_at_end)


def _check_goal_stays_met(labels: dict, positive: set[Word], negative: Sequence[Word]) -> None:
    for word in negative:
        for i in range(len(word)):
            if word[:i] in positive:
                raise TraceFileError(
                    f"the rejected trace at {labels[word][1]} extends the accepted trace at "
                    f"{labels[word[:i]][1]}, but --goal-at-end says a goal once met stays met"
                )


def _add(labels: dict, word: Word, label: bool, where: str, option: str | None) -> None:
    known = labels.get(word)
    if known is None:
        labels[word] = (label, where)
    elif known[0] != label:
        raise TraceFileError(f"the traces at {known[1]} and {where} are the same but labelled differently")


def _add_derived(labels: dict, word: Word, source: str, option: str, domain: DFA | None) -> None:
    if domain is not None and not domain.accepts(word):
        return  # cannot happen: a don't-care
    known = labels.get(word)
    if known is None:
        labels[word] = (False, f"a prefix of {source} ({option})")
    elif known[0]:
        rule = (
            "every prefix of a rejected trace is rejected (a co-safety goal)"
            if option == "--prefix-closed-negatives"
            else "an accepted trace reaches its goal only at its last step"
        )
        raise TraceFileError(
            f"the accepted trace at {known[1]} is a prefix of the trace at {source}, but {option} says "
            f"{rule}: drop the option or fix the labels"
        )


def _check_in_domain(word: Word, domain: DFA, where: str, atoms: Sequence[str]) -> None:
    states = domain.run(word)
    for i, q in enumerate(states[1:], 1):
        if q in domain.dead:
            step = decode(word[i - 1 : i], atoms)[0]
            raise TraceFileError(
                f"{where}: the trace leaves the domain at step {i} ({step or 'no atom true'}): "
                "the environment cannot produce it"
            )
    if states[-1] not in domain.accepting:
        raise TraceFileError(f"{where}: the trace is outside the domain: the environment cannot produce it")


def _domain_over(domain: DFA, atoms: Sequence[str]) -> DFA:
    outside = sorted(set(domain.atoms) - set(atoms))
    if outside:
        raise TraceFileError(f"the domain mentions {outside}, which are not in the alphabet {list(atoms)}")
    return domain.with_atoms(atoms)


def as_dfa(what: str | Formula | DFA, atoms: Sequence[str] | None = None, role: str = "domain") -> DFA:
    """A formula (text or parsed), a DFA JSON file's path or a DFA, as a DFA (over ``atoms`` if given)."""
    from rbplatform.logic import DFA, compile_dfa, load_dfa

    if isinstance(what, str) and what.endswith(".json"):
        dfa = load_dfa(what)
    elif isinstance(what, DFA):
        dfa = what
    else:
        dfa = compile_dfa(what)
    if atoms is None:
        return dfa
    outside = sorted(set(dfa.atoms) - set(atoms))
    if outside:
        raise LearningError(f"the {role} mentions {outside}, which are not in the alphabet {list(atoms)}")
    return dfa.with_atoms(atoms)


# ---------------------------------------------------------------------------------------- learners


@runtime_checkable
class Learner(Protocol):
    """What a ``rbplatform.learners`` factory returns."""

    def learn(self, sample: Sample, atoms: tuple[str, ...], domain: DFA | None) -> DFA:
        """A complete DFA over ``atoms`` that accepts ``sample.positive`` and rejects ``sample.negative``."""
        ...


@dataclass
class Learned:
    """A learned DFA (minimal), the learner's seconds and how it was obtained."""

    dfa: DFA
    seconds: float
    provenance: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        """The ``rbp compile --format json`` shape plus ``learn_seconds`` and ``provenance``."""
        return {**self.dfa.as_dict(), "learn_seconds": round(self.seconds, 6), "provenance": self.provenance}


def load_learner(name: str, options: dict[str, Any] | None = None) -> Learner:
    """The ``rbplatform.learners`` plugin ``name`` built with ``options`` (checked against its factory)."""
    factory: Callable[..., Learner] = plugins.load("learners", name)
    options = dict(options or {})
    try:
        inspect.signature(factory).bind(**options)
    except TypeError:
        takes = [p for p in inspect.signature(factory).parameters if not p.startswith("_")]
        raise LearningError(
            f"learner {name!r} does not take the option(s) {sorted(options)}; it takes {takes or 'none'}"
        ) from None
    learner = factory(**options)
    if not isinstance(learner, Learner):
        raise LearningError(
            f"learner plugin {name!r} returned {type(learner).__name__}, which has no learn()"
        )
    return learner


def learn(
    algorithm: str,
    sample: Sample,
    domain: DFA | None = None,
    options: dict[str, Any] | None = None,
    provenance: dict[str, Any] | None = None,
) -> Learned:
    """Learn with the ``algorithm`` plugin; the DFA is checked against every word and minimized."""
    learner = load_learner(algorithm, options)
    if domain is not None:
        domain = _domain_over(domain, sample.atoms)
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():  # libraries' advice on partial automata: completing them is ours
            warnings.simplefilter("ignore", UserWarning)
            dfa = learner.learn(sample, sample.atoms, domain)
    except RbpError:
        raise
    except Exception as exc:  # a library failing on this sample: one line, not a traceback
        raise LearningError(f"learner {algorithm!r} failed: {type(exc).__name__}: {exc}") from exc
    seconds = time.perf_counter() - start
    dfa = _checked(dfa, sample, algorithm)
    if sample.goal_at_end:
        dfa = _checked(goal_closed(dfa), sample, algorithm)
    dfa = dfa.minimized()
    dfa.extra = {}
    record = {
        "algorithm": algorithm,
        **({"learner": dict(learner.stats)} if getattr(learner, "stats", None) else {}),
        "options": {
            k: v if isinstance(v, int | float | str | bool) else str(v) for k, v in (options or {}).items()
        },
        **sample.counts,
        **(provenance or {}),
    }
    return Learned(dfa, seconds, record)


def goal_closed(dfa: DFA) -> DFA:
    """``dfa`` with its accepting states absorbing: it accepts every extension of a trace it accepts.

    >>> from rbplatform.logic import DFA
    >>> last_a = DFA.from_table(["a"], [[0, 1], [0, 1]], [1])  # "a holds at the last step"
    >>> goal_closed(last_a).accepts([{"a"}, set()])            # "a held once"
    True
    """
    from rbplatform.logic import DFA

    table = [list(row) for row in dfa.as_dict()["transitions"]]
    for q in dfa.accepting:
        table[q] = [q] * len(table[q])
    return DFA.from_table(dfa.atoms, table, dfa.accepting, dfa.initial)


def _checked(dfa: Any, sample: Sample, algorithm: str) -> DFA:
    from rbplatform.logic import DFA

    if not isinstance(dfa, DFA):
        raise LearningError(f"learner {algorithm!r} returned {type(dfa).__name__}, not a DFA")
    if tuple(dfa.atoms) != sample.atoms:
        if not set(dfa.atoms) <= set(sample.atoms):
            raise LearningError(f"learner {algorithm!r} returned a DFA over {dfa.atoms}, not {sample.atoms}")
        dfa = dfa.with_atoms(sample.atoms)
    for word, label in sample.labelled():
        if dfa.accepts(word) != label:
            verb = "rejects" if label else "accepts"
            where = sample.where.get(word, "?")
            raise LearningError(
                f"learner {algorithm!r} returned a DFA that {verb} the trace at {where} "
                f"({decode(word, sample.atoms)})"
            )
    return dfa


def describe_trace(trace: Sequence[Iterable[str]], describe: Callable[[str], str]) -> str:
    """A trace in English, step by step: "step 1: be at the red cell; step 2: no atom holds"."""
    if not trace:
        return "the empty trace"
    parts = []
    for i, step in enumerate(trace, 1):
        atoms = sorted(step)
        parts.append(f"step {i}: " + (" and ".join(describe(a) for a in atoms) if atoms else "no atom holds"))
    return "; ".join(parts)
