"""The batched view equals minigrid's own ``gen_obs`` image, bit for bit, on every level family."""

from __future__ import annotations

import contextlib
import io

import gymnasium as gym
import minigrid  # noqa: F401
import numpy as np
import pytest
from minigrid.minigrid_env import MiniGridEnv

from rbp_babyai.env import level_ids
from rbp_babyai.observation import BatchedView, supports

# one level of each family (file) plus MiniGrid levels with doors, lava, boxes and keys
LEVELS = [
    "BabyAI-GoToObjMaze-v0",
    "BabyAI-OpenDoorsOrderN4-v0",
    "BabyAI-PickupAbove-v0",
    "BabyAI-PutNextS7N4Carrying-v0",
    "BabyAI-KeyInBox-v0",
    "BabyAI-BossLevel-v0",
    "BabyAI-KeyCorridorS4R3-v0",
    "MiniGrid-DoorKey-8x8-v0",
    "MiniGrid-LavaCrossingS9N2-v0",
    "MiniGrid-FourRooms-v0",
    "MiniGrid-MultiRoom-N4-S5-v0",
]


@pytest.mark.parametrize("level", LEVELS)
def test_batched_view_is_minigrids_image(level):
    envs = [gym.make(level).unwrapped for _ in range(3)]
    assert supports(envs[0])
    view, rng = BatchedView(envs), np.random.default_rng(0)
    out = np.zeros((3, 7, 7, 3), dtype=np.uint8)
    with contextlib.redirect_stdout(io.StringIO()):
        for i, env in enumerate(envs):
            env.reset(seed=i)
            view.reset(i)
    for _ in range(150):
        for i, env in enumerate(envs):
            action = int(rng.integers(6))
            env.step(action)
            if action in (3, 4, 5):
                view.update(i, *env.front_pos)
        view.images(out)
        for i, env in enumerate(envs):
            np.testing.assert_array_equal(out[i], MiniGridEnv.gen_obs(env)["image"])
        some = np.full_like(out, 255)  # the views of some rows only (after resets), the others untouched
        view.images(some, [2, 0])
        np.testing.assert_array_equal(some[[2, 0]], out[[2, 0]])
        assert (some[1] == 255).all()


def test_every_babyai_level_is_supported_and_dynamic_minigrid_levels_are_not():
    assert all(supports(gym.make(level).unwrapped) for level in level_ids("BabyAI-"))
    assert not supports(gym.make("MiniGrid-Dynamic-Obstacles-8x8-v0").unwrapped)  # moves its obstacles
