"""A batched corridor of coloured cells as a torchrl environment.

The agent starts at cell 0 and moves left (action 0) or right (action 1); the episode ends at the last cell
(reward 1, ``success``) or after ``max_steps``. Cells are coloured, so a bolt can ask for an order of visits.

>>> env = make("corridor", num_envs=4, seed=0)
>>> env.rollout(10).shape
torch.Size([4, 10])
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Binary, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from rbplatform.errors import RbpError
from rbplatform.fluents import FluentExtractor
from rbplatform.keys import FLUENTS, SUCCESS  # the keys of the environment contract

COLOURS = ("red", "green", "blue", "yellow")


@dataclass
class Corridor:
    """One corridor; the state a fluent extractor reads."""

    length: int
    position: int = 0

    def colour(self, cell: int) -> str:
        return COLOURS[cell % len(COLOURS)]


class CorridorEnv(EnvBase):
    """``num_envs`` corridors stepped together, one TensorDict per batch."""

    def __init__(
        self,
        length: int = 8,
        num_envs: int = 1,
        max_steps: int = 32,
        fluents: Callable[[], FluentExtractor] | None = None,
        device: str = "cpu",
    ):
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.corridors = [Corridor(length) for _ in range(num_envs)]
        self.extractors = [fluents() for _ in range(num_envs)] if fluents else []
        self.max_steps = max_steps
        self.steps = torch.zeros(num_envs, dtype=torch.int64)
        n = self.batch_size
        obs = {"position": Categorical(length, shape=n, dtype=torch.int64, device=device)}
        if self.extractors:
            k = len(self.extractors[0].atoms)
            obs[FLUENTS] = Binary(n=k, shape=(*n, k), dtype=torch.bool, device=device)
        obs[SUCCESS] = Binary(n=1, shape=(*n, 1), dtype=torch.bool, device=device)
        self.observation_spec = Composite(obs, shape=n)
        self.action_spec = Categorical(2, shape=n, dtype=torch.int64, device=device)
        self.reward_spec = Unbounded(shape=(*n, 1), device=device)
        flag = Categorical(2, shape=(*n, 1), dtype=torch.bool, device=device)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(), shape=n)

    def _observation(self, fluent_rows: list[np.ndarray]) -> dict[str, torch.Tensor]:
        obs = {"position": torch.tensor([c.position for c in self.corridors], device=self.device)}
        if self.extractors:
            obs[FLUENTS] = torch.as_tensor(np.stack(fluent_rows), device=self.device)
        return obs

    def _reset(self, tensordict: TensorDictBase | None, **kwargs) -> TensorDictBase:
        mask = tensordict.get("_reset", None) if tensordict is not None else None
        mask = torch.ones(self.batch_size, dtype=torch.bool) if mask is None else mask.reshape(-1)
        rows = []
        for i, corridor in enumerate(self.corridors):
            if mask[i]:
                corridor.position = 0
                self.steps[i] = 0
            rows.append(self.extractors[i].reset(corridor) if self.extractors and mask[i] else None)
        if self.extractors:  # zeros for the rows not reset: torchrl's reset() keeps their previous values
            k = len(self.extractors[0].atoms)
            rows = [r if r is not None else np.zeros(k, dtype=bool) for r in rows]
        obs = self._observation(rows)
        obs[SUCCESS] = torch.zeros((*self.batch_size, 1), dtype=torch.bool)
        done = torch.zeros((*self.batch_size, 1), dtype=torch.bool, device=self.device)
        flags = {"done": done, "terminated": done.clone(), "truncated": done.clone()}
        return TensorDict({**obs, **flags}, self.batch_size)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        actions = tensordict["action"].reshape(-1).tolist()
        rows = []
        for i, (corridor, action) in enumerate(zip(self.corridors, actions, strict=True)):
            corridor.position = min(
                max(corridor.position + (1 if action == 1 else -1), 0), corridor.length - 1
            )
            if self.extractors:
                rows.append(self.extractors[i].step(corridor, action))
        self.steps += 1
        at_end = torch.tensor([c.position == c.length - 1 for c in self.corridors]).unsqueeze(-1)
        truncated = (self.steps >= self.max_steps).unsqueeze(-1) & ~at_end
        obs = self._observation(rows)
        obs[SUCCESS] = at_end
        return TensorDict(
            {
                **obs,
                "reward": at_end.float(),
                "done": at_end | truncated,
                "terminated": at_end,
                "truncated": truncated,
            },
            self.batch_size,
        )

    def successor_fluents(self, tensordict: TensorDictBase) -> np.ndarray:
        """bool ``[B, 2, k]``: the fluents that moving left (0) and right (1) would give from each corridor
        (the optional hook a shield reads; nothing is changed)."""
        if not self.extractors:
            raise RbpError("successor_fluents: the corridor was made without fluents")
        out = []
        for corridor, extractor in zip(self.corridors, self.extractors, strict=True):
            rows = []
            for action, move in enumerate((-1, 1)):
                ahead = Corridor(corridor.length, min(max(corridor.position + move, 0), corridor.length - 1))
                rows.append(copy.copy(extractor).step(ahead, action))
            out.append(np.stack(rows))
        return np.stack(out)

    def _set_seed(self, seed: int | None) -> None:
        """The corridor is deterministic; the seed only matters for sampled actions."""
        if seed is not None:
            torch.manual_seed(seed)


def make(
    env_id: str = "corridor",
    *,
    num_envs: int = 1,
    seed: int | None = None,
    fluents: Callable[[], FluentExtractor] | None = None,
    device: str = "cpu",
    length: int = 8,
    max_steps: int = 32,
    **unknown: Any,
) -> CorridorEnv:
    """A corridor of ``length`` coloured cells (``env_id`` is ``corridor`` or ``corridor-<length>``).

    A mistake is an ``RbpError`` that says what to write instead (the ``rbp`` CLI prints it, no traceback).
    """
    if unknown:
        raise RbpError(
            f"unknown option(s) for the corridor: {', '.join(sorted(unknown))} (known: length, max_steps)"
        )
    if env_id.startswith("corridor-"):
        try:
            length = int(env_id.removeprefix("corridor-"))
        except ValueError:
            raise RbpError(
                f"bad corridor id {env_id!r}: expected corridor-<length>, e.g. corridor-8"
            ) from None
    elif env_id != "corridor":
        raise RbpError(
            f"unknown environment {env_id!r} for the corridor plugin (use corridor or corridor-<n>)"
        )
    for name, value, least in (("length", length, 2), ("max_steps", max_steps, 1), ("num_envs", num_envs, 1)):
        if value < least:
            raise RbpError(f"the corridor's {name} must be at least {least}, got {value}")
    env = CorridorEnv(length=length, num_envs=num_envs, max_steps=max_steps, fluents=fluents, device=device)
    if seed is not None:
        env.set_seed(seed)
    return env
