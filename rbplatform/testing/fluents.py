"""The contract of a ``rbplatform.fluents`` plugin, as tests that a fluents plugin's test module subclasses.

>>> class TestCorridorFluents(FluentsContract):
...     plugin = "corridor"
...     env_plugin, env_id = "corridor", "corridor"
"""

from __future__ import annotations

import contextlib
from collections import Counter
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pytest
import torch

from rbplatform.fluents import FluentExtractor
from rbplatform.testing.common import (
    Contract,
    attempt,
    expect,
    fail,
    load_plugin,
    qualified,
    random_actions,
    step,
)
from rbplatform.vocabulary import ATOM_RE, ObjectDescription, ObjectVocabulary, UnknownAtomError, Vocabulary

MAX_SAMPLE_ATOMS = 32


def sample_atoms(vocabulary: Vocabulary, limit: int = MAX_SAMPLE_ATOMS) -> list[str]:
    """Up to ``limit`` atoms of ``vocabulary``: a plain one's propositions (sorted); for an object vocabulary,
    every predicate template filled with a few descriptions of its first four types (bare, coloured,
    coloured and located: ``ball``, ``red_box``, ``grey_key_left``, ``green_door``)."""
    atoms = sorted(vocabulary.propositions)
    if isinstance(vocabulary, ObjectVocabulary) and vocabulary.types:
        colors, locations = vocabulary.colors, vocabulary.locations
        shades = (None, colors[0], colors[-1], colors[1 % len(colors)]) if colors else (None,) * 4
        places = (None, None, locations[0] if locations else None, None)
        descriptions = [
            ObjectDescription(kind, shades[i], places[i]) for i, kind in enumerate(vocabulary.types[:4])
        ]
        pairs = list(zip(descriptions, [*descriptions[1:], descriptions[0]], strict=True))
        for predicate, template in vocabulary.templates.items():
            if "{1}" in template:
                atoms += [vocabulary.atom(predicate, a, b) for a, b in pairs if a != b or len(pairs) == 1]
            else:
                atoms += [vocabulary.atom(predicate, d) for d in descriptions]
    return list(dict.fromkeys(atoms))[:limit]


def misspelling(atom: str, vocabulary: Vocabulary) -> str:
    """``atom`` with one letter dropped (``at_red`` -> ``at_rd``), so that it is no atom of ``vocabulary``."""
    for i in [*range(len(atom) // 2, len(atom)), *range(len(atom) // 2)]:
        candidate = atom[:i] + atom[i + 1 :]
        well_formed = ATOM_RE.fullmatch(candidate) and "__" not in candidate and not candidate.endswith("_")
        if well_formed and candidate not in vocabulary:
            return candidate
    return atom + "_zz"


@dataclass
class _Call:
    method: str  # "reset" or "step"
    extractor: int  # which extractor instance
    env: Any  # what the env passed as ``env``
    value: Any  # what the extractor returned (a copy)


class _RecordingExtractor:
    """An extractor that records each value it returns (everything else is the wrapped one's)."""

    def __init__(self, inner: FluentExtractor, log: list[_Call], number: int):
        self._inner, self._log, self._number = inner, log, number
        self.atoms = inner.atoms

    def reset(self, env: Any) -> np.ndarray:
        value = self._inner.reset(env)
        self._log.append(_Call("reset", self._number, env, _copy(value)))
        return value

    def step(self, env: Any, action: Any) -> np.ndarray:
        value = self._inner.step(env, action)
        self._log.append(_Call("step", self._number, env, _copy(value)))
        return value

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)


def _copy(value: Any) -> Any:
    return value.copy() if isinstance(value, np.ndarray) else value


class FluentsContract(Contract):
    """Tests of the fluent-extractor contract (``rbplatform/fluents.py``); subclass it as ``Test…`` and set:

    ``plugin`` (the ``rbplatform.fluents`` name) and an env to ground on: ``env_plugin``, ``env_id`` and
    optionally ``env_options``; optionally ``atoms`` (default :func:`sample_atoms` of the vocabulary),
    ``unknown_atom`` (default a :func:`misspelling` of the first atom), ``num_envs``, ``steps`` and ``seed``.
    """

    plugin: ClassVar[str]
    env_plugin: ClassVar[str]
    env_id: ClassVar[str]
    env_options: ClassVar[Mapping[str, Any]] = {}
    atoms: ClassVar[Sequence[str] | None] = None
    unknown_atom: ClassVar[str | None] = None
    num_envs: ClassVar[int] = 2
    steps: ClassVar[int] = 40
    seed: ClassVar[int] = 0

    def factory(self) -> Any:
        """The entry point's object, through the registry."""
        return load_plugin("fluents", self.plugin)

    def vocabulary(self) -> Vocabulary:
        return self.factory().vocabulary()

    def contract_atoms(self) -> list[str]:
        """The atoms the tests ground: ``atoms``, else a sample of the vocabulary."""
        atoms = list(self.atoms) if self.atoms is not None else sample_atoms(self.vocabulary())
        expect(bool(atoms), "there are atoms to test with", f"{self.plugin}'s vocabulary sample is empty")
        return atoms

    @contextlib.contextmanager
    def recorded_env(self, atoms: Sequence[str]) -> Iterator[tuple[Any, list[_Call]]]:
        """The env plugin's env with recording extractors of ``atoms``, and the log of their calls."""
        factory, log, made = self.factory(), [], []

        def fluents() -> _RecordingExtractor:
            made.append(None)
            return _RecordingExtractor(factory(atoms), log, len(made))

        make = load_plugin("envs", self.env_plugin)
        env = make(self.env_id, num_envs=self.num_envs, seed=self.seed, fluents=fluents, **self.env_options)
        try:
            yield env, log
        finally:
            with contextlib.suppress(Exception):
                env.close()

    # -- the contract --------------------------------------------------------------------------------
    def test_vocabulary_is_a_vocabulary(self) -> None:
        factory = self.factory()
        expect(
            callable(getattr(factory, "vocabulary", None)),
            "the entry point has vocabulary()",
            f"{self.plugin}: {factory!r} has no callable vocabulary",
        )
        vocabulary = factory.vocabulary()
        expect(
            isinstance(vocabulary, Vocabulary),
            "vocabulary() returns a rbplatform.vocabulary.Vocabulary",
            f"{self.plugin}: {type(vocabulary).__name__}",
        )

    def test_sample_atoms_are_in_the_vocabulary(self) -> None:
        vocabulary = self.vocabulary()
        outside = [atom for atom in self.contract_atoms() if atom not in vocabulary]
        expect(not outside, "every atom tested is in the vocabulary", f"{self.plugin}: not in it: {outside}")

    def test_grounds_exactly_the_atoms_asked_for(self) -> None:
        atoms = self.contract_atoms()
        shuffled = [atoms[i] for i in torch.randperm(len(atoms), generator=torch.Generator().manual_seed(0))]
        factory = self.factory()
        for name, subset in [
            ("all", atoms),
            ("reversed", atoms[::-1]),
            ("shuffled", shuffled),
            ("every other", atoms[::2]),
            ("the first", atoms[:1]),
            ("the last", atoms[-1:]),
        ]:
            extractor = factory(subset)
            expect(
                isinstance(extractor, FluentExtractor),
                "factory(atoms) is a FluentExtractor (atoms, reset, step)",
                f"{self.plugin}, {name} atoms: {type(extractor).__name__}",
            )
            expect(
                tuple(extractor.atoms) == tuple(subset) and isinstance(extractor.atoms, tuple),
                "factory(atoms).atoms == tuple(atoms), for any order and subset",
                f"{self.plugin}, {name} atoms {subset}: {extractor.atoms!r}",
            )

    def test_unknown_atom_raises_with_suggestions(self) -> None:
        vocabulary, atoms = self.vocabulary(), self.contract_atoms()
        unknown = self.unknown_atom or misspelling(atoms[0], vocabulary)
        expect(unknown not in vocabulary, "the unknown atom is unknown", f"{unknown!r} is in the vocabulary")
        for asked in ([unknown], [*atoms[:2], unknown]):
            extractor, error = attempt(lambda asked=asked: self.factory()(asked))
            if error is None:
                fail(
                    "an unknown atom raises UnknownAtomError",
                    f"{self.plugin} grounded {asked}: {extractor!r}",
                )
            expect(
                isinstance(error, UnknownAtomError),
                "an unknown atom raises UnknownAtomError",
                f"{self.plugin}, atoms {asked}: {qualified(error)}",
            )
            expect(
                error.atom == unknown and bool(error.suggestions),
                "an unknown atom raises UnknownAtomError naming it, with suggestions",
                f"{self.plugin}, atoms {asked}: atom={error.atom!r}, suggestions={error.suggestions!r}",
            )
            outside = [s for s in error.suggestions if s not in vocabulary]
            expect(
                not outside,
                "the suggestions are atoms of the vocabulary",
                f"{self.plugin}, for {unknown!r}: {outside} are not",
            )

    def test_extractors_in_the_real_env(self) -> None:
        atoms = self.contract_atoms()
        k, n = len(atoms), self.num_envs
        where = f"{self.plugin} fluents {atoms} in {self.env_plugin} env {self.env_id!r}"
        with self.recorded_env(atoms) as (env, log):
            root = env.reset()
            self._check_calls(log, "reset", root.get("fluents"), n, k, f"{where}, at reset")
            for t, action in enumerate(random_actions(env.action_spec, self.steps, self.seed), start=1):
                log.clear()
                transition, root = step(env, root, action)
                nxt = transition["next"]
                self._check_calls(
                    [c for c in log if c.method == "step"],
                    "step",
                    nxt.get("fluents"),
                    n,
                    k,
                    f"{where}, step {t}",
                )
                done = nxt.get("done").reshape(n)
                self._check_calls(
                    [c for c in log if c.method == "reset"],
                    "reset",
                    root.get("fluents")[done],
                    int(done.sum()),
                    k,
                    f"{where}, auto-reset after step {t}",
                )

    def _check_calls(
        self, calls: list[_Call], method: str, fluents: Any, rows: int, k: int, where: str
    ) -> None:
        expect(
            len(calls) == rows,
            f"the env calls extractor.{method} once per sub-environment it {method}s (in this process)",
            f"{where}: {len(calls)} calls for {rows} sub-environment(s)",
        )
        for call in calls:
            value = call.value
            expect(
                isinstance(value, np.ndarray) and value.dtype == np.bool_ and value.shape == (k,),
                f"extractor.{method} returns a bool numpy array [k]",
                f"{where}: {type(value).__name__} {getattr(value, 'dtype', '')} "
                f"{list(getattr(value, 'shape', []))}",
            )
        expect(
            isinstance(fluents, torch.Tensor) and fluents.dtype == torch.bool and fluents.shape == (rows, k),
            "the env's 'fluents' is bool [B, k]",
            f"{where}: {type(fluents).__name__} {getattr(fluents, 'dtype', '')} "
            f"{list(getattr(fluents, 'shape', []))}",
        )
        returned = Counter(tuple(c.value.tolist()) for c in calls)
        reported = Counter(tuple(row) for row in fluents.tolist())
        expect(
            returned == reported,
            "the env's 'fluents' rows are what the extractors returned",
            f"{where}: extractors returned {sorted(returned.elements())}, env reported "
            f"{sorted(reported.elements())}",
        )

    def test_can_satisfy_hook(self) -> None:
        factory, atoms = self.factory(), self.contract_atoms()
        if not callable(getattr(factory, "can_satisfy", None)):
            pytest.skip(f"{self.plugin} has no can_satisfy (an optional hook)")
        with self.recorded_env(atoms) as (env, log):
            env.reset()
            levels = [c.env for c in log if c.method == "reset"]
            expect(bool(levels), "the env calls extractor.reset", f"{self.env_id}: no call recorded")
            for asked in (atoms, atoms[:1], atoms[-1:]):
                check = factory.can_satisfy(asked)
                if check is None:
                    continue
                expect(
                    callable(check),
                    "can_satisfy(atoms) returns None or a callable",
                    f"{self.plugin}, atoms {asked}: {check!r}",
                )
                for level in levels:
                    answer = check(level)
                    expect(
                        isinstance(answer, bool | np.bool_),
                        "can_satisfy(atoms)(env) is a bool",
                        f"{self.plugin}, atoms {asked}: {answer!r} ({type(answer).__name__})",
                    )
