"""Minigrid's partial view (``MiniGridEnv.gen_obs``'s ``image``) for a whole batch at once, with numpy.

minigrid builds each agent's 7×7 view cell by cell in Python (slice, rotate, occlusion, encode), which costs
most of a step. Here every sub-environment keeps its grid encoded once (``[W+2S, H+2S, 3]``, padded with
walls as minigrid's slice pads), the cells a ``pickup``/``drop``/``toggle`` changes are re-encoded, and the
views of the whole batch are gathered with one fancy index. Occlusion follows ``Grid.process_vis`` row by row
from the agent outward; one row's outcome depends only on which of its cells are visible on entry and which
are transparent, so it is read from a table of ``2**(2S)`` entries. The result equals minigrid's image bit for
bit (the tests compare them on every level family).

Only levels whose grid changes through the agent's actions alone use it: those that keep minigrid's ``step``,
``gen_obs`` and ``gen_obs_grid`` (every BabyAI level and most MiniGrid ones); others keep minigrid's own view.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
from minigrid.core.constants import COLOR_TO_IDX, OBJECT_TO_IDX
from minigrid.envs.babyai.core.roomgrid_level import RoomGridLevel
from minigrid.minigrid_env import MiniGridEnv

WALL = (OBJECT_TO_IDX["wall"], COLOR_TO_IDX["grey"], 0)
EMPTY = (OBJECT_TO_IDX["empty"], 0, 0)
_WALL_IDX, _DOOR_IDX = OBJECT_TO_IDX["wall"], OBJECT_TO_IDX["door"]


def supports(env: Any) -> bool:
    """Whether ``env``'s grid changes only by the agent's actions and its view is minigrid's standard one."""
    cls = type(env)
    return (
        isinstance(env, MiniGridEnv)
        and cls.step in (MiniGridEnv.step, RoomGridLevel.step)
        and cls.gen_obs is MiniGridEnv.gen_obs
        and cls.gen_obs_grid is MiniGridEnv.gen_obs_grid
        and not env.see_through_walls
        and env.agent_view_size % 2 == 1
    )


@cache
def _view_offsets(size: int) -> np.ndarray:
    """``[4, 2, S, S]``: for each direction, the grid offset from the agent of each view cell (x, y)."""
    h = size // 2
    corner = {0: (0, -h), 1: (-h, 0), 2: (-size + 1, -h), 3: (-h, -size + 1)}  # MiniGridEnv.get_view_exts
    out = np.zeros((4, 2, size, size), dtype=np.int64)
    for d in range(4):
        sx, sy = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")  # slice coords, [x, y]
        for _ in range(d + 1):  # Grid.rotate_left: new[j, S-1-i] = old[i, j]
            nx, ny = np.empty_like(sx), np.empty_like(sy)
            nx[:, ::-1] = sx.T
            ny[:, ::-1] = sy.T
            sx, sy = nx, ny
        out[d, 0] = sx + corner[d][0]
        out[d, 1] = sy + corner[d][1]
    return out


@cache
def _row_table(size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid.process_vis for one row: key = visible-on-entry bits | transparent bits << S.

    Returns (visible bits after the row, bits the row makes visible in the next row, bits -> bool[S]).
    """
    keys = np.arange(1 << (2 * size), dtype=np.int64)
    mask = [(keys >> i) & 1 == 1 for i in range(size)]
    clear = [(keys >> (size + i)) & 1 == 1 for i in range(size)]
    up = [np.zeros_like(keys, dtype=bool) for _ in range(size)]
    for i in range(size - 1):  # left to right
        go = mask[i] & clear[i]
        mask[i + 1] = mask[i + 1] | go
        up[i + 1] |= go
        up[i] |= go
    for i in reversed(range(1, size)):  # right to left
        go = mask[i] & clear[i]
        mask[i - 1] = mask[i - 1] | go
        up[i - 1] |= go
        up[i] |= go
    weights = 1 << np.arange(size)
    visible = (np.stack(mask, 1) * weights).sum(1)
    upward = (np.stack(up, 1) * weights).sum(1)
    bits = ((np.arange(1 << size)[:, None] >> np.arange(size)) & 1).astype(bool)
    return visible, upward, bits


class BatchedView:
    """The partial views of ``envs`` (all of one grid size after each reset), as ``uint8 [N, S, S, 3]``."""

    def __init__(self, envs: list[Any]):
        self.envs = envs
        self.size = envs[0].agent_view_size
        self._grids: np.ndarray | None = None
        self._offsets = _view_offsets(self.size)
        self._visible, self._upward, self._bits = _row_table(self.size)
        self._weights = 1 << np.arange(self.size)
        self._rows = np.arange(len(envs))[:, None, None]

    def reset(self, i: int) -> None:
        """Encode sub-environment ``i``'s whole grid (after its reset)."""
        env, s = self.envs[i], self.size
        grid = env.grid
        shape = (len(self.envs), grid.width + 2 * s, grid.height + 2 * s, 3)
        if self._grids is None or self._grids.shape != shape:
            if self._grids is not None and i != 0:
                raise ValueError("sub-environments with different grid sizes")
            self._grids = np.empty(shape, dtype=np.uint8)
            self._grids[:] = WALL
        target = self._grids[i]
        target[:] = WALL
        target[s : s + grid.width, s : s + grid.height] = grid.encode()

    def update(self, i: int, x: int, y: int) -> None:
        """Re-encode cell ``(x, y)`` of sub-environment ``i`` (after an action changed it)."""
        cell = self.envs[i].grid.get(x, y)
        self._grids[i, x + self.size, y + self.size] = EMPTY if cell is None else cell.encode()

    def images(self, out: np.ndarray, rows: list[int] | None = None) -> np.ndarray:
        """Write the views of sub-environments ``rows`` (all by default) into ``out`` (``[N, S, S, 3]``)."""
        s, h = self.size, self.size // 2
        if rows is None:
            envs, index, target = self.envs, self._rows, out
        else:
            envs = [self.envs[i] for i in rows]
            index = np.asarray(rows, dtype=np.int64)[:, None, None]
            target = np.empty((len(rows), *out.shape[1:]), dtype=out.dtype)
        pos = np.array([env.agent_pos for env in envs], dtype=np.int64) + s
        dirs = np.array([env.agent_dir for env in envs], dtype=np.int64)
        off = self._offsets[dirs]  # [N, 2, S, S]
        view = self._grids[index, pos[:, 0, None, None] + off[:, 0], pos[:, 1, None, None] + off[:, 1]]
        kind = view[..., 0]
        clear = ~((kind == _WALL_IDX) | ((kind == _DOOR_IDX) & (view[..., 2] != 0)))  # see_behind
        clear_bits = (clear * self._weights[None, :, None]).sum(1)  # [N, S rows]
        visible = np.empty((len(envs), s), dtype=np.int64)
        entering = np.full(len(envs), 1 << h, dtype=np.int64)  # the agent's own cell
        for j in reversed(range(s)):
            key = entering | (clear_bits[:, j] << s)
            visible[:, j] = self._visible[key]
            entering = self._upward[key]
        mask = self._bits[visible].transpose(0, 2, 1)  # [N, x, y]
        np.multiply(view, mask[..., None], out=target)
        for n, env in enumerate(envs):
            held = env.carrying
            target[n, h, s - 1] = EMPTY if held is None else held.encode()
        if rows is not None:
            out[rows] = target
        return out
