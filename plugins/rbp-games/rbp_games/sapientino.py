"""Sapientino, the restraining-bolt papers' grid of coloured cells, batched in numpy.

A grid of ``rows`` × ``columns`` cells (default 5 × 7, x to the right, y up); 7 colours × 3 tokens at the
places of gym-sapientino 0.2.0's map, the other cells blank; the robot starts at (1, 2) facing up. Actions,
numbered as the gym package's: omnidirectional ``left, up, right, down, bip, nop``, or differential drive
(``sapientino-differential``) ``turn left, forward, turn right, backward, bip, nop``. A move off the grid
stays on its edge and costs ``reward_outside_grid`` (per axis); a bip on a cell already bipped this episode
costs ``reward_duplicate_beep``; every step costs ``reward_per_step`` (the gym package's −1, −1, −0.01).
RLgames' rule that a bip on a blank cell ends the episode is ``end_on_blank_bip=true`` (with
``reward_blank_bip``). The game has no goal of its own (``success`` stays false): the bolts give it one.
Episodes are truncated after ``max_steps`` (the gym package registers 100; RLgames: rows·columns·10).

Observations: ``x``, ``y``, ``theta`` (differential drive: 0 right, 1 up, 2 left, 3 down), ``beep`` (the
last action was a bip) and, with ``color_sensor`` (default), ``color`` (0 blank, then the colours in
:data:`COLOURS` order) — the gym package's dict space.

>>> env = make("sapientino", num_envs=2, seed=0)
>>> td = env.reset()
>>> td["x"].tolist(), td["y"].tolist(), td["color"].tolist()
([1, 1], [2, 2], [0, 0])
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from torchrl.data import Categorical, TensorSpec

from rbp_games.base import GameEnv, StepOutcome, check_options, need, number, whole
from rbplatform.errors import RbpError
from rbplatform.fluents import FluentExtractor

COLOURS = ("red", "green", "blue", "pink", "brown", "gray", "purple")
#: gym-sapientino 0.2.0's tokens: (colour, x, y)
TOKENS = (
    ("red", 0, 0), ("red", 1, 1), ("red", 6, 3),
    ("green", 4, 0), ("green", 5, 2), ("green", 5, 4),
    ("blue", 1, 3), ("blue", 2, 4), ("blue", 6, 0),
    ("pink", 2, 1), ("pink", 2, 3), ("pink", 4, 2),
    ("brown", 3, 0), ("brown", 3, 4), ("brown", 6, 1),
    ("gray", 0, 2), ("gray", 3, 1), ("gray", 4, 3),
    ("purple", 0, 4), ("purple", 1, 0), ("purple", 5, 1),
)  # fmt: skip
IDS = {"sapientino": False, "sapientino-omni": False, "sapientino-differential": True}
BIP, NOP = 4, 5
#: the differential drive's headings (theta 0..3) as unit steps
HEADING_DX = np.array([1, 0, -1, 0])
HEADING_DY = np.array([0, 1, 0, -1])


class SapientinoCore:
    """``num_envs`` Sapientino games: the robot's pose, each cell's bip count, the last action."""

    num_actions = 6

    def __init__(
        self,
        num_envs: int,
        *,
        differential: bool = False,
        rows: int = 5,
        columns: int = 7,
        start: tuple[int, int] = (1, 2),
        color_sensor: bool = True,
        reward_outside_grid: float = -1.0,
        reward_duplicate_beep: float = -1.0,
        reward_per_step: float = -0.01,
        reward_blank_bip: float = 0.0,
        end_on_blank_bip: bool = False,
    ):
        self.num_envs, self.differential, self.rows, self.columns = num_envs, differential, rows, columns
        self.start, self.color_sensor = start, color_sensor
        self.reward_outside_grid, self.reward_duplicate_beep = reward_outside_grid, reward_duplicate_beep
        self.reward_per_step, self.reward_blank_bip = reward_per_step, reward_blank_bip
        self.end_on_blank_bip = end_on_blank_bip
        self.colour_map = np.zeros((columns, rows), dtype=np.int64)  # 0 blank, 1.. the colours
        for colour, x, y in TOKENS:
            if x < columns and y < rows:
                self.colour_map[x, y] = COLOURS.index(colour) + 1
        n = num_envs
        self.x, self.y, self.theta = (np.zeros(n, dtype=np.int64) for _ in range(3))
        self.bips = np.zeros((n, columns, rows), dtype=np.int64)
        self.beeped = np.zeros(n, dtype=bool)  # the last action was a bip
        self.repeat = np.zeros(n, dtype=bool)  # ... on a cell bipped before in this episode
        self.reset(np.ones(n, dtype=bool))

    def seed(self, seed: int) -> None:
        """Sapientino is deterministic: nothing to seed."""

    def reset(self, rows: np.ndarray) -> None:
        self.x[rows], self.y[rows], self.theta[rows] = self.start[0], self.start[1], 1
        self.bips[rows] = 0
        self.beeped[rows] = self.repeat[rows] = False

    @property
    def colour(self) -> np.ndarray:
        """int64 ``[B]``: the colour under each robot (0 blank)."""
        return self.colour_map[self.x, self.y]

    def step(self, actions: np.ndarray) -> StepOutcome:
        n = self.num_envs
        x, y = self.x.copy(), self.y.copy()
        if self.differential:
            forward = (actions == 1).astype(np.int64) - (actions == 3)
            x += HEADING_DX[self.theta] * forward
            y += HEADING_DY[self.theta] * forward
            self.theta = (self.theta + (actions == 0) - (actions == 2)) % 4
        else:
            x += (actions == 2).astype(np.int64) - (actions == 0)
            y += (actions == 1).astype(np.int64) - (actions == 3)
        outside_x = (x < 0) | (x >= self.columns)
        outside_y = (y < 0) | (y >= self.rows)
        self.x, self.y = np.clip(x, 0, self.columns - 1), np.clip(y, 0, self.rows - 1)
        border = 0.0 + np.where(outside_x, self.reward_outside_grid, 0.0)
        border = border + np.where(outside_y, self.reward_outside_grid, 0.0)
        bip = actions == BIP
        rows = np.arange(n)
        before = self.bips[rows, self.x, self.y]
        self.bips[rows, self.x, self.y] = before + bip
        self.beeped, self.repeat = bip, bip & (before >= 1)
        blank_bip = bip & (self.colour == 0)
        beep = 0.0 + np.where(self.repeat, self.reward_duplicate_beep, 0.0)
        beep = beep + np.where(blank_bip, self.reward_blank_bip, 0.0)
        reward = 0.0 + border + beep + self.reward_per_step
        terminated = blank_bip if self.end_on_blank_bip else np.zeros(n, dtype=bool)
        return StepOutcome(reward, terminated, np.zeros(n, dtype=bool))

    def observe(self) -> dict[str, np.ndarray]:
        out = {"x": self.x, "y": self.y}
        if self.differential:
            out["theta"] = self.theta
        out["beep"] = self.beeped.astype(np.int64)
        if self.color_sensor:
            out["color"] = self.colour
        return out

    def observation_specs(self, batch: torch.Size, device: torch.device) -> dict[str, TensorSpec]:
        sizes = {"x": self.columns, "y": self.rows}
        if self.differential:
            sizes["theta"] = 4
        sizes["beep"] = 2
        if self.color_sensor:
            sizes["color"] = len(COLOURS) + 1
        return {k: Categorical(v, shape=batch, dtype=torch.int64, device=device) for k, v in sizes.items()}

    def row(self, i: int) -> SapientinoRow:
        return SapientinoRow(self, i)


class SapientinoRow:
    """Row ``i`` of a :class:`SapientinoCore`, as a fluent extractor reads it."""

    __slots__ = ("core", "i")

    def __init__(self, core: SapientinoCore, i: int):
        self.core, self.i = core, i

    @property
    def colour(self) -> str | None:
        """The colour of the cell under the robot, None on a blank one."""
        c = self.core
        code = int(c.colour_map[c.x[self.i], c.y[self.i]])
        return COLOURS[code - 1] if code else None

    @property
    def bip(self) -> bool:
        return bool(self.core.beeped[self.i])

    @property
    def repeat_bip(self) -> bool:
        return bool(self.core.repeat[self.i])

    @property
    def colours_present(self) -> frozenset[str]:
        return frozenset(COLOURS[c - 1] for c in np.unique(self.core.colour_map) if c)


OPTIONS = {
    "rows": 5,
    "columns": 7,
    "start": (1, 2),
    "color_sensor": True,
    "reward_outside_grid": -1.0,
    "reward_duplicate_beep": -1.0,
    "reward_per_step": -0.01,
    "reward_blank_bip": 0.0,
    "end_on_blank_bip": False,
    "max_steps": 100,
}


def make(
    env_id: str = "sapientino",
    *,
    num_envs: int = 1,
    seed: int | None = None,
    fluents: Callable[[], FluentExtractor] | None = None,
    device: str | torch.device = "cpu",
    **options: Any,
) -> GameEnv:
    """``sapientino`` (omnidirectional, also ``sapientino-omni``) or ``sapientino-differential``."""
    check_options("sapientino", options, OPTIONS)
    if env_id not in IDS:
        raise RbpError(f"unknown Sapientino id {env_id!r} (known: {', '.join(IDS)})")
    o = {**OPTIONS, **options}
    rows, columns = whole("rows", o["rows"], 1), whole("columns", o["columns"], 1)
    start = tuple(o["start"]) if isinstance(o["start"], list | tuple) else ()
    need(
        len(start) == 2 and all(isinstance(v, int) for v in start)
        and 0 <= start[0] < columns and 0 <= start[1] < rows,
        f"start must be [x, y] inside the {columns}x{rows} grid, got {o['start']!r}",
    )  # fmt: skip
    for key in ("color_sensor", "end_on_blank_bip"):
        need(isinstance(o[key], bool), f"{key} must be true or false, got {o[key]!r}")
    rewards = {k: number(k, o[k]) for k in OPTIONS if k.startswith("reward_")}
    core = SapientinoCore(
        whole("num_envs", num_envs, 1),
        differential=IDS[env_id],
        rows=rows,
        columns=columns,
        start=(int(start[0]), int(start[1])),
        color_sensor=o["color_sensor"],
        end_on_blank_bip=o["end_on_blank_bip"],
        **rewards,
    )
    env = GameEnv(core, max_steps=whole("max_steps", o["max_steps"], 1), fluents=fluents, device=device)
    if seed is not None:
        env.set_seed(seed)
    return env
