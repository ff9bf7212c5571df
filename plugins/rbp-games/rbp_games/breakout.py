"""Breakout as the restraining-bolt papers played it, batched in numpy.

The original geometry (gym-breakout-pygame 0.2.0, after RLgames): a window (60+20)·cols+20 px wide and
480 high; bricks 60×12 at x = 80·i + 20, y = 70 + 20·j (column i, row j from the top); a paddle 80×10 at
y = 460 moving 10 px; a ball of radius 10 starting at (W//2, 370) with speed (2, 5) px per tick. A tick moves
paddle, ball and bullet, bounces the ball off the window's top and sides, then off the paddle and off the
first brick (in column-major order) whose rectangle meets the ball's — rectangles of positions truncated to
integers, met when they overlap by at least a pixel — removing at most one brick for the ball and one for
the bullet. **One agent step repeats ticks until the agent's discretised observation changes** (or the game
ends), summing their rewards.

Features (``features=``): ``gym`` — paddle x, ball x (20 px cells), ball y (10 px), the ball's x and y
speed classes (the gym package's ``BreakoutNMultiDiscrete``); ``papers`` — ball x, ball y, ball direction
(10 classes), paddle x; ``difference`` — ball x minus paddle x (in 20 px cells) and the ball direction.
``bricks=true`` adds the brick matrix. Rewards default to the gym package's (brick +5, tick −0.01, ball
lost or time out −10); the papers' bolt runs use brick 0, tick 0, lost −1.

Episodes end (``terminated``) when the ball is lost, every brick is gone (``success``), or after
``max_idle_hits`` paddle hits without a brick (RLgames: 30; default off); ``truncated`` after ``horizon``
ticks (default 300·rows·cols, the gym package's) or ``max_steps`` agent steps (RLgames: 500·cols).

>>> env = make("breakout-3x3", num_envs=2, seed=0)
>>> td = env.reset()
>>> td["paddle_x"].tolist(), td["ball_x"].tolist(), td["ball_y"].tolist()
([6, 6], [6, 6], [37, 37])
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torchrl.data import Binary, Categorical, TensorSpec

from rbp_games.base import GameEnv, StepOutcome, check_options, need, number, whole
from rbplatform.errors import RbpError
from rbplatform.fluents import FluentExtractor

FEATURES = ("gym", "papers", "difference")
NOP, LEFT, RIGHT, FIRE = 0, 1, 2, 3
ID_RE = re.compile(r"breakout-(\d+)x(\d+)")


@dataclass(frozen=True)
class Geometry:
    """The original's sizes, in pixels."""

    rows: int = 3
    cols: int = 3
    paddle_width: int = 80
    paddle_height: int = 10
    paddle_speed: int = 10
    brick_width: int = 60
    brick_height: int = 12
    brick_gap: int = 20
    ball_radius: int = 10
    cell_x: int = 20  # the discretisation of x positions
    cell_y: int = 10  # ... and of the ball's y
    height: int = 480

    @property
    def width(self) -> int:
        return (self.brick_width + self.brick_gap) * self.cols + self.brick_gap

    @property
    def paddle_y(self) -> int:
        return self.height - 20

    @property
    def x_cells(self) -> int:
        return self.width // self.cell_x + 1

    @property
    def y_cells(self) -> int:
        return self.height // self.cell_y + 1


def speed_x_class(vx: np.ndarray) -> np.ndarray:
    """The gym package's 5 classes of the ball's x speed: < −2.5, [−2.5, 0), 0, (0, 2.5), ≥ 2.5."""
    # the sum of the comparisons is the class (cheaper than np.select on small batches)
    return (vx >= -2.5).astype(np.int64) + (vx >= 0) + (vx > 0) + (vx >= 2.5)


def direction(vx: np.ndarray, vy: np.ndarray) -> np.ndarray:
    """RLgames' 10 ball directions: +5 when going down; +1 quick left, +2 left, +3 quick right, +4 right."""
    band = (vx >= -2.5).astype(np.int64) + (vx >= 0) + (vx > 0) + (vx > 2.5)  # 0 .. 4 from left to right
    return _SIDE[band] + 5 * (vy > 0)


_SIDE = np.array([1, 2, 0, 4, 3], dtype=np.int64)  # direction's side code of each band


def overlap(ax, ay, aw, ah, bx, by, bw, bh) -> np.ndarray:
    """Integer rectangles that overlap by at least one pixel (pygame's ``Rect.colliderect``)."""
    return (ax < bx + bw) & (ay < by + bh) & (ax + aw > bx) & (ay + ah > by)


class BreakoutCore:
    """``num_envs`` Breakout games in numpy arrays (positions and speeds float64, as the original's)."""

    def __init__(
        self,
        geometry: Geometry,
        num_envs: int,
        *,
        fire: bool = False,
        features: str = "gym",
        bricks_observed: bool = False,
        brick_reward: float = 5.0,
        step_reward: float = -0.01,
        game_over_reward: float = -10.0,
        horizon: int | None = None,
        max_idle_hits: int | None = None,
    ):
        self.g, self.num_envs, self.fire, self.features = geometry, num_envs, fire, features
        self.bricks_observed = bricks_observed
        self.brick_reward, self.step_reward = brick_reward, step_reward
        self.game_over_reward = game_over_reward
        self.horizon = 300 * geometry.rows * geometry.cols if horizon is None else horizon
        self.max_idle_hits = max_idle_hits
        self.num_actions = 4 if fire else 3
        g, n = geometry, num_envs
        cols, rows = np.meshgrid(np.arange(g.cols), np.arange(g.rows), indexing="ij")  # [C, R], column-major
        self.brick_x = ((g.brick_width + g.brick_gap) * cols + g.brick_gap).reshape(-1)
        self.brick_y = (70 + (g.brick_height + 8) * rows).reshape(-1)
        zeros = np.zeros(n, dtype=np.float64)
        self.ball_x, self.ball_y, self.vx, self.vy = zeros.copy(), zeros.copy(), zeros.copy(), zeros.copy()
        self.paddle_x, self.bullet_x, self.bullet_y, self.bullet_v = (zeros.copy() for _ in range(4))
        self.bricks = np.ones((n, g.cols * g.rows), dtype=bool)  # column-major, the original's order
        self.ticks = np.zeros(n, dtype=np.int64)
        self.idle_hits = np.zeros(n, dtype=np.int64)
        self.reset(np.ones(n, dtype=bool))

    def seed(self, seed: int) -> None:
        """Breakout is deterministic: nothing to seed."""

    def reset(self, rows: np.ndarray) -> None:
        g = self.g
        self.ball_x[rows], self.ball_y[rows] = g.width // 2, g.height - 100 - g.ball_radius
        self.vx[rows], self.vy[rows] = 2.0, 5.0
        self.paddle_x[rows] = g.width // 2
        self.bullet_x[rows] = self.bullet_y[rows] = self.bullet_v[rows] = 0.0
        self.bricks[rows] = True
        self.ticks[rows] = 0
        self.idle_hits[rows] = 0

    # -- the agent's view ----------------------------------------------------------------------------
    def features_of(self, idx: np.ndarray | slice) -> np.ndarray:
        """The discretised features of rows ``idx`` ``[n, f]``: what one agent step waits to see change."""
        g = self.g
        px = self.paddle_x[idx] // g.cell_x
        bx = self.ball_x[idx] // g.cell_x
        if self.features == "gym":
            by = self.ball_y[idx] // g.cell_y
            cols = (px, bx, by, speed_x_class(self.vx[idx]), (self.vy[idx] > 0))
        elif self.features == "papers":
            by = self.ball_y[idx] // g.cell_y
            cols = (bx, by, direction(self.vx[idx], self.vy[idx]), px)
        else:
            cols = (bx - px + g.x_cells - 1, direction(self.vx[idx], self.vy[idx]))
        return np.stack([np.asarray(c, dtype=np.int64) for c in cols], axis=-1)

    def feature_sizes(self) -> dict[str, int]:
        g = self.g
        if self.features == "gym":
            return {
                "paddle_x": g.x_cells,
                "ball_x": g.x_cells,
                "ball_y": g.y_cells,
                "ball_speed_x": 5,
                "ball_speed_y": 2,
            }
        if self.features == "papers":
            return {"ball_x": g.x_cells, "ball_y": g.y_cells, "ball_dir": 10, "paddle_x": g.x_cells}
        return {"ball_minus_paddle": 2 * g.x_cells - 1, "ball_dir": 10}

    def observe(self) -> dict[str, np.ndarray]:
        features = self.features_of(slice(None))
        out = {key: features[:, i] for i, key in enumerate(self.feature_sizes())}
        if self.bricks_observed:
            out["bricks"] = self.bricks.reshape(self.num_envs, self.g.cols, self.g.rows).copy()
        return out

    def observation_specs(self, batch: torch.Size, device: torch.device) -> dict[str, TensorSpec]:
        specs: dict[str, TensorSpec] = {
            key: Categorical(n, shape=batch, dtype=torch.int64, device=device)
            for key, n in self.feature_sizes().items()
        }
        if self.bricks_observed:
            shape = (*batch, self.g.cols, self.g.rows)
            specs["bricks"] = Binary(n=self.g.rows, shape=shape, dtype=torch.bool, device=device)
        return specs

    def row(self, i: int) -> BreakoutRow:
        return BreakoutRow(self, i)

    # -- the game ------------------------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> StepOutcome:
        n = self.num_envs
        reward = np.zeros(n, dtype=np.float64)
        lost, timeout, idle = (np.zeros(n, dtype=bool) for _ in range(3))
        active = np.arange(n)
        before = self.features_of(active)
        while active.size:
            r, lo, to, idl = self._tick(active, actions[active])
            reward[active] += r
            lost[active], timeout[active], idle[active] = lo, to, idl
            finished = lo | to | idl | ~self.bricks[active].any(axis=1)
            changed = (self.features_of(active) != before).any(axis=1)
            keep = ~(finished | changed)
            active, before = active[keep], before[keep]
        cleared = ~self.bricks.any(axis=1)
        terminated = lost | cleared | idle
        return StepOutcome(reward, terminated, cleared & ~lost, truncated=timeout & ~terminated)

    def _tick(
        self, idx: np.ndarray, command: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One physics tick of rows ``idx``: (reward, ball lost, time out, too many idle hits)."""
        g, radius = self.g, self.g.ball_radius
        self.ticks[idx] += 1
        px = self.paddle_x[idx] - g.paddle_speed * (command == LEFT) + g.paddle_speed * (command == RIGHT)
        px = np.maximum(px, 0)
        px = np.where(px > g.width - g.paddle_width, g.width - g.paddle_width, px)
        bx, by = self.ball_x[idx] + self.vx[idx], self.ball_y[idx] + self.vy[idx]
        vx, vy = self.vx[idx].copy(), self.vy[idx].copy()
        sv = self.bullet_v[idx].copy()
        sx, sy = self.bullet_x[idx].copy(), self.bullet_y[idx] + sv
        gone = sy < 5
        sx[gone], sy[gone], sv[gone] = 0.0, 0.0, 0.0
        # the rectangles of this tick, before any bounce moves the ball
        ball_l, ball_t = np.trunc(bx - radius), np.trunc(by - radius)
        shot_l, shot_t = np.trunc(sx), np.trunc(sy)
        paddle_l = np.trunc(px)
        # the window's top and sides
        top = by < radius
        by[top], vy[top] = radius, -vy[top]
        left = bx < radius
        bx[left], vx[left] = radius, -vx[left]
        right = bx > g.width - radius
        bx[right], vx[right] = g.width - radius, -vx[right]
        # the paddle
        hit = overlap(
            ball_l, ball_t, 2 * radius, 2 * radius, paddle_l, g.paddle_y, g.paddle_width, g.paddle_height
        )
        centre = hit & (np.abs(bx - (px + g.paddle_width / 2)) < 20) & (vx != 0)
        vx[centre] = 2 * np.abs(vx[centre]) / vx[centre]
        vx[hit & (np.abs(bx - px) < 20)] = -5
        vx[hit & (np.abs(bx - (px + g.paddle_width)) < 20)] = 5
        vy[hit] = -np.abs(vy[hit])
        # the first brick the ball meets
        bricks = self.bricks[idx]
        meets = bricks & overlap(
            ball_l[:, None], ball_t[:, None], 2 * radius, 2 * radius,
            self.brick_x, self.brick_y, g.brick_width, g.brick_height,
        )  # fmt: skip
        by_ball = meets.any(axis=1)
        rows = np.flatnonzero(by_ball)
        bricks[rows, meets[rows].argmax(axis=1)] = False
        vy[by_ball] = -vy[by_ball]
        # fire: a bullet leaves the paddle's middle; the bullet's rectangle is the one before it
        if self.fire:
            shoot = (command == FIRE) & ~(sv < 0)
            sx[shoot], sy[shoot], sv[shoot] = px[shoot] + g.paddle_width / 2, g.paddle_y, -10.0
        gone = sy < 5
        sx[gone], sy[gone], sv[gone] = 0.0, 0.0, 0.0
        shot = bricks & overlap(shot_l[:, None], shot_t[:, None], 5, 5, self.brick_x, self.brick_y,
                                g.brick_width, g.brick_height)  # fmt: skip
        by_shot = shot.any(axis=1)
        rows = np.flatnonzero(by_shot)
        bricks[rows, shot[rows].argmax(axis=1)] = False
        sx[by_shot], sy[by_shot], sv[by_shot] = 0.0, 0.0, 0.0
        # rewards in the original's order of additions
        reward = 0.0 + np.where(by_ball, self.brick_reward, 0.0)
        reward = reward + np.where(by_shot, self.brick_reward, 0.0)
        reward = reward + self.step_reward
        lost = by > g.height - radius
        reward = reward + np.where(lost, self.game_over_reward, 0.0)
        timeout = self.ticks[idx] > self.horizon
        reward = reward + np.where(timeout, self.game_over_reward, 0.0)
        idle_hits = np.where(by_ball | by_shot, 0, self.idle_hits[idx] + hit)
        idle = np.zeros_like(lost) if self.max_idle_hits is None else idle_hits >= self.max_idle_hits
        # write the rows back
        self.paddle_x[idx], self.ball_x[idx], self.ball_y[idx] = px, bx, by
        self.vx[idx], self.vy[idx] = vx, vy
        self.bullet_x[idx], self.bullet_y[idx], self.bullet_v[idx] = sx, sy, sv
        self.bricks[idx], self.idle_hits[idx] = bricks, idle_hits
        return reward, lost, timeout, idle


class BreakoutRow:
    """Row ``i`` of a :class:`BreakoutCore`, as a fluent extractor reads it."""

    __slots__ = ("core", "i")

    def __init__(self, core: BreakoutCore, i: int):
        self.core, self.i = core, i

    @property
    def bricks(self) -> np.ndarray:
        """bool ``[cols, rows]``: the bricks still standing (row 0 is the top one)."""
        g = self.core.g
        return self.core.bricks[self.i].reshape(g.cols, g.rows)


OPTIONS = {
    "fire": False,
    "features": "gym",
    "bricks": False,
    "brick_reward": 5.0,
    "step_reward": -0.01,
    "game_over_reward": -10.0,
    "horizon": None,
    "max_steps": None,
    "max_idle_hits": None,
}


def make(
    env_id: str = "breakout-3x3",
    *,
    num_envs: int = 1,
    seed: int | None = None,
    fluents: Callable[[], FluentExtractor] | None = None,
    device: str | torch.device = "cpu",
    **options: Any,
) -> GameEnv:
    """``breakout-<rows>x<cols>`` (3 to 8 columns, 1 to 8 rows); options as in the module's docstring."""
    check_options("breakout", options, OPTIONS)
    match = ID_RE.fullmatch(env_id)
    if match is None:
        raise RbpError(f"unknown Breakout id {env_id!r}: expected breakout-<rows>x<cols>, e.g. breakout-3x3")
    rows, cols = int(match[1]), int(match[2])
    need(3 <= cols <= 8 and 1 <= rows <= 8, f"{env_id}: Breakout has 3 to 8 columns and 1 to 8 rows")
    o = {**OPTIONS, **options}
    need(o["features"] in FEATURES, f"features must be one of {', '.join(FEATURES)}, got {o['features']!r}")
    for key in ("fire", "bricks"):
        need(isinstance(o[key], bool), f"{key} must be true or false, got {o[key]!r}")
    horizon = None if o["horizon"] is None else whole("horizon", o["horizon"], 1)
    idle = None if o["max_idle_hits"] is None else whole("max_idle_hits", o["max_idle_hits"], 1)
    max_steps = 2**62 if o["max_steps"] is None else whole("max_steps", o["max_steps"], 1)
    core = BreakoutCore(
        Geometry(rows=rows, cols=cols),
        whole("num_envs", num_envs, 1),
        fire=o["fire"],
        features=o["features"],
        bricks_observed=o["bricks"],
        brick_reward=number("brick_reward", o["brick_reward"]),
        step_reward=number("step_reward", o["step_reward"]),
        game_over_reward=number("game_over_reward", o["game_over_reward"]),
        horizon=horizon,
        max_idle_hits=idle,
    )
    env = GameEnv(core, max_steps=max_steps, fluents=fluents, device=device)
    if seed is not None:
        env.set_seed(seed)
    return env
