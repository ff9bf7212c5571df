"""BabyAI and MiniGrid levels as one batched torchrl environment.

``make("BabyAI-GoToRedBall-v0", num_envs=16, seed=0)`` steps 16 minigrid environments in this process and
returns one TensorDict per batch: the 7×7×3 symbolic view ``image`` (uint8), ``direction``, the mission as
token ids (``mission``, see :mod:`rbp_babyai.mission`), the level's own ``success`` flag and, when a fluent
extractor is given, ``fluents`` (bool ``[k]``). Finished sub-environments report ``done``; the collector
resets exactly those through torchrl's ``_reset`` mask (torchrl's usual auto-reset contract).

>>> env = make("BabyAI-GoToRedBall-v0", num_envs=4, seed=0)
>>> env.rollout(8)["next", "image"].shape
torch.Size([4, 8, 7, 7, 3])
"""

from __future__ import annotations

import difflib
import itertools
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import gymnasium as gym
import minigrid  # noqa: F401  (registers the BabyAI-* and MiniGrid-* ids)
import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Binary, Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from rbp_babyai import lookahead
from rbp_babyai.blocks import Arrays, Block, RemoteBlock
from rbp_babyai.mission import MAX_MISSION_TOKENS, VOCAB_SIZE, detokenize
from rbplatform.errors import RbpError
from rbplatform.fluents import FluentExtractor
from rbplatform.keys import FLUENTS, IMAGE, MISSION, SUCCESS

NUM_ACTIONS = 7  # minigrid.core.actions.Actions: left right forward pickup drop toggle done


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

    With ``fast_obs`` (the default, where the level allows it, see :mod:`rbp_babyai.observation`) the views
    of a whole block are built at once and each sub-environment's own ``gen_obs`` is switched off
    (``MiniGridEnv.gen_obs(env)`` gives minigrid's). With ``workers > 1`` the sub-environments are split into
    that many blocks, all but the first in worker processes (:mod:`rbp_babyai.blocks`); ``envs`` holds the
    minigrid environments of this process (all of them when ``workers == 1``).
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
        workers: int = 1,
        **options: Any,
    ):
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        if workers < 1:
            raise RbpError(f"workers must be at least 1, got {workers}")
        workers = min(workers, num_envs)  # at least one sub-environment per block
        self.env_id = env_id
        make_one = partial(_make_one, env_id, options)
        probe = make_one()  # fails here, in this process, on an unknown level or a bad option
        view = probe.observation_space["image"].shape
        self.atoms: tuple[str, ...] = tuple(fluents().atoms) if fluents is not None else ()
        self._pending_seeds: list[int | None] = [None] * num_envs
        self._arrays = Arrays.allocate(num_envs, view, max_mission_tokens, len(self.atoms), workers > 1)
        bounds = np.linspace(0, num_envs, workers + 1).round().astype(int).tolist()
        slices = [slice(a, b) for a, b in itertools.pairwise(bounds)]
        build = [partial(Block, make_one, rows, self._arrays, fluents, fast_obs, quiet) for rows in slices]
        self._local = build[0]()
        self._remote: list[RemoteBlock] = []
        try:
            for i, rows in enumerate(slices[1:], start=1):
                self._remote.append(RemoteBlock(build[i], rows, name=f"rbp-babyai-worker-{i}"))
        except BaseException:
            self._close_workers()
            raise
        self._missions = [""] * num_envs

        b = self.batch_size
        obs = {
            IMAGE: Bounded(0, 255, shape=(*b, *view), dtype=torch.uint8, device=device),
            "direction": Categorical(4, shape=b, dtype=torch.int64, device=device),
            MISSION: Bounded(
                0, VOCAB_SIZE - 1, shape=(*b, max_mission_tokens), dtype=torch.int64, device=device
            ),
            SUCCESS: Categorical(2, shape=(*b, 1), dtype=torch.bool, device=device),
        }
        if self.atoms:
            k = len(self.atoms)
            obs[FLUENTS] = Binary(n=k, shape=(*b, k), dtype=torch.bool, device=device)
        self.observation_spec = Composite(obs, shape=b)
        self.action_spec = Categorical(NUM_ACTIONS, shape=b, dtype=torch.int64, device=device)
        self.reward_spec = Unbounded(shape=(*b, 1), dtype=torch.float32, device=device)
        flag = Categorical(2, shape=(*b, 1), dtype=torch.bool, device=device)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(), shape=b)

    @property
    def envs(self) -> list[Any]:
        """The minigrid environments stepped in this process (all of them unless ``workers > 1``)."""
        return self._local.envs

    # -- torchrl hooks -------------------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        """Sub-environment ``i`` is reset with ``seed + i`` at its next reset, then follows its own stream."""
        self._pending_seeds = [None if seed is None else seed + i for i in range(self.batch_size[0])]

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        n = self.batch_size[0]
        rows = range(n) if mask is None else mask.reshape(-1).nonzero().reshape(-1).tolist()
        chosen = set(rows)
        started = []
        for block in self._remote:  # the workers reset theirs while this process resets its own
            mine = [i for i in range(block.rows.start, block.rows.stop) if i in chosen]
            if mine:
                block.send_reset([i - block.rows.start for i in mine], self._take_seeds(mine))
                started.append((block, mine))
        local = [i for i in range(self._local.rows.start, self._local.rows.stop) if i in chosen]
        for i, text in zip(local, self._local.reset(local, self._take_seeds(local)), strict=True):
            self._missions[i] = text
        for block, mine in started:
            for i, text in zip(mine, block.wait(), strict=True):
                self._missions[i] = text
        out = self._observation()
        done = torch.zeros((*self.batch_size, 1), dtype=torch.bool, device=self.device)
        out["done"], out["terminated"], out["truncated"] = done, done.clone(), done.clone()
        return self._tensordict(out)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        arrays = self._arrays
        arrays.action[:] = tensordict.get("action").reshape(-1).numpy(force=True)
        for block in self._remote:
            block.send_step()
        self._local.step()
        for block in self._remote:
            block.wait()
        out = self._observation()
        out["reward"] = torch.from_numpy(arrays.reward.copy())
        term_t = torch.from_numpy(arrays.terminated.copy())
        trunc_t = torch.from_numpy(arrays.truncated.copy())
        # success: the level's own signal; BabyAI and MiniGrid only reward an achieved mission
        out[SUCCESS] = term_t & (out["reward"] > 0)
        out["terminated"], out["truncated"], out["done"] = term_t, trunc_t, term_t | trunc_t
        return self._tensordict(out)

    def close(self, *, raise_if_closed: bool = True) -> None:
        self._close_workers()
        super().close(raise_if_closed=raise_if_closed)

    # -- helpers ---------------------------------------------------------------------------------------
    def _take_seeds(self, rows: list[int]) -> list[int | None]:
        seeds = [self._pending_seeds[i] for i in rows]
        for i in rows:
            self._pending_seeds[i] = None
        return seeds

    def _close_workers(self) -> None:
        for block in getattr(self, "_remote", []):
            block.close()
        self._remote = []

    def _observation(self) -> dict[str, torch.Tensor]:
        arrays = self._arrays
        out = {
            IMAGE: torch.from_numpy(arrays.image.copy()),
            "direction": torch.from_numpy(arrays.direction.copy()),
            MISSION: torch.from_numpy(arrays.mission.copy()),
            SUCCESS: torch.zeros((*self.batch_size, 1), dtype=torch.bool),
        }
        if self.atoms:
            out[FLUENTS] = torch.from_numpy(arrays.fluents.copy())
        return out

    def _tensordict(self, out: dict[str, torch.Tensor]) -> TensorDictBase:
        # on the env's device, as the tensordicts torchrl writes it into are: with none, every write of it
        # (``tensordict.set("next", ...)`` at each step) would cast it again, entry by entry
        return TensorDict(out, batch_size=self.batch_size, device=self.device)

    def missions(self) -> list[str]:
        """The current mission text of every sub-environment."""
        return list(self._missions)

    # -- the optional hooks of the environment contract (evaluation GIFs, shields) --------------------
    def render_frames(self, tensordict: TensorDictBase) -> np.ndarray:
        """uint8 ``[B, H, W, 3]``: each row's 7×7 view drawn as minigrid draws it (the agent at the bottom
        centre, facing up)."""
        return np.stack([view_frame(image) for image in tensordict.get(IMAGE).numpy(force=True)])

    def successor_fluents(self, tensordict: TensorDictBase) -> np.ndarray:
        """bool ``[B, 7, k]``: the fluents each action would give from each level's current state, the
        levels and their extractors left as they are (:mod:`rbp_babyai.lookahead`; a shield reads it)."""
        if self._remote:
            raise RbpError("successor_fluents reads the levels in this process: use workers=1 with a shield")
        if not self._local.extractors:
            raise RbpError("successor_fluents: the environment was made without fluents")
        pairs = zip(self._local.envs, self._local.extractors, strict=True)
        return np.stack([lookahead.successor_fluents(env, extractor) for env, extractor in pairs])

    def describe_missions(self, tensordict: TensorDictBase) -> list[str]:
        """Each row's mission in words, from its token ids."""
        missions = tensordict.get(MISSION)
        return [detokenize(row) for row in missions.reshape(-1, missions.shape[-1]).tolist()]


def view_frame(image: np.ndarray, tile: int = 24) -> np.ndarray:
    """An agent's view (minigrid's encoded ``[7, 7, 3]`` image) rendered as an RGB picture."""
    from minigrid.core.grid import Grid

    grid, vis = Grid.decode(image.astype(np.uint8))
    w = image.shape[0]
    return grid.render(tile, agent_pos=(w // 2, w - 1), agent_dir=3, highlight_mask=vis)


def make(
    env_id: str,
    *,
    num_envs: int = 1,
    seed: int | None = None,
    fluents: Callable[[], FluentExtractor] | None = None,
    device: str | torch.device = "cpu",
    max_mission_tokens: int = MAX_MISSION_TOKENS,
    workers: int = 1,
    **options: Any,
) -> BabyAIEnv:
    """Any ``BabyAI-*`` or ``MiniGrid-*`` level as a torchrl environment with ``batch_size=[num_envs]``.

    ``fluents`` is a zero-argument callable returning one fluent extractor per sub-environment (e.g.
    ``functools.partial(BabyAIFluents, atoms)``); ``options`` go to the level's constructor
    (``gymnasium.make``), e.g. ``room_size`` or ``max_steps``; ``quiet=False`` keeps minigrid's prints.
    ``workers > 1`` steps the sub-environments in that many blocks, all but one in worker processes.
    """
    if num_envs < 1:
        raise RbpError(f"num_envs must be at least 1, got {num_envs}")
    env = BabyAIEnv(
        env_id,
        num_envs=num_envs,
        fluents=fluents,
        device=device,
        max_mission_tokens=max_mission_tokens,
        workers=workers,
        **options,
    )
    if seed is not None:
        env.set_seed(seed)
    return env


def planning_episode(env_id: str, *, seed: int, atoms: Sequence[str] = (), **options: Any) -> Any:
    """``make``'s ``planning_episode`` hook (``rbp plan``, :mod:`rbplatform.planning`): level ``env_id``
    reset with ``seed``, with fluents over ``atoms`` and its mission's atoms
    (:class:`~rbp_babyai.planner.BabyAIEpisode`)."""
    from rbp_babyai.planner import BabyAIEpisode

    return BabyAIEpisode(env_id, seed=seed, atoms=atoms, **options)


planning_episode.fluents = "babyai"  # the rbplatform.fluents plugin whose atoms the episodes ground
make.planning_episode = planning_episode
