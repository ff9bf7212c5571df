"""Episode statistics from collected batches: returns, success, bolt satisfaction.

A batch is ``[envs, time]`` (time last, as torchrl collectors return it). Episodes run across batches, so
running sums per environment carry over; :meth:`EpisodeStats.update` returns the episodes that ended in
the batch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase


@dataclass
class Episodes:
    """The episodes that ended in one batch (one entry per episode, in order of ending)."""

    env_return: torch.Tensor  # mission reward only
    bolt_return: torch.Tensor  # [episodes, n_bolts]
    length: torch.Tensor
    success: torch.Tensor  # bool
    bolt_satisfied: torch.Tensor  # bool [episodes, n_bolts]
    bolt_possible: torch.Tensor  # bool [episodes, n_bolts]: the level held the objects the bolt names

    def __len__(self) -> int:
        return int(self.length.numel())


class EpisodeStats:
    """Accumulates rewards per environment across batches and reads each episode's outcome at its end."""

    def __init__(self, n_bolts: int):
        self.n_bolts = n_bolts
        self._env_return: torch.Tensor | None = None
        self._bolt_return: torch.Tensor | None = None
        self._length: torch.Tensor | None = None

    def update(self, data: TensorDictBase) -> Episodes:
        nxt = data["next"]
        steps = data.shape[-1]
        reward = nxt["reward"].reshape(-1, steps).float()
        if self.n_bolts:
            bolt = nxt["bolt_reward"].reshape(-1, steps, self.n_bolts).float()
        else:
            bolt = reward.new_zeros(*reward.shape, 0)
        env_reward = reward - bolt.sum(-1)
        done = nxt["done"].reshape(-1, steps)
        success = nxt["success"].reshape(-1, steps)
        if self._length is None or self._length.shape[0] != reward.shape[0]:
            self._reset(reward.shape[0])
        outcomes: dict[str, list[torch.Tensor]] = {k: [] for k in Episodes.__dataclass_fields__}
        for t in range(steps):
            self._env_return += env_reward[:, t]
            self._bolt_return += bolt[:, t]
            self._length += 1
            ended = done[:, t]
            if ended.any():
                outcomes["env_return"].append(self._env_return[ended].clone())
                outcomes["bolt_return"].append(self._bolt_return[ended].clone())
                outcomes["length"].append(self._length[ended].clone())
                outcomes["success"].append(success[ended, t])
                n_ended = int(ended.sum())
                for key in ("bolt_satisfied", "bolt_possible"):
                    if self.n_bolts and key in nxt:
                        value = nxt[key].reshape(-1, steps, self.n_bolts)[ended, t]
                    else:
                        value = torch.full((n_ended, self.n_bolts), key == "bolt_possible")
                    outcomes[key].append(value)
                self._env_return[ended] = 0
                self._bolt_return[ended] = 0
                self._length[ended] = 0
        empty = {
            "env_return": torch.zeros(0),
            "bolt_return": torch.zeros(0, self.n_bolts),
            "length": torch.zeros(0, dtype=torch.int64),
            "success": torch.zeros(0, dtype=torch.bool),
            "bolt_satisfied": torch.zeros(0, self.n_bolts, dtype=torch.bool),
            "bolt_possible": torch.zeros(0, self.n_bolts, dtype=torch.bool),
        }
        return Episodes(**{k: torch.cat(v) if v else empty[k] for k, v in outcomes.items()})

    def _reset(self, n_envs: int) -> None:
        self._env_return = torch.zeros(n_envs)
        self._bolt_return = torch.zeros(n_envs, self.n_bolts)
        self._length = torch.zeros(n_envs, dtype=torch.int64)


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95% by default); ``(nan, nan)`` for ``n = 0``."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)
