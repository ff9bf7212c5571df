"""Episodes and their statistics: what training and evaluation report, computed and named in one place.

A batch is ``[envs, time]`` (time last, as torchrl collectors return it; evaluation feeds one step at a
time as ``[envs, 1]``). Episodes run across batches, so running sums per environment carry over;
:meth:`EpisodeStats.update` returns the episodes that ended in the batch, and :func:`episode_metrics`
names their rates: ``success_rate``, ``bolt_satisfaction`` (every bolt), ``bolt_<name>_satisfaction``,
``bolt_<name>_possible`` and ``bolt_<name>_satisfaction_possible`` (over the episodes whose level could
satisfy the bolt), ``bolt_reward``, ``episode_return`` (the mission's reward only), ``episode_length``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import torch
from tensordict import TensorDictBase

from rbplatform.keys import BOLT_POSSIBLE, BOLT_REWARD, BOLT_SATISFIED, SUCCESS


@dataclass
class Episodes:
    """Finished episodes, one entry each, in order of ending."""

    env: torch.Tensor  # int64: the sub-environment it ran in
    env_return: torch.Tensor  # the mission's reward only
    bolt_return: torch.Tensor  # [episodes, n_bolts]
    length: torch.Tensor
    success: torch.Tensor  # bool
    bolt_satisfied: torch.Tensor  # bool [episodes, n_bolts]
    bolt_possible: torch.Tensor  # bool [episodes, n_bolts]: the level could satisfy the bolt

    def __len__(self) -> int:
        return int(self.length.numel())

    @classmethod
    def empty(cls, n_bolts: int) -> Episodes:
        bolts = torch.zeros(0, n_bolts, dtype=torch.bool)
        return cls(
            torch.zeros(0, dtype=torch.int64),
            torch.zeros(0),
            torch.zeros(0, n_bolts),
            torch.zeros(0, dtype=torch.int64),
            torch.zeros(0, dtype=torch.bool),
            bolts,
            bolts.clone(),
        )

    @classmethod
    def cat(cls, parts: list[Episodes], n_bolts: int) -> Episodes:
        if not parts:
            return cls.empty(n_bolts)
        return cls(*(torch.cat([getattr(p, f.name) for p in parts]) for f in fields(cls)))

    def __getitem__(self, index: torch.Tensor) -> Episodes:
        return Episodes(*(getattr(self, f.name)[index] for f in fields(self)))


class EpisodeStats:
    """Accumulates rewards per environment across batches and reads each episode's outcome at its end."""

    def __init__(self, n_bolts: int):
        self.n_bolts = n_bolts
        self._env_return: torch.Tensor | None = None
        self._bolt_return: torch.Tensor | None = None
        self._length: torch.Tensor | None = None

    def update(self, data: TensorDictBase) -> Episodes:
        nxt = data["next"]
        n_envs, steps = data.shape[0], data.shape[-1]
        reward = nxt["reward"].reshape(n_envs, steps).float()
        if self.n_bolts:
            bolt = nxt[BOLT_REWARD].reshape(n_envs, steps, self.n_bolts).float()
        else:
            bolt = reward.new_zeros(n_envs, steps, 0)
        env_reward = reward - bolt.sum(-1)
        done = nxt["done"].reshape(n_envs, steps)
        success = nxt[SUCCESS].reshape(n_envs, steps)
        present = set(nxt.keys()) if self.n_bolts else set()
        flags = {
            key: nxt[key].reshape(n_envs, steps, self.n_bolts) if key in present else None
            for key in (BOLT_SATISFIED, BOLT_POSSIBLE)
        }
        if self._length is None or self._length.shape[0] != n_envs:
            self._reset(n_envs)
        ended_parts = []
        for t in range(steps):
            self._env_return += env_reward[:, t]
            self._bolt_return += bolt[:, t]
            self._length += 1
            ended = done[:, t]
            if not ended.any():
                continue
            n_ended = int(ended.sum())
            satisfied, possible = (
                flags[key][ended, t]
                if flags[key] is not None
                else torch.full((n_ended, self.n_bolts), default)
                for key, default in ((BOLT_SATISFIED, False), (BOLT_POSSIBLE, True))
            )
            ended_parts.append(
                Episodes(
                    ended.nonzero().reshape(-1),
                    self._env_return[ended].clone(),
                    self._bolt_return[ended].clone(),
                    self._length[ended].clone(),
                    success[ended, t],
                    satisfied,
                    possible,
                )
            )
            self._env_return[ended] = 0
            self._bolt_return[ended] = 0
            self._length[ended] = 0
        return Episodes.cat(ended_parts, self.n_bolts)

    def _reset(self, n_envs: int) -> None:
        self._env_return = torch.zeros(n_envs)
        self._bolt_return = torch.zeros(n_envs, self.n_bolts)
        self._length = torch.zeros(n_envs, dtype=torch.int64)


def episode_metrics(
    episodes: Episodes,
    bolt_names: list[str],
    prefix: str,
    *,
    count_possible: bool = False,
    intervals: bool = False,
    own_bolts: int | None = None,
) -> dict[str, float]:
    """The rates of ``episodes`` named ``<prefix><metric>`` (empty when there are none).

    ``count_possible``: also each bolt's ``_possible`` and ``_satisfaction_possible``; ``intervals``: a 95%
    Wilson interval (``_ci_low``, ``_ci_high``) for every rate; ``own_bolts``: ``bolt_satisfaction`` is over
    the first ``own_bolts`` bolts only (the others are only observed).
    """
    if not len(episodes):
        return {}
    out = {
        f"{prefix}episode_return": episodes.env_return.mean().item(),
        f"{prefix}episode_length": episodes.length.float().mean().item(),
    }

    def rate(name: str, values: torch.Tensor) -> None:
        n, k = values.numel(), int(values.sum())
        out[prefix + name] = k / n if n else math.nan
        if intervals:
            out[f"{prefix}{name}_ci_low"], out[f"{prefix}{name}_ci_high"] = wilson_interval(k, n)

    rate("success_rate", episodes.success)
    if not bolt_names:
        return out
    own = len(bolt_names) if own_bolts is None else own_bolts
    if own:
        rate("bolt_satisfaction", episodes.bolt_satisfied[:, :own].all(-1))
    out[f"{prefix}bolt_reward"] = episodes.bolt_return.sum(-1).mean().item()
    for i, name in enumerate(bolt_names):
        satisfied = episodes.bolt_satisfied[:, i]
        rate(f"bolt_{name}_satisfaction", satisfied)
        if count_possible:
            possible = episodes.bolt_possible[:, i]
            out[f"{prefix}bolt_{name}_possible"] = possible.float().mean().item()
            if possible.any():
                rate(f"bolt_{name}_satisfaction_possible", satisfied[possible])
    return out


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95% by default); ``(nan, nan)`` for ``n = 0``."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)
