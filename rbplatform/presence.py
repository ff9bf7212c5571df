"""Whether a bolt is possible in an episode: can the level just reset satisfy the bolt's atoms at all?

BabyAI levels such as GoToRedBall place random distractors, so "go to a box and open it" cannot be
satisfied when no box was placed. A fluents plugin that can tell says so through the optional hook
``factory.can_satisfy(atoms) -> Callable[[env], bool] | None`` (None: every level can).
:class:`PresenceFluents` wraps a fluent-extractor factory and appends one column per bolt — the hook's
answer at reset, held for the episode; :class:`SplitPresence` moves those columns from ``fluents`` to
``bolt_possible`` before the :class:`~rbplatform.transform.BoltTransform` reads the fluents. Training and
evaluation then report satisfaction over all episodes and over the possible ones, and how many were.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import Binary, Composite
from torchrl.envs import Transform

from rbplatform import plugins
from rbplatform.bolts import Bolt
from rbplatform.keys import BOLT_POSSIBLE, FLUENTS

Check = Callable[[Any], bool]


def presence_check(fluents: str | None, atoms: Sequence[str]) -> Check | None:
    """The ``fluents`` plugin's check of whether a level can satisfy ``atoms``; None when it cannot tell."""
    if fluents is None:
        return None
    hook = getattr(plugins.load("fluents", fluents), "can_satisfy", None)
    return hook(tuple(atoms)) if hook is not None else None


def checkable(bolts: Sequence[Bolt]) -> bool:
    """Whether some bolt's fluents plugin can tell the levels that cannot satisfy it."""
    return any(presence_check(b.fluents, b.atoms) is not None for b in bolts)


class _PresenceExtractor:
    def __init__(self, inner: Any, checks: Sequence[Check | None]):
        self.inner = inner
        self.checks = checks
        self.atoms = (*inner.atoms, *(f"possible_{i}" for i in range(len(checks))))
        self._possible = np.ones(len(checks), dtype=bool)

    def reset(self, env: Any) -> np.ndarray:
        self._possible = np.array([check is None or bool(check(env)) for check in self.checks], dtype=bool)
        return np.concatenate([self.inner.reset(env), self._possible])

    def step(self, env: Any, action: Any) -> np.ndarray:
        return np.concatenate([self.inner.step(env, action), self._possible])


@dataclass(frozen=True)
class PresenceFluents:
    """A fluent factory whose extractors append, per bolt, whether the episode's level makes it possible.

    ``bolts`` holds each bolt's (fluents plugin, atoms); picklable, so worker processes build their own.
    """

    inner: Callable[[], Any]
    bolts: tuple[tuple[str | None, tuple[str, ...]], ...]

    @classmethod
    def of(cls, inner: Callable[[], Any], bolts: Sequence[Bolt]) -> PresenceFluents:
        return cls(inner, tuple((b.fluents, tuple(b.atoms)) for b in bolts))

    def __call__(self) -> _PresenceExtractor:
        return _PresenceExtractor(self.inner(), [presence_check(p, atoms) for p, atoms in self.bolts])


class SplitPresence(Transform):
    """Moves the last ``n_bolts`` fluent columns to ``bolt_possible`` (bool ``[n_bolts]``)."""

    def __init__(self, n_bolts: int, fluents_key: str = FLUENTS):
        super().__init__(in_keys=[fluents_key], out_keys=[BOLT_POSSIBLE])
        self.n_bolts = n_bolts
        self.fluents_key = fluents_key

    def _split(self, td: TensorDictBase) -> TensorDictBase:
        fluents = td.get(self.fluents_key, None)
        if fluents is not None:
            td.set(self.fluents_key, fluents[..., : -self.n_bolts])
            td.set(BOLT_POSSIBLE, fluents[..., -self.n_bolts :])
        return td

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        return self._split(next_tensordict)

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        return self._split(next_tensordict)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._split(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        spec = observation_spec[self.fluents_key]
        k = spec.shape[-1] - self.n_bolts
        batch = observation_spec.shape
        observation_spec[self.fluents_key] = Binary(
            n=k, shape=(*batch, k), dtype=torch.bool, device=spec.device
        )
        observation_spec[BOLT_POSSIBLE] = Binary(
            n=self.n_bolts, shape=(*batch, self.n_bolts), dtype=torch.bool, device=spec.device
        )
        return observation_spec
