"""The BabyAI env and fluents against rbplatform's shared contracts (``rbplatform.testing``)."""

from __future__ import annotations

from typing import ClassVar

from rbplatform.testing import EnvContract, FluentsContract


class TestBabyAIEnv(EnvContract):
    plugin = "babyai"
    env_id = "BabyAI-GoToRedBall-v0"
    options: ClassVar = {"max_steps": 8}  # episodes end within the rollouts: auto-resets are exercised
    fluents_plugin = "babyai"
    atoms = ("at_red_ball", "picked_up_ball", "carrying_red_ball", "ball_next_to_grey_key")
    unknown_env_id = "BabyAI-GoToRedBal-v0"


class TestMiniGridEnv(EnvContract):
    plugin = "babyai"
    env_id = "MiniGrid-DoorKey-5x5-v0"
    options: ClassVar = {"max_steps": 8}
    fluents_plugin = "babyai"
    atoms = ("at_key", "picked_up_key", "open_door", "opened_door")
    num_envs = 2


class TestBabyAIFluents(FluentsContract):
    plugin = "babyai"
    env_plugin = "babyai"
    env_id = "BabyAI-PutNextLocal-v0"  # balls, boxes and keys of several colours next to each other
    env_options: ClassVar = {"max_steps": 16}
