"""Restraining bolts: rules (φᵢ, rᵢ) grounded by a fluent extractor, their reward modes, and multi-bolts.

A restraining bolt RB = ⟨L, {(φᵢ, rᵢ)}⟩ (De Giacomo et al., ICAPS 2019) pairs a fluent extractor ``L`` — here
the name of a ``rbplatform.fluents`` plugin — with rules: an LTLf/LDLf formula φᵢ, compiled to a minimal DFA,
and a reward rᵢ. The bolt's state is the mixed-radix product of its rules' DFA states (rule 0 is the least
significant digit); a :class:`MultiBolt` combines several bolts the same way. Every bolt reward belongs to a
transition: the automata read the fluents *after* each action, and reset puts them in their initial states.

Reward modes (one per bolt; ``d(q)`` is a rule's distance to acceptance, ``F`` its accepting states):

``terminal``    rᵢ on the last transition of an episode (done, truncation included) if q'ᵢ ∈ Fᵢ.
``on_accept``   rᵢ the first time φᵢ accepts; the rule's state then remembers it was paid, so the
                reward stays a function of the (observed) automaton state.
``every_step``  rᵢ on every transition into an accepting state — the paper's R' = Σ_{i: q'ᵢ∈Fᵢ} rᵢ.
``progress``    rᵢ·(d(q) − d(q'))/max(d(q₀), 1) between live states: moving closer pays, moving away costs
                as much, so loops earn nothing and an episode that ends accepting has earned exactly rᵢ.
``shaping``     the ``shaping_base`` reward plus γΦ(q') − Φ(q), Φ(q) = rᵢ·(1 − d(q)/D) with D one more than
                the largest finite distance and Φ = 0 in dead states and after termination (Ng et al. 1999;
                Φ(terminal) = 0 keeps the shaped return a constant offset in episodic tasks, Grześ 2017).

``violation`` is added each time a rule enters a dead state (no accepting state reachable any more); with
``terminate_on_violation`` that transition also ends the episode (``terminated``).

>>> bolt = Bolt([("F(at_box)", 0.5), ("G(at_box -> X opened_box)", 1.0)], fluents="babyai")  # doctest: +SKIP
>>> bolt.atoms                                                                            # doctest: +SKIP
('at_box', 'opened_box')
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from rbplatform import plugins
from rbplatform.errors import RbpError

if TYPE_CHECKING:
    from rbplatform.bolt_tables import BoltTables
    from rbplatform.fluents import FluentExtractor
    from rbplatform.logic import DFA, Formula
    from rbplatform.translate import Translation

MODES = ("terminal", "on_accept", "every_step", "progress", "shaping")
SHAPING_BASES = ("terminal", "on_accept", "every_step")
MAX_RULE_ATOMS = 14  # a rule's dense table has 2**k columns
MAX_BOLT_STATES = 1 << 16  # the one-hot an agent reads has this many entries at most


class BoltError(RbpError):
    """A bolt that cannot be built as asked."""


def _formula_text(formula: Any) -> str:
    return str(formula)


def _compile(formula: str | Formula, where: str) -> DFA:
    from rbplatform.logic import compile_dfa

    try:
        return compile_dfa(formula)
    except RbpError as exc:
        raise BoltError(f"{where}: {exc}") from exc


@dataclass(frozen=True)
class Rule:
    """One (φ, r) pair of a bolt: the formula's text, its reward and its minimal DFA."""

    formula: str
    reward: float
    dfa: DFA

    @classmethod
    def make(cls, spec: Any, where: str = "rule") -> Rule:
        """From ``Rule``, ``(formula, reward)``, ``{"formula": ..., "reward": ...}`` or a formula (r = 1).

        The formula may be text, a parsed ``Formula`` or a ``DFA`` (e.g. ``DFA.from_table`` or a learned one).
        """
        if isinstance(spec, Rule):
            return spec
        if isinstance(spec, Mapping):
            unknown = set(spec) - {"formula", "reward"}
            if unknown or "formula" not in spec:
                raise BoltError(f"{where}: expected keys 'formula' and 'reward', got {sorted(spec)}")
            formula, reward = spec["formula"], spec.get("reward", 1.0)
        elif isinstance(spec, tuple | list):
            if len(spec) != 2:
                raise BoltError(f"{where}: expected (formula, reward), got {spec!r}")
            formula, reward = spec
        else:
            formula, reward = spec, 1.0
        try:
            reward = float(reward)
        except (TypeError, ValueError):
            raise BoltError(f"{where}: reward {reward!r} is not a number") from None
        if hasattr(formula, "table") and hasattr(formula, "accepting_mask"):
            return cls(f"<dfa over {', '.join(formula.atoms) or 'no atoms'}>", reward, formula)
        return cls(_formula_text(formula), reward, _compile(formula, where))

    @property
    def atoms(self) -> tuple[str, ...]:
        return tuple(self.dfa.atoms)


@dataclass(frozen=True)
class RuleAutomaton:
    """A rule's DFA as dense numpy tables, with what the reward modes need (one per rule and mode).

    ``paid`` marks the states in which an ``on_accept`` reward has been paid (the DFA crossed with one bit);
    it is all False in the other modes.
    """

    atoms: tuple[str, ...]
    table: np.ndarray  # int64 [S, 2**k]
    accepting: np.ndarray  # bool [S]
    initial: int
    paid: np.ndarray  # bool [S]

    @classmethod
    def of(cls, rule: Rule, mode: str, where: str) -> RuleAutomaton:
        dfa = rule.dfa
        if len(dfa.atoms) > MAX_RULE_ATOMS:
            raise BoltError(
                f"{where}: formula {rule.formula!r} has {len(dfa.atoms)} atoms; a bolt steps rules through "
                f"dense tables of 2**k columns, so at most {MAX_RULE_ATOMS} atoms per rule — split it into "
                "several rules"
            )
        table = torch.as_tensor(dfa.table).to("cpu", torch.int64).numpy().copy()
        accepting = torch.as_tensor(dfa.accepting_mask).to("cpu", torch.bool).numpy().copy()
        paid = np.zeros(len(accepting), dtype=bool)
        auto = cls(tuple(dfa.atoms), table, accepting, int(dfa.initial), paid)
        return auto.with_paid_bit() if mode == "on_accept" else auto

    @property
    def num_states(self) -> int:
        return len(self.accepting)

    def with_paid_bit(self) -> RuleAutomaton:
        """The product with a bit that is set on the first transition into an accepting state."""
        start = (self.initial, False)
        index = {start: 0}
        order = [start]
        rows: list[list[int]] = []
        for q, paid in order:  # grows while we iterate: a breadth-first search of reachable pairs
            row = []
            for q2 in self.table[q].tolist():
                nxt = (q2, paid or bool(self.accepting[q2]))
                if nxt not in index:
                    index[nxt] = len(order)
                    order.append(nxt)
                row.append(index[nxt])
            rows.append(row)
        return RuleAutomaton(
            self.atoms,
            np.array(rows, dtype=np.int64),
            np.array([self.accepting[q] for q, _ in order], dtype=bool),
            0,
            np.array([p for _, p in order], dtype=bool),
        )

    def distance(self) -> np.ndarray:
        """Fewest transitions to an accepting state (``inf`` in dead states)."""
        dist = np.where(self.accepting, 0.0, np.inf)
        for _ in range(self.num_states):
            new = np.minimum(dist, 1.0 + dist[self.table].min(axis=1))
            if np.array_equal(new, dist):
                break
            dist = new
        return dist

    def dead(self) -> np.ndarray:
        return np.isinf(self.distance())


class Bolt:
    """A restraining bolt: rules over the fluents of one extractor plugin, with one reward mode.

    Args:
        rules: ``(formula, reward)`` pairs (formula text, ``Formula`` or ``DFA``), dicts or :class:`Rule`.
        fluents: the ``rbplatform.fluents`` plugin that grounds the atoms (checked against its vocabulary);
            ``None`` for a bolt whose fluents some other code provides.
        mode: one of :data:`MODES`.
        violation: reward added whenever a rule enters a dead state (e.g. ``-1.0``).
        terminate_on_violation: end the episode (``terminated``) on that transition.
        gamma: the discount of potential-based shaping — must equal the agent's.
        shaping_base: the reward ``shaping`` adds its potential to.
        name: used in logs and in ``bolt_reward`` columns.
    """

    def __init__(
        self,
        rules: Iterable[Any],
        *,
        fluents: str | None = None,
        mode: str = "terminal",
        violation: float = 0.0,
        terminate_on_violation: bool = False,
        gamma: float = 0.99,
        shaping_base: str = "terminal",
        name: str = "bolt",
    ):
        if mode not in MODES:
            raise BoltError(f"bolt {name!r}: unknown reward mode {mode!r} (choose one of {', '.join(MODES)})")
        if shaping_base not in SHAPING_BASES:
            raise BoltError(
                f"bolt {name!r}: shaping_base {shaping_base!r} must be one of {', '.join(SHAPING_BASES)}"
            )
        if not 0.0 <= gamma <= 1.0:
            raise BoltError(f"bolt {name!r}: gamma {gamma} is not in [0, 1]")
        self.name = name
        self.rules = tuple(Rule.make(r, f"bolt {name!r}, rule {i}") for i, r in enumerate(rules))
        if not self.rules:
            raise BoltError(f"bolt {name!r} has no rules")
        self.fluents = fluents
        self.mode = mode
        self.violation = float(violation)
        self.terminate_on_violation = bool(terminate_on_violation)
        self.gamma = float(gamma)
        self.shaping_base = shaping_base
        self.atoms = tuple(sorted({a for rule in self.rules for a in rule.atoms}))
        self.sentences: tuple[str, ...] = ()  # the English a sentence bolt was translated from
        self.translations: tuple[Translation, ...] = ()
        if fluents is not None:
            plugins.load("fluents", fluents).vocabulary().check(self.atoms)
        self.automata = tuple(
            RuleAutomaton.of(r, self._automaton_mode, f"bolt {name!r}, rule {i}")
            for i, r in enumerate(self.rules)
        )
        self.radices = tuple(a.num_states for a in self.automata)
        self.num_states = math.prod(self.radices)
        if self.num_states > MAX_BOLT_STATES:
            raise BoltError(
                f"bolt {name!r} has {self.num_states} product states (rules: {self.radices}); at most "
                f"{MAX_BOLT_STATES} fit a one-hot observation — split its rules into several bolts"
            )

    @property
    def _automaton_mode(self) -> str:
        return self.shaping_base if self.mode == "shaping" else self.mode

    @classmethod
    def from_translation(
        cls, translation: Translation | Sequence[Translation], reward: float = 1.0, **options: Any
    ) -> Bolt:
        """One rule per translation (its best reading), each with ``reward``."""
        items = [translation] if hasattr(translation, "readings") else list(translation)
        bolt = cls([(t.formula, reward) for t in items], **options)
        bolt.sentences = tuple(t.text for t in items)
        bolt.translations = tuple(items)
        return bolt

    def encode(self, rule_states: Sequence[int]) -> int:
        """The bolt's mixed-radix state of its rules' states (rule 0 least significant)."""
        return _encode(rule_states, self.radices)

    def decode(self, state: int) -> tuple[int, ...]:
        return _decode(state, self.radices)

    @property
    def initial(self) -> int:
        return self.encode([a.initial for a in self.automata])

    def fluent_factory(self) -> FluentFactory:
        """A picklable zero-argument callable building this bolt's fluent extractor (``make(fluents=)``)."""
        return MultiBolt([self]).fluent_factory()

    def __repr__(self) -> str:
        rules = ", ".join(f"({r.formula!r}, {r.reward:g})" for r in self.rules)
        return f"Bolt([{rules}], fluents={self.fluents!r}, mode={self.mode!r}, name={self.name!r})"


def _encode(digits: Sequence[int], radices: Sequence[int]) -> int:
    state, weight = 0, 1
    for digit, radix in zip(digits, radices, strict=True):
        if not 0 <= digit < radix:
            raise BoltError(f"state digit {digit} out of range 0..{radix - 1}")
        state += digit * weight
        weight *= radix
    return state


def _decode(state: int, radices: Sequence[int]) -> tuple[int, ...]:
    digits = []
    for radix in radices:
        state, digit = divmod(state, radix)
        digits.append(digit)
    return tuple(digits)


class MultiBolt:
    """Several bolts side by side; the joint state is the mixed-radix product of the bolts' states."""

    def __init__(self, bolts: Bolt | Iterable[Bolt]):
        bolts = (bolts,) if isinstance(bolts, Bolt) else tuple(bolts)
        if not bolts:
            raise BoltError("a MultiBolt needs at least one bolt")
        names = [b.name for b in bolts]
        if len(set(names)) != len(names):
            bolts = tuple(_renamed(b, f"{b.name}{i}") for i, b in enumerate(bolts))
        self.bolts = bolts
        self.atoms = tuple(sorted({a for b in bolts for a in b.atoms}))
        self.names = tuple(b.name for b in bolts)
        self.radices = tuple(b.num_states for b in bolts)
        self.num_states = math.prod(self.radices)
        owners: dict[str, str | None] = {}
        for b in bolts:
            for a in b.atoms:
                if owners.setdefault(a, b.fluents) != b.fluents:
                    raise BoltError(
                        f"atom {a!r} is grounded by two fluent plugins ({owners[a]!r} and {b.fluents!r})"
                    )
        self.fluent_plugins = owners

    def __len__(self) -> int:
        return len(self.bolts)

    def __iter__(self):
        return iter(self.bolts)

    def encode(self, bolt_states: Sequence[int]) -> int:
        """The joint state of the bolts' states (bolt 0 least significant)."""
        return _encode(bolt_states, self.radices)

    def decode(self, state: int) -> tuple[int, ...]:
        return _decode(state, self.radices)

    def fluent_factory(self) -> FluentFactory:
        """A picklable zero-argument callable building the extractor of :attr:`atoms` (in that order)."""
        missing = sorted(a for a, p in self.fluent_plugins.items() if p is None)
        if missing:
            raise BoltError(f"no fluent plugin grounds {', '.join(missing)}: give the bolt fluents=<plugin>")
        groups: dict[str, list[str]] = {}
        for atom in self.atoms:
            groups.setdefault(self.fluent_plugins[atom], []).append(atom)  # type: ignore[arg-type]
        return FluentFactory(tuple((p, tuple(a)) for p, a in groups.items()), self.atoms)

    def tables(self) -> BoltTables:
        """The stacked tensors that step every rule of every bolt at once."""
        from rbplatform.bolt_tables import BoltTables

        return BoltTables(self)


def _renamed(bolt: Bolt, name: str) -> Bolt:
    clone = object.__new__(Bolt)
    clone.__dict__.update(bolt.__dict__, name=name)
    return clone


def as_multibolt(bolts: Bolt | MultiBolt | Iterable[Bolt]) -> MultiBolt:
    return bolts if isinstance(bolts, MultiBolt) else MultiBolt(bolts)


@dataclass(frozen=True)
class FluentFactory:
    """Builds, per sub-environment, the extractor of a bolt's atoms from ``rbplatform.fluents`` plugins.

    ``plugins.load("fluents", name)(atoms)`` for each plugin involved; with several plugins their outputs are
    concatenated in the bolt's atom order. Picklable, so ``ParallelEnv`` workers can build their own.
    """

    groups: tuple[tuple[str, tuple[str, ...]], ...]
    atoms: tuple[str, ...]

    def __call__(self) -> FluentExtractor:
        extractors = []
        for name, atoms in self.groups:
            extractor = plugins.load("fluents", name)(list(atoms))
            if tuple(extractor.atoms) != atoms:
                raise BoltError(
                    f"fluent plugin {name!r} returned atoms {tuple(extractor.atoms)} for {atoms}; "
                    "an extractor must keep the order it was given"
                )
            extractors.append(extractor)
        return extractors[0] if len(extractors) == 1 else _ConcatExtractor(extractors, self.atoms)


@dataclass
class _ConcatExtractor:
    """Several extractors read as one, in a given atom order."""

    parts: list[Any]
    atoms: tuple[str, ...]
    _order: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        joined = [a for p in self.parts for a in p.atoms]
        self._order = np.array([joined.index(a) for a in self.atoms], dtype=np.int64)

    def reset(self, env: Any) -> np.ndarray:
        return np.concatenate([p.reset(env) for p in self.parts])[self._order]

    def step(self, env: Any, action: Any) -> np.ndarray:
        return np.concatenate([p.step(env, action) for p in self.parts])[self._order]


@dataclass
class Episode:
    """A trace run through a multi-bolt: per transition, each bolt's state, reward and flags."""

    states: list[tuple[int, ...]]
    rewards: list[tuple[float, ...]]
    satisfied: list[tuple[bool, ...]]
    violated: list[tuple[bool, ...]]
    stopped: bool

    @property
    def returns(self) -> tuple[float, ...]:
        """Undiscounted sum of each bolt's rewards."""
        return tuple(float(sum(col)) for col in zip(*self.rewards, strict=True)) if self.rewards else ()


def run_trace(
    bolts: Bolt | MultiBolt | Iterable[Bolt], trace: Sequence[Iterable[str]], end: str | None = "terminated"
) -> Episode:
    """Feed a trace (the true atoms after each action) through the bolts' batched step.

    ``end`` says how the episode ends after the last transition: ``"terminated"``, ``"truncated"`` or
    ``None`` (it goes on). A bolt that terminates on violation stops the trace early.
    """
    if end not in ("terminated", "truncated", None):
        raise BoltError(f"end must be 'terminated', 'truncated' or None, not {end!r}")
    multibolt = as_multibolt(bolts)
    tables = multibolt.tables()
    index = {a: i for i, a in enumerate(multibolt.atoms)}
    state = tables.initial.clone()
    episode = Episode([], [], [], [], False)
    for t, true_atoms in enumerate(trace):
        fluents = torch.zeros(len(index), dtype=torch.bool)
        for atom in true_atoms:
            if atom not in index:
                raise BoltError(f"trace step {t}: atom {atom!r} is not one of the bolts' {multibolt.atoms}")
            fluents[index[atom]] = True
        last = t == len(trace) - 1
        done = torch.tensor([last and end is not None])
        terminated = torch.tensor([last and end == "terminated"])
        out = tables.step(state, fluents, done, terminated)
        state = out.state
        episode.states.append(tuple(state.tolist()))
        episode.rewards.append(tuple(out.reward.tolist()))
        episode.satisfied.append(tuple(out.satisfied.tolist()))
        episode.violated.append(tuple(out.violated.tolist()))
        if out.stop.item():
            episode.stopped = True
            break
    return episode


# ----------------------------------------------------------------------------------------------------
# Factories registered in the ``rbplatform.bolts`` entry-point group


def formula_bolt(
    rules: Iterable[Any] | None = None,
    *,
    formula: str | None = None,
    reward: float = 1.0,
    fluents: str | None = None,
    **options: Any,
) -> Bolt:
    """A bolt from formulas: ``rules=[(formula, reward), ...]`` or one ``formula`` with ``reward``.

    Options given as ``None`` (unset configuration keys) take the :class:`Bolt` defaults.
    """
    options = {k: v for k, v in options.items() if v is not None}
    if (rules is None) == (formula is None):
        raise BoltError(
            "the formula bolt takes either rules=[(formula, reward), ...] or formula=..., not both"
        )
    return Bolt(rules if rules is not None else [(formula, reward)], fluents=fluents, **options)


def sentence_bolt(
    sentences: str | Iterable[str],
    *,
    translator: str,
    fluents: str,
    reward: float | Sequence[float] = 1.0,
    translator_options: Mapping[str, Any] | None = None,
    **options: Any,
) -> Bolt:
    """A bolt from English: each sentence is translated by the named translator plugin, one rule each."""
    options = {k: v for k, v in options.items() if v is not None}
    texts = [sentences] if isinstance(sentences, str) else list(sentences)
    rewards = [reward] * len(texts) if isinstance(reward, int | float) else list(reward)
    if len(rewards) != len(texts):
        raise BoltError(f"{len(texts)} sentences but {len(rewards)} rewards")
    vocabulary = plugins.load("fluents", fluents).vocabulary()
    engine = plugins.load("translators", translator)(**dict(translator_options or {}))
    translations = [engine.translate(text, vocabulary) for text in texts]
    bolt = Bolt(
        [(t.formula, r) for t, r in zip(translations, rewards, strict=True)], fluents=fluents, **options
    )
    bolt.sentences = tuple(texts)
    bolt.translations = tuple(translations)
    return bolt
