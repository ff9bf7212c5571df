"""The batched torchrl environment on real minigrid levels."""

from __future__ import annotations

from functools import partial

import pytest
import torch
from minigrid.minigrid_env import MiniGridEnv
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


def _actions(n: int, steps: int, seed: int) -> list[torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return [torch.randint(0, 7, (n,), generator=g) for _ in range(steps)]


def test_same_seed_same_rollout_and_other_seed_differs():
    def run(seed):
        fluents = partial(BabyAIFluents, ["carrying_ball"])
        env = make("BabyAI-PickupLoc-v0", num_envs=3, seed=seed, fluents=fluents)
        keys = ("image", "direction", "mission", "fluents", "done")
        td = env.reset()
        out = [td.select(*keys).clone()]
        for action in _actions(3, 40, 0):
            td["action"] = action
            td = env.step(td)["next"]
            out.append(td.select(*keys).clone())
        return torch.stack(out, 0), env.missions()

    a, missions_a = run(7)
    b, missions_b = run(7)
    c, missions_c = run(8)
    assert (a == b).all() and missions_a == missions_b
    assert missions_a != missions_c or not (a["image"] == c["image"]).all()
    assert len(set(missions_a)) > 1  # each sub-environment has its own seed (seed + i)


def test_partial_reset_resets_only_the_masked_rows():
    env = make("BabyAI-GoToRedBall-v0", num_envs=4, seed=0, fluents=partial(BabyAIFluents, ["at_red_ball"]))
    td = env.reset()
    for action in _actions(4, 5, 1):
        td["action"] = action
        td = env.step(td)["next"]
    before = td.clone()
    steps_before = [e.step_count for e in env.envs]
    mask = torch.tensor([True, False, True, False]).unsqueeze(-1)
    td.set("_reset", mask)
    after = env.reset(td)
    assert [e.step_count for e in env.envs] == [0, steps_before[1], 0, steps_before[3]]
    for i in (1, 3):
        assert (after[i].exclude("_reset") == before[i]).all()
    for i in (0, 2):
        assert not after["done"][i].any()
        assert (after["image"][i].numpy() == MiniGridEnv.gen_obs(env.envs[i])["image"]).all()


def test_collector_auto_resets_and_images_are_minigrids():
    from torchrl.collectors import Collector

    env = make("BabyAI-GoToObj-v0", num_envs=4, seed=0, max_steps=6)  # short episodes: many resets
    collector = Collector(env, None, frames_per_batch=4 * 20, total_frames=4 * 20)
    batch = next(iter(collector))
    collector.shutdown()
    assert batch.batch_size == (4, 20)
    done = batch["next", "done"].squeeze(-1)
    assert done.sum() >= 4 * 3  # every sub-environment finished at least three episodes
    terminated, truncated = batch["next", "terminated"], batch["next", "truncated"]
    assert (batch["next", "done"] == (terminated | truncated)).all()
    assert (terminated == batch["next", "success"]).all()  # GoToObj ends early only on success
    for i, env_i in enumerate(env.envs):
        if not done[i, -1]:  # (a finished one has already been reset by the collector)
            assert (batch["next", "image"][i, -1].numpy() == MiniGridEnv.gen_obs(env_i)["image"]).all()


def test_minigrid_ids_work_too():
    fluents = partial(BabyAIFluents, ["carrying_key"])
    env = make("MiniGrid-DoorKey-5x5-v0", num_envs=2, seed=0, fluents=fluents)
    check_env_specs(env)
    td = env.rollout(30, break_when_any_done=False)
    assert td["next", "fluents"].shape == (2, 30, 1)
    mission = "use the key to open the door and then get to the goal"
    assert td["mission"][0, 0, :13].tolist() == [WORD_IDS[w] for w in mission.split()]


def test_worker_processes_give_the_same_rollout_as_one_process():
    fluents = partial(BabyAIFluents, ["carrying_ball", "at_red_ball"])
    keys = ("image", "direction", "mission", "fluents", "done", "reward", "success")

    def run(workers: int):
        env = make("BabyAI-PickupLoc-v0", num_envs=5, seed=3, fluents=fluents, workers=workers, max_steps=12)
        td = env.reset()
        out = []
        for action in _actions(5, 40, 2):
            td["action"] = action
            step, td = env.step_and_maybe_reset(td)  # resets the finished rows in their own blocks
            out.append(step["next"].select(*keys).clone())
        missions = env.missions()
        env.close()
        return torch.stack(out, 0), missions

    one, missions_one = run(1)
    three, missions_three = run(3)
    assert one["done"].any()  # episodes ended and their rows were reset in the middle of the rollout
    assert (one == three).all() and missions_one == missions_three


def test_a_failing_worker_is_reported_with_its_traceback():
    with pytest.raises(RbpError, match=r"worker.*failed(.|\n)*no such extractor"):
        make("BabyAI-GoToRedBall-v0", num_envs=2, workers=2, fluents=_FailsInWorker())


class _FailsInWorker:
    """A fluent factory that works in the training process and fails in a worker process."""

    def __init__(self):
        import os

        self.parent = os.getpid()

    def __call__(self):
        import os

        if os.getpid() != self.parent:
            raise ValueError("no such extractor")
        return BabyAIFluents(["at_red_ball"])
