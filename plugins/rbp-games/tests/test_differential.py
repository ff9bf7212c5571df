"""Step by step against the published implementations (gym-breakout-pygame 0.2.0, gym-sapientino 0.2.0).

Each test plays the same actions in a batch of our env and in one original per row, and asserts equal
observations, rewards (as float32, the reward spec's dtype), episode ends and brick matrices at every step,
over several episodes (our rows auto-reset as the collector does; the originals are reset by hand).
Deliberate differences, none of which these tests meet: an original ends an episode with ``done`` only,
which we split into ``terminated`` (ball lost, bricks gone) and ``truncated`` (Breakout's tick horizon,
Sapientino's 100-step time limit of its gym registration); the originals' observation is a tuple of
dicts (Sapientino) or one array (Breakout), ours one key per feature.

The originals are test-only dependencies installed by ``make setup`` (``tests/originals.txt``); without
them these tests are skipped. pygame runs headless.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
import torch

from rbplatform import plugins
from rbplatform.testing import rollout  # noqa: F401  (the contract's rollouts auto-reset the same way)

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")


def _import_breakout() -> Any:
    pytest.importorskip("gym_breakout_pygame", reason="the original Breakout: see tests/originals.txt")
    aliased = not hasattr(np, "int")
    if aliased:  # the original's annotations name np.int, removed in numpy 1.24
        np.int = int  # type: ignore[attr-defined]
    try:
        from gym_breakout_pygame.breakout_env import BreakoutConfiguration
        from gym_breakout_pygame.wrappers.normal_space import BreakoutNMultiDiscrete
    finally:
        if aliased:
            del np.int  # type: ignore[attr-defined]
    return BreakoutConfiguration, BreakoutNMultiDiscrete


def _steps(env: Any, actions: Any) -> Iterator[Any]:
    """Reset, then the transitions of ``actions(td)`` with auto-reset, forever."""
    root = env.reset()
    while True:
        root.set("action", actions(root))
        transition, root = env.step_and_maybe_reset(root)
        yield transition


def _tracking(num_envs: int, fire: bool, seed: int):
    """Rows that follow the ball more or less often (long and short episodes), else act at random."""
    rng = np.random.default_rng(seed)
    randomness = np.linspace(0.2, 1.0, num_envs)

    def act(td: Any) -> torch.Tensor:
        paddle_centre = td["paddle_x"].numpy() + 2
        ball = td["ball_x"].numpy()
        follow = np.where(ball < paddle_centre, 1, np.where(ball > paddle_centre, 2, 0))
        random = rng.integers(0, 4 if fire else 3, size=num_envs)
        return torch.from_numpy(np.where(rng.random(num_envs) < randomness, random, follow).astype(np.int64))

    return act


@pytest.mark.parametrize(
    ("rows", "cols", "fire", "steps"),
    [(3, 3, False, 700), (4, 4, False, 900), (2, 5, True, 500)],
    ids=["3x3", "4x4", "2x5-fire"],
)
def test_breakout_matches_the_original(rows: int, cols: int, fire: bool, steps: int) -> None:
    configuration, original = _import_breakout()
    n = 4
    ours = plugins.load("envs", "breakout")(f"breakout-{rows}x{cols}", num_envs=n, seed=0, fire=fire)
    theirs = [original(configuration(brick_rows=rows, brick_cols=cols, fire_enabled=fire)) for _ in range(n)]
    first = [o.reset() for o in theirs]
    root = ours.reset()
    features = ("paddle_x", "ball_x", "ball_y", "ball_speed_x", "ball_speed_y")
    assert np.stack([root[k].numpy() for k in features], 1).tolist() == [list(map(int, o)) for o in first]
    act, episodes, bricks_broken = _tracking(n, fire, seed=rows * 10 + cols), 0, 0
    for t in range(steps):
        action = act(root)
        root.set("action", action)
        transition, root = ours.step_and_maybe_reset(root)
        nxt = transition["next"]
        for i, game in enumerate(theirs):
            obs, reward, done, _ = game.step(int(action[i]))
            where = f"step {t + 1}, row {i}"
            assert [int(nxt[k][i]) for k in features] == list(map(int, obs)), where
            assert nxt["reward"][i, 0].item() == np.float32(reward), where
            assert bool(nxt["done"][i, 0]) == done, where
            remaining = game.state.brick_grid.bricksgrid.astype(bool)
            assert bool(nxt["success"][i, 0]) == (not remaining.any()), where
            ours_bricks = ours.core.bricks[i].reshape(cols, rows)
            if not done:
                assert (ours_bricks == remaining).all(), where
            bricks_broken += reward > 1
            if done:
                episodes += 1
                game.reset()
    assert episodes >= 2 and bricks_broken >= 5  # the comparison saw episode ends and broken bricks


@pytest.mark.parametrize("differential", [False, True], ids=["omni", "differential"])
def test_sapientino_matches_the_original(differential: bool) -> None:
    pytest.importorskip("gym_sapientino", reason="the original Sapientino: see tests/originals.txt")
    import gym
    from gym_sapientino import SapientinoDictSpace
    from gym_sapientino.core.configurations import SapientinoAgentConfiguration, SapientinoConfiguration

    limit = gym.spec("Sapientino-v0").max_episode_steps  # the original's registered time limit (100)
    n, steps = 4, 450
    env_id = "sapientino-differential" if differential else "sapientino"
    ours = plugins.load("envs", "sapientino")(env_id, num_envs=n, seed=0, max_steps=limit)
    config = SapientinoConfiguration(agent_configs=(SapientinoAgentConfiguration(differential=differential),))
    theirs = [SapientinoDictSpace(config) for _ in range(n)]
    keys = ("x", "y", "theta", "beep", "color") if differential else ("x", "y", "beep", "color")
    root = ours.reset()
    for game in theirs:
        (obs,) = game.reset()
    rng = np.random.default_rng(1)
    lengths = [0] * n
    ends = 0
    for t in range(steps):
        action = torch.from_numpy(rng.integers(0, 6, size=n))
        root.set("action", action)
        transition, root = ours.step_and_maybe_reset(root)
        nxt = transition["next"]
        for i, game in enumerate(theirs):
            (obs,), reward, _, _ = game.step([int(action[i])])
            lengths[i] += 1
            where = f"step {t + 1}, row {i}"
            assert [int(nxt[k][i]) for k in keys] == [obs[k] for k in keys], where
            assert nxt["reward"][i, 0].item() == np.float32(reward), where
            truncated = lengths[i] >= limit
            assert bool(nxt["truncated"][i, 0]) == truncated and not nxt["terminated"][i, 0], where
            if truncated:
                game.reset()
                lengths[i], ends = 0, ends + 1
    assert ends == n * (steps // limit)
