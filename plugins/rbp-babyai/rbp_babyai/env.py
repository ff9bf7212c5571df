"""BabyAI and MiniGrid levels as one batched torchrl environment.

``make("BabyAI-GoToRedBall-v0", num_envs=16, seed=0)`` steps 16 minigrid environments in this process and
returns one TensorDict per batch: the 7×7×3 symbolic view ``image`` (uint8), ``direction``, the mission as
token ids (``mission``, see :mod:`rbp_babyai.mission`), the level's own ``success`` flag and, when a fluent
extractor is given, ``fluents`` (bool ``[k]``). Finished sub-environments report ``done``; the collector
resets exactly those through torchrl's ``_reset`` mask (torchrl's usual auto-reset contract).

>>> env = make("BabyAI-GoToRedBall-v0", num_envs=4, seed=0)   # doctest: +SKIP
>>> env.rollout(8)["next", "image"].shape                     # doctest: +SKIP
torch.Size([4, 8, 7, 7, 3])
"""

from __future__ import annotations

import contextlib
import difflib
import io
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import minigrid  # noqa: F401  (registers the BabyAI-* and MiniGrid-* ids)
import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Binary, Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from rbp_babyai import observation
from rbp_babyai.mission import MAX_MISSION_TOKENS, VOCAB_SIZE, tokenize
from rbplatform.errors import RbpError
from rbplatform.fluents import FluentExtractor

NUM_ACTIONS = 7  # minigrid.core.actions.Actions: left right forward pickup drop toggle done
GRID_CHANGING = (3, 4, 5)  # pickup, drop, toggle: the actions that change the cell in front
DIR_TO_VEC = ((1, 0), (0, 1), (-1, 0), (0, -1))
_NO_OBS = {"image": None, "direction": 0, "mission": ""}


def _skip_obs() -> dict[str, Any]:
    """Stands in for ``gen_obs`` inside minigrid's step and reset when the batch builds the views."""
    return _NO_OBS


def level_ids(prefix: str = "BabyAI-") -> list[str]:
    """Every gymnasium id that minigrid registers under ``prefix`` (``BabyAI-`` or ``MiniGrid-``)."""
    return [k for k in gym.registry if k.startswith(prefix)]


def _make_one(env_id: str, options: dict[str, Any]) -> Any:
    if env_id not in gym.registry or not env_id.startswith(("BabyAI-", "MiniGrid-")):
        known = level_ids("BabyAI-") + level_ids("MiniGrid-")
        close = difflib.get_close_matches(env_id, known, n=3, cutoff=0.5)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise RbpError(
            f"unknown BabyAI/MiniGrid level {env_id!r}{hint} (ids start with BabyAI- or MiniGrid-)"
        )
    try:
        return gym.make(env_id, **options).unwrapped
    except TypeError as exc:
        raise RbpError(f"bad option for {env_id}: {exc}") from None


class BabyAIEnv(EnvBase):
    """``num_envs`` minigrid environments of one level, stepped together with one TensorDict per batch.

    ``envs`` are the minigrid environments themselves (unwrapped). With ``fast_obs`` (the default, where the
    level allows it, see :mod:`rbp_babyai.observation`) the views of the whole batch are built at once and
    each sub-environment's own ``gen_obs`` is switched off (``MiniGridEnv.gen_obs(env)`` gives minigrid's).
    """

    def __init__(
        self,
        env_id: str,
        *,
        num_envs: int = 1,
        fluents: Callable[[], FluentExtractor] | None = None,
        device: str | torch.device = "cpu",
        max_mission_tokens: int = MAX_MISSION_TOKENS,
        quiet: bool = True,
        fast_obs: bool = True,
        **options: Any,
    ):
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.env_id = env_id
        self.envs = [_make_one(env_id, options) for _ in range(num_envs)]
        self.extractors = [fluents() for _ in range(num_envs)] if fluents is not None else []
        self.atoms: tuple[str, ...] = tuple(self.extractors[0].atoms) if self.extractors else ()
        self.max_mission_tokens = max_mission_tokens
        self._quiet = quiet
        self._pending_seeds: list[int | None] = [None] * num_envs
        self._view = None
        if fast_obs and all(observation.supports(env) for env in self.envs):
            self._view = observation.BatchedView(self.envs)
            for env in self.envs:
                env.gen_obs = _skip_obs

        n = num_envs
        view = self.envs[0].observation_space["image"].shape
        self._image = np.zeros((n, *view), dtype=np.uint8)
        self._direction = np.zeros(n, dtype=np.int64)
        self._mission = np.zeros((n, max_mission_tokens), dtype=np.int64)
        self._fluents = np.zeros((n, len(self.atoms)), dtype=bool)
        self._reward = np.zeros((n, 1), dtype=np.float32)
        self._terminated = np.zeros((n, 1), dtype=bool)
        self._truncated = np.zeros((n, 1), dtype=bool)

        b = self.batch_size
        obs = {
            "image": Bounded(0, 255, shape=(*b, *view), dtype=torch.uint8, device=device),
            "direction": Categorical(4, shape=b, dtype=torch.int64, device=device),
            "mission": Bounded(
                0, VOCAB_SIZE - 1, shape=(*b, max_mission_tokens), dtype=torch.int64, device=device
            ),
            "success": Categorical(2, shape=(*b, 1), dtype=torch.bool, device=device),
        }
        if self.extractors:
            k = len(self.atoms)
            obs["fluents"] = Binary(n=k, shape=(*b, k), dtype=torch.bool, device=device)
        self.observation_spec = Composite(obs, shape=b)
        self.action_spec = Categorical(NUM_ACTIONS, shape=b, dtype=torch.int64, device=device)
        self.reward_spec = Unbounded(shape=(*b, 1), dtype=torch.float32, device=device)
        flag = Categorical(2, shape=(*b, 1), dtype=torch.bool, device=device)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(), shape=b)

    # -- torchrl hooks -------------------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        """Sub-environment ``i`` is reset with ``seed + i`` at its next reset, then follows its own stream."""
        self._pending_seeds = [None if seed is None else seed + i for i in range(len(self.envs))]

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        rows = range(len(self.envs)) if mask is None else mask.reshape(-1).nonzero().reshape(-1).tolist()
        quiet = contextlib.redirect_stdout(io.StringIO()) if self._quiet else contextlib.nullcontext()
        with quiet:  # minigrid prints every rejected level sample
            for i in rows:
                self._reset_one(i)
        if self._view is not None:
            self._view.images(self._image)
        self._reward[rows] = 0.0
        self._terminated[rows] = False
        self._truncated[rows] = False
        out = self._observation()
        done = torch.zeros((*self.batch_size, 1), dtype=torch.bool, device=self.device)
        out["done"], out["terminated"], out["truncated"] = done, done.clone(), done.clone()
        return self._tensordict(out)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        actions = tensordict.get("action").reshape(-1).tolist()
        image, direction, reward = self._image, self._direction, self._reward
        terminated, truncated = self._terminated, self._truncated
        extractors, view = self.extractors, self._view
        for i, (env, action) in enumerate(zip(self.envs, actions, strict=True)):
            obs, r, term, trunc, _ = env.step(action)
            if view is None:
                image[i] = obs["image"]
            elif action in GRID_CHANGING:
                dx, dy = DIR_TO_VEC[env.agent_dir]
                view.update(i, int(env.agent_pos[0]) + dx, int(env.agent_pos[1]) + dy)
            direction[i] = env.agent_dir
            reward[i, 0] = r
            terminated[i, 0] = term
            truncated[i, 0] = trunc
            if extractors:
                self._fluents[i] = extractors[i].step(env, action)
        if view is not None:
            view.images(image)
        out = self._observation()
        out["reward"] = torch.from_numpy(reward.copy())
        term_t = torch.from_numpy(terminated.copy())
        trunc_t = torch.from_numpy(truncated.copy())
        # success: the level's own signal; BabyAI and MiniGrid only reward an achieved mission
        out["success"] = term_t & (out["reward"] > 0)
        out["terminated"], out["truncated"], out["done"] = term_t, trunc_t, term_t | trunc_t
        return self._tensordict(out)

    # -- helpers ---------------------------------------------------------------------------------------
    def _reset_one(self, i: int) -> None:
        env = self.envs[i]
        seed, self._pending_seeds[i] = self._pending_seeds[i], None
        obs, _ = env.reset(seed=seed)
        if self._view is not None:
            self._view.reset(i)
        else:  # PutNext…Carrying levels hand the agent its object after generating the observation
            self._image[i] = (env.gen_obs() if env.carrying is not None else obs)["image"]
        self._direction[i] = env.agent_dir
        self._mission[i] = tokenize(env.mission, self.max_mission_tokens)
        if self.extractors:
            self._fluents[i] = self.extractors[i].reset(env)

    def _observation(self) -> dict[str, torch.Tensor]:
        out = {
            "image": torch.from_numpy(self._image.copy()),
            "direction": torch.from_numpy(self._direction.copy()),
            "mission": torch.from_numpy(self._mission.copy()),
            "success": torch.zeros((*self.batch_size, 1), dtype=torch.bool),
        }
        if self.extractors:
            out["fluents"] = torch.from_numpy(self._fluents.copy())
        return out

    def _tensordict(self, out: dict[str, torch.Tensor]) -> TensorDictBase:
        td = TensorDict(out, batch_size=self.batch_size)
        return td if self.device == torch.device("cpu") else td.to(self.device)

    def missions(self) -> list[str]:
        """The current mission text of every sub-environment."""
        return [env.mission for env in self.envs]


def make(
    env_id: str,
    *,
    num_envs: int = 1,
    seed: int | None = None,
    fluents: Callable[[], FluentExtractor] | None = None,
    device: str | torch.device = "cpu",
    max_mission_tokens: int = MAX_MISSION_TOKENS,
    **options: Any,
) -> BabyAIEnv:
    """Any ``BabyAI-*`` or ``MiniGrid-*`` level as a torchrl environment with ``batch_size=[num_envs]``.

    ``fluents`` is a zero-argument callable returning one fluent extractor per sub-environment (e.g.
    ``functools.partial(BabyAIFluents, atoms)``); ``options`` go to the level's constructor
    (``gymnasium.make``), e.g. ``room_size`` or ``max_steps``; ``quiet=False`` keeps minigrid's prints.
    """
    if num_envs < 1:
        raise RbpError(f"num_envs must be at least 1, got {num_envs}")
    env = BabyAIEnv(
        env_id,
        num_envs=num_envs,
        fluents=fluents,
        device=device,
        max_mission_tokens=max_mission_tokens,
        **options,
    )
    if seed is not None:
        env.set_seed(seed)
    return env
