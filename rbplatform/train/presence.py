"""Whether a bolt is possible in an episode: does the level contain the objects its atoms name?

BabyAI levels such as GoToRedBall place random distractors, so "go to a box and open it" cannot be
satisfied when no box was placed. :class:`PresenceFluents` wraps a fluent-extractor factory and appends one
column per bolt — True when, at reset, the grid (or the agent's hands) holds an object matching every
object description in the bolt's atoms; :class:`SplitPresence` moves those columns from ``fluents`` to
``bolt_possible`` before the :class:`~rbplatform.transform.BoltTransform` reads the fluents. Training and
evaluation then report satisfaction over all episodes and over the possible ones, and how many were.
Environments without a minigrid ``grid`` count every episode as possible.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import Binary, Composite
from torchrl.envs import Transform

from rbplatform.vocabulary import ObjectDescription, ObjectVocabulary, Vocabulary

POSSIBLE_KEY = "bolt_possible"


def objects_of(atoms: Sequence[str], vocabulary: Vocabulary) -> tuple[ObjectDescription, ...]:
    """The object descriptions that ``atoms`` name, through the vocabulary's atom templates."""
    if not isinstance(vocabulary, ObjectVocabulary):
        return ()
    found: list[ObjectDescription] = []
    for atom in atoms:
        for template in vocabulary.templates.values():
            pattern = (
                re.escape(template).replace(r"\{0\}", "(?P<a>[a-z_]+?)").replace(r"\{1\}", "(?P<b>[a-z_]+?)")
            )
            m = re.fullmatch(pattern, atom)
            if m:
                descs = [vocabulary.parse_description(v) for v in m.groupdict().values()]
                if all(descs):
                    found += [d for d in descs if d not in found]
                    break
    return tuple(found)


def present(env: object, desc: ObjectDescription) -> bool:
    """Is an object matching ``desc`` (type and colour; location is not checked) in a minigrid env?"""
    grid = getattr(env, "grid", None)
    if grid is None:
        return True
    objects = [o for o in grid.grid if o is not None]
    carrying = getattr(env, "carrying", None)
    if carrying is not None:
        objects.append(carrying)
    return any(
        (desc.type == "object" or o.type == desc.type) and (desc.color is None or o.color == desc.color)
        for o in objects
    )


class _PresenceExtractor:
    def __init__(self, inner, objects: Sequence[Sequence[ObjectDescription]]):
        self.inner = inner
        self.objects = objects
        self.atoms = (*inner.atoms, *(f"possible_{i}" for i in range(len(objects))))
        self._possible = np.ones(len(objects), dtype=bool)

    def reset(self, env) -> np.ndarray:
        self._possible = np.array([all(present(env, d) for d in descs) for descs in self.objects], dtype=bool)
        return np.concatenate([self.inner.reset(env), self._possible])

    def step(self, env, action) -> np.ndarray:
        return np.concatenate([self.inner.step(env, action), self._possible])


@dataclass(frozen=True)
class PresenceFluents:
    """A fluent factory whose extractors append, per bolt, whether the episode's level makes it possible."""

    inner: Callable[[], object]
    objects: tuple[tuple[ObjectDescription, ...], ...]

    def __call__(self) -> _PresenceExtractor:
        return _PresenceExtractor(self.inner(), self.objects)


class SplitPresence(Transform):
    """Moves the last ``n_bolts`` fluent columns to ``bolt_possible`` (bool ``[n_bolts]``)."""

    def __init__(self, n_bolts: int, fluents_key: str = "fluents"):
        super().__init__(in_keys=[fluents_key], out_keys=[POSSIBLE_KEY])
        self.n_bolts = n_bolts
        self.fluents_key = fluents_key

    def _split(self, td: TensorDictBase) -> TensorDictBase:
        fluents = td.get(self.fluents_key, None)
        if fluents is not None:
            td.set(self.fluents_key, fluents[..., : -self.n_bolts])
            td.set(POSSIBLE_KEY, fluents[..., -self.n_bolts :])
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
        observation_spec[POSSIBLE_KEY] = Binary(
            n=self.n_bolts, shape=(*batch, self.n_bolts), dtype=torch.bool, device=spec.device
        )
        return observation_spec
