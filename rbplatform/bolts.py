"""Restraining bolts: rules (φᵢ, rᵢ) grounded by a fluent extractor, and multi-bolts.

A restraining bolt RB = ⟨L, {(φᵢ, rᵢ)}⟩ (De Giacomo et al., ICAPS 2019) pairs a fluent extractor ``L`` — here
the name of a ``rbplatform.fluents`` plugin — with rules: an LTLf/LDLf formula φᵢ, compiled to a minimal DFA,
and a reward rᵢ, paid as the bolt's reward mode says (:mod:`rbplatform.reward_modes`). The bolt's state is
the mixed-radix product of its rules' DFA states (rule 0 is the least significant digit); a
:class:`MultiBolt` combines several bolts the same way. Every bolt reward belongs to a transition: the
automata read the fluents *after* each action, and reset puts them in their initial states.
:mod:`rbplatform.bolt_tables` steps them; :mod:`rbplatform.bolt_specs` builds them from configuration.

>>> bolt = Bolt([("F(at_box)", 0.5), ("G(at_box -> X opened_box)", 1.0)])
>>> bolt.atoms, bolt.radices, bolt.num_states
(('at_box', 'opened_box'), (2, 3), 6)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from rbplatform import plugins
from rbplatform.errors import BoltError, RbpError
from rbplatform.reward_modes import RewardMode, RuleAutomaton

if TYPE_CHECKING:
    from rbplatform.fluents import FluentExtractor
    from rbplatform.logic import DFA, Formula
    from rbplatform.translate import Translation

__all__ = ["Bolt", "BoltError", "FluentFactory", "MultiBolt", "Rule"]

MAX_BOLT_STATES = 1 << 16  # the one-hot an agent reads has this many entries at most


def _compile(formula: str | Formula, where: str) -> DFA:
    from rbplatform.logic import compile_dfa

    try:
        return compile_dfa(formula)
    except RbpError as exc:
        raise BoltError(f"{where}: {exc}") from exc


@dataclass(frozen=True)
class Rule:
    """One (φ, r) pair of a bolt: the formula's text, its reward, its minimal DFA, and where it came from.

    ``sentence``, ``translation`` and ``reading`` record the English a rule was translated from (the
    reading is the index of the chosen reading, best first); ``source`` the DFA file a rule was read from
    (e.g. a bolt learned by ``rbp learn-bolt``; its provenance is in ``dfa.extra``).
    """

    formula: str
    reward: float
    dfa: DFA
    sentence: str | None = None
    translation: Translation | None = None
    reading: int = 0
    source: str | None = None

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
        return cls(str(formula), reward, _compile(formula, where))

    @classmethod
    def translated(
        cls, translation: Translation, reward: float, reading: int = 0, where: str = "rule"
    ) -> Rule:
        """The rule of one reading of a translated sentence."""
        formula = translation.readings[reading].formula
        return cls(
            str(formula), float(reward), _compile(formula, where), translation.text, translation, reading
        )

    @property
    def atoms(self) -> tuple[str, ...]:
        return tuple(self.dfa.atoms)


class Bolt:
    """A restraining bolt: rules over the fluents of one extractor plugin, with one reward mode.

    Args:
        rules: ``(formula, reward)`` pairs (formula text, ``Formula`` or ``DFA``), dicts or :class:`Rule`.
        fluents: the ``rbplatform.fluents`` plugin that grounds the atoms (checked against its vocabulary);
            ``None`` for a bolt whose fluents some other code provides.
        mode: one of :data:`rbplatform.reward_modes.MODES`.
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
        self.reward_mode = RewardMode(
            mode, shaping_base, float(gamma), float(violation), bool(terminate_on_violation)
        )
        self.reward_mode.check(f"bolt {name!r}")
        self.name = name
        self.rules = tuple(Rule.make(r, f"bolt {name!r}, rule {i}") for i, r in enumerate(rules))
        if not self.rules:
            raise BoltError(f"bolt {name!r} has no rules")
        self.fluents = fluents
        self.atoms = tuple(sorted({a for rule in self.rules for a in rule.atoms}))
        if fluents is not None:
            plugins.load("fluents", fluents).vocabulary().check(self.atoms)
        self.automata = tuple(
            RuleAutomaton.of(r.dfa, self.reward_mode.base, f"bolt {name!r}, rule {i} ({r.formula})")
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
    def mode(self) -> str:
        return self.reward_mode.mode

    @property
    def sentences(self) -> tuple[str, ...]:
        """The English the rules were translated from (empty for a bolt given as formulas)."""
        return tuple(r.sentence for r in self.rules if r.sentence is not None)

    @property
    def translations(self) -> tuple[Translation, ...]:
        return tuple(r.translation for r in self.rules if r.translation is not None)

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
