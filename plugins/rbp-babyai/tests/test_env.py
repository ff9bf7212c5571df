"""The batched torchrl environment on real minigrid levels."""

from __future__ import annotations

from functools import partial

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from rbp_babyai.env import make
from rbp_babyai.fluents import BabyAIFluents
from rbp_babyai.mission import UNK, WORD_IDS
from rbplatform.errors import RbpError


@pytest.fixture(autouse=True)
def _one_thread():
    torch.set_num_threads(1)


def test_specs_pass_torchrl_check():
    env = make("BabyAI-GoToRedBall-v0", num_envs=3, seed=0, fluents=partial(BabyAIFluents, ["at_red_ball"]))
    check_env_specs(env)
    td = env.reset()
    assert td["image"].shape == (3, 7, 7, 3) and td["image"].dtype == torch.uint8
    assert td["fluents"].shape == (3, 1) and td["fluents"].dtype == torch.bool
    assert td["mission"].dtype == torch.int64
    assert env.action_spec.n == 7


def test_mission_tokens_are_the_mission_words():
    env = make("BabyAI-GoToRedBall-v0", num_envs=2, seed=3)
    td = env.reset()
    for row, text in zip(td["mission"], env.missions(), strict=True):
        words = text.replace(",", "").split()
        assert row[: len(words)].tolist() == [WORD_IDS[w] for w in words]
        assert UNK not in row.tolist() and row[len(words) :].eq(0).all()


def test_unknown_level_suggests_ids():
    with pytest.raises(RbpError, match="BabyAI-GoToRedBall-v0"):
        make("BabyAI-GoToRedBal-v0")
