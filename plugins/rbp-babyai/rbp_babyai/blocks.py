"""Blocks of sub-environments that step themselves, in this process or in a worker process.

:class:`~rbp_babyai.env.BabyAIEnv` keeps its batch in numpy arrays (:class:`Arrays`); a :class:`Block` owns
a contiguous range of rows of them: its minigrid environments, their fluent extractors and their batched
views. With ``workers=1`` the one block lives in the training process. With ``workers=N`` the rows are
split into N blocks: the first stays in the training process and the others run in forked worker processes
(:class:`RemoteBlock`) that write their rows straight into arrays in shared memory, so a batched step costs
one pipe message per worker and no copies. The training process steps its own block while the workers step
theirs, which is what uses a second core.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import multiprocessing as mp
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from rbp_babyai import observation
from rbp_babyai.mission import tokenize
from rbp_babyai.spatial import DIR_TO_VEC
from rbplatform.errors import RbpError
from rbplatform.fluents import FluentExtractor

GRID_CHANGING = (3, 4, 5)  # pickup, drop, toggle: the actions that change the cell in front
_NO_OBS = {"image": None, "direction": 0, "mission": ""}


def _skip_obs() -> dict[str, Any]:
    """Stands in for ``gen_obs`` inside minigrid's step and reset when the block builds the views."""
    return _NO_OBS


@dataclass
class Arrays:
    """The batch, one row per sub-environment: what the env reads its tensordicts from."""

    action: np.ndarray  # int64 [N]
    image: np.ndarray  # uint8 [N, S, S, 3]
    direction: np.ndarray  # int64 [N]
    mission: np.ndarray  # int64 [N, T]
    fluents: np.ndarray  # bool [N, k]
    reward: np.ndarray  # float32 [N, 1]
    terminated: np.ndarray  # bool [N, 1]
    truncated: np.ndarray  # bool [N, 1]

    @classmethod
    def allocate(cls, n: int, view: Sequence[int], tokens: int, atoms: int, shared: bool) -> Arrays:
        """Zeroed arrays; ``shared``: in shared memory that forked worker processes write into."""
        layout = {
            "action": ((n,), np.int64),
            "image": ((n, *view), np.uint8),
            "direction": ((n,), np.int64),
            "mission": ((n, tokens), np.int64),
            "fluents": ((n, atoms), np.bool_),
            "reward": ((n, 1), np.float32),
            "terminated": ((n, 1), np.bool_),
            "truncated": ((n, 1), np.bool_),
        }
        made = {}
        for name, (shape, dtype) in layout.items():
            if shared:
                size = max(int(np.prod(shape)) * np.dtype(dtype).itemsize, 1)
                buffer = mp.RawArray(ctypes.c_uint8, size)
                made[name] = np.frombuffer(buffer, dtype=dtype, count=int(np.prod(shape))).reshape(shape)
            else:
                made[name] = np.zeros(shape, dtype=dtype)
        return cls(**made)

    def rows(self, rows: slice) -> Arrays:
        """Views of ``rows`` of every array (writes go to the batch)."""
        return Arrays(**{f.name: getattr(self, f.name)[rows] for f in fields(self)})


class Block:
    """Sub-environments ``rows`` of the batch: steps and resets them and writes their rows of ``arrays``."""

    def __init__(
        self,
        make_env: Callable[[], Any],
        rows: slice,
        arrays: Arrays,
        fluents: Callable[[], FluentExtractor] | None,
        fast_obs: bool,
        quiet: bool,
    ):
        self.rows = rows
        self.out = arrays.rows(rows)
        count = rows.stop - rows.start
        self.envs = [make_env() for _ in range(count)]
        self.extractors = [fluents() for _ in range(count)] if fluents is not None else []
        self.missions = [""] * count
        self._quiet = quiet
        self._view = None
        if fast_obs and all(observation.supports(env) for env in self.envs):
            self._view = observation.BatchedView(self.envs)
            for env in self.envs:
                env.gen_obs = _skip_obs

    def step(self) -> None:
        """Step every sub-environment with its action in ``arrays.action``."""
        out, view, extractors = self.out, self._view, self.extractors
        for i, (env, action) in enumerate(zip(self.envs, out.action.tolist(), strict=True)):
            obs, r, term, trunc, _ = env.step(action)
            if view is None:
                out.image[i] = obs["image"]
            elif action in GRID_CHANGING:
                dx, dy = DIR_TO_VEC[env.agent_dir]
                view.update(i, int(env.agent_pos[0]) + dx, int(env.agent_pos[1]) + dy)
            out.direction[i] = env.agent_dir
            out.reward[i, 0] = r
            out.terminated[i, 0] = term
            out.truncated[i, 0] = trunc
            if extractors:
                out.fluents[i] = extractors[i].step(env, action)
        if view is not None:
            view.images(out.image)

    def reset(self, rows: Sequence[int], seeds: Sequence[int | None]) -> list[str]:
        """Reset the block's sub-environments ``rows`` (block-local indices); their new missions."""
        out = self.out
        quiet = contextlib.redirect_stdout(io.StringIO()) if self._quiet else contextlib.nullcontext()
        with quiet:  # minigrid prints every rejected level sample
            for i, seed in zip(rows, seeds, strict=True):
                env = self.envs[i]
                obs, _ = env.reset(seed=seed)
                if self._view is not None:
                    self._view.reset(i)
                else:  # PutNext…Carrying levels hand the agent its object after generating the observation
                    out.image[i] = (env.gen_obs() if env.carrying is not None else obs)["image"]
                out.direction[i] = env.agent_dir
                out.mission[i] = tokenize(env.mission, out.mission.shape[-1])
                self.missions[i] = env.mission
                if self.extractors:
                    out.fluents[i] = self.extractors[i].reset(env)
        if self._view is not None and len(rows):
            self._view.images(out.image, list(rows))
        out.reward[rows] = 0.0
        out.terminated[rows] = False
        out.truncated[rows] = False
        return [self.missions[i] for i in rows]


def _serve(build: Callable[[], Block], conn: Any) -> None:
    """A worker process: build the block here, then step and reset it on the parent's messages."""
    try:
        block = build()
        conn.send(("ok", None))
    except BaseException:  # the parent raises it with the traceback
        conn.send(("error", traceback.format_exc()))
        return
    while True:
        try:
            command, args = conn.recv()
        except (EOFError, KeyboardInterrupt):
            return
        if command == "close":
            return
        try:
            result = block.step() if command == "step" else block.reset(*args)
            conn.send(("ok", result))
        except BaseException:
            conn.send(("error", traceback.format_exc()))


class RemoteBlock:
    """A :class:`Block` in a forked worker process; ``send_*`` starts an operation, :meth:`wait` ends it."""

    def __init__(self, build: Callable[[], Block], rows: slice, name: str):
        self.rows = rows
        context = mp.get_context("fork")  # the worker inherits the shared arrays and the factories
        self._conn, child = context.Pipe()
        self._process = context.Process(target=_serve, args=(build, child), name=name, daemon=True)
        self._process.start()
        child.close()
        self.wait()

    def send_step(self) -> None:
        self._conn.send(("step", ()))

    def send_reset(self, rows: Sequence[int], seeds: Sequence[int | None]) -> None:
        self._conn.send(("reset", (list(rows), list(seeds))))

    def wait(self) -> Any:
        try:
            status, result = self._conn.recv()
        except EOFError:
            raise RbpError(
                f"environment worker {self._process.name} died (exit code {self._process.exitcode})"
            ) from None
        if status == "error":
            raise RbpError(f"environment worker {self._process.name} failed:\n{result}")
        return result

    def close(self) -> None:
        with contextlib.suppress(BrokenPipeError, OSError):
            self._conn.send(("close", ()))
        self._process.join(timeout=5)
        if self._process.is_alive():
            self._process.kill()
        self._conn.close()
