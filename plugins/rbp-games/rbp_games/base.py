"""The torchrl side shared by the three games: specs, partial resets, seeding, the step limit, fluents.

A game is a *core*: numpy arrays over the whole batch with ``reset(rows)``, ``step(actions)`` and
``observe()`` (:class:`GameCore`). :class:`GameEnv` wraps one as a torchrl ``EnvBase`` with
``batch_size=[B]`` and the environment contract's keys (``success``, ``reward``, ``done``/``terminated``/
``truncated``, ``fluents`` when an extractor is given).

**How the fluent extractors read a batched game.** The contract is one extractor per sub-environment,
called as ``reset(env)`` and ``step(env, action)``. Here ``env`` is ``core.row(i)``: a small view of row
``i`` of the batch arrays (no copy of the game, no Python object per sub-environment kept between steps),
with the attributes the game's fluents read (:mod:`rbp_games.fluents`). Any extractor that reads those
attributes works, so the core contract is kept as it is. The game's own extractors are stateless, so when
every sub-environment's extractor is of one such class (``read_batch``, :mod:`rbp_games.fluents`) the env
reads them for the whole batch at once — the same values, without B calls a step; a batched-fluents
contract in the core would make that a contract instead of a plugin's own shortcut.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Binary, Categorical, Composite, TensorSpec, Unbounded
from torchrl.envs import EnvBase

from rbp_games.seeding import fresh_seed
from rbplatform.errors import RbpError
from rbplatform.fluents import FluentExtractor
from rbplatform.keys import FLUENTS, SUCCESS


@dataclass
class StepOutcome:
    """One agent step of every row: float ``reward``; bool ``terminated``, ``success``, ``truncated``."""

    reward: np.ndarray
    terminated: np.ndarray
    success: np.ndarray
    truncated: np.ndarray | None = None


class GameCore(Protocol):
    """A game over a batch of ``num_envs`` rows, in numpy."""

    num_envs: int
    num_actions: int

    def seed(self, seed: int) -> None:
        """Restart every row's random stream from ``seed`` (episode counters back to 0)."""

    def reset(self, rows: np.ndarray) -> None:
        """Start new episodes in the rows of the bool mask ``rows``."""

    def step(self, actions: np.ndarray) -> StepOutcome:
        """Apply one action per row (int64 ``[B]``)."""

    def observe(self) -> dict[str, np.ndarray]:
        """The agent's observations, one array ``[B, ...]`` per key."""

    def observation_specs(self, batch: torch.Size, device: torch.device) -> dict[str, TensorSpec]:
        """The torchrl spec of each key of :meth:`observe`."""

    def row(self, i: int) -> Any:
        """What sub-environment ``i``'s fluent extractor reads."""


class GameEnv(EnvBase):
    """A :class:`GameCore` as a torchrl environment; ``max_steps`` agent steps truncate an episode."""

    def __init__(
        self,
        core: GameCore,
        *,
        max_steps: int,
        fluents: Callable[[], FluentExtractor] | None = None,
        device: str | torch.device = "cpu",
    ):
        super().__init__(device=device, batch_size=torch.Size([core.num_envs]))
        self.core = core
        self.max_steps = max_steps
        self.extractors = [fluents() for _ in range(core.num_envs)] if fluents is not None else []
        self.atoms: tuple[str, ...] = tuple(self.extractors[0].atoms) if self.extractors else ()
        kinds = {type(e) for e in self.extractors}
        self._batch_reader = (
            kinds.pop() if len(kinds) == 1 and hasattr(next(iter(kinds)), "read_batch") else None
        )
        self.steps = np.zeros(core.num_envs, dtype=np.int64)
        self._fluents = np.zeros((core.num_envs, len(self.atoms)), dtype=bool)
        core.seed(fresh_seed())
        b = self.batch_size
        obs: dict[str, TensorSpec] = dict(core.observation_specs(b, self.device))
        obs[SUCCESS] = Categorical(2, shape=(*b, 1), dtype=torch.bool, device=self.device)
        if self.atoms:
            k = len(self.atoms)
            obs[FLUENTS] = Binary(n=k, shape=(*b, k), dtype=torch.bool, device=self.device)
        self.observation_spec = Composite(obs, shape=b)
        self.action_spec = Categorical(core.num_actions, shape=b, dtype=torch.int64, device=self.device)
        self.reward_spec = Unbounded(shape=(*b, 1), dtype=torch.float32, device=self.device)
        flag = Categorical(2, shape=(*b, 1), dtype=torch.bool, device=self.device)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(), shape=b)

    # -- torchrl hooks -------------------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        self.core.seed(fresh_seed() if seed is None else int(seed))

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        n = self.core.num_envs
        rows = np.ones(n, dtype=bool) if mask is None else mask.reshape(n).numpy(force=True).astype(bool)
        self.core.reset(rows)
        self.steps[rows] = 0
        self._fluents[:] = False  # rows not reset: torchrl keeps their previous values
        if self._batch_reader is not None:
            self._fluents[rows] = self._batch_reader.read_batch(self.core, self.atoms)[rows]
        for i in np.flatnonzero(rows).tolist() if self.extractors and self._batch_reader is None else ():
            self._fluents[i] = self.extractors[i].reset(self.core.row(i))
        out = self._observation()
        out[SUCCESS] = torch.zeros((n, 1), dtype=torch.bool)
        done = torch.zeros((n, 1), dtype=torch.bool)
        out.update(done=done, terminated=done.clone(), truncated=done.clone())
        return TensorDict(out, batch_size=self.batch_size, device=self.device)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        actions = tensordict.get("action").reshape(-1).numpy(force=True).astype(np.int64)
        outcome = self.core.step(actions)
        self.steps += 1
        if self._batch_reader is not None:
            self._fluents = self._batch_reader.read_batch(self.core, self.atoms)
        else:
            for i, extractor in enumerate(self.extractors):
                self._fluents[i] = extractor.step(self.core.row(i), int(actions[i]))
        terminated = outcome.terminated
        truncated = self.steps >= self.max_steps
        if outcome.truncated is not None:
            truncated = truncated | outcome.truncated
        truncated = truncated & ~terminated
        out = self._observation()
        out.update(
            {
                "reward": torch.from_numpy(outcome.reward.astype(np.float32)).unsqueeze(-1),
                SUCCESS: torch.from_numpy(outcome.success.copy()).unsqueeze(-1),
                "terminated": torch.from_numpy(terminated.copy()).unsqueeze(-1),
                "truncated": torch.from_numpy(truncated).unsqueeze(-1),
                "done": torch.from_numpy(terminated | truncated).unsqueeze(-1),
            }
        )
        return TensorDict(out, batch_size=self.batch_size, device=self.device)

    def _observation(self) -> dict[str, torch.Tensor]:
        out = {
            key: torch.from_numpy(np.ascontiguousarray(v).copy()) for key, v in self.core.observe().items()
        }
        if self.atoms:
            out[FLUENTS] = torch.from_numpy(self._fluents.copy())
        return out


def check_options(game: str, given: Mapping[str, Any], known: Mapping[str, Any]) -> None:
    """One RbpError naming an unknown option of ``game`` and the known ones."""
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise RbpError(
            f"unknown option(s) for {game}: {', '.join(unknown)} (known: {', '.join(sorted(known))})"
        )


def need(ok: bool, message: str) -> None:
    """Raise RbpError(message) unless ``ok``."""
    if not ok:
        raise RbpError(message)


def whole(name: str, value: Any, least: int) -> int:
    """``value`` as an int of at least ``least``, else one RbpError naming ``name``."""
    need(
        isinstance(value, int | np.integer) and not isinstance(value, bool) and value >= least,
        f"{name} must be a whole number of at least {least}, got {value!r}",
    )
    return int(value)


def number(name: str, value: Any) -> float:
    """``value`` as a float, else one RbpError naming ``name``."""
    need(
        isinstance(value, int | float) and not isinstance(value, bool),
        f"{name} must be a number, got {value!r}",
    )
    return float(value)
