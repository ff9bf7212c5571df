"""Distributed collection (``algo.collector``): two env workers in other processes (torch.distributed) or
Ray actors on a local cluster, the learner here; its weights reach the workers after each update."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from rbplatform.train.config import ConfigError, resolve
from rbplatform.train.configs import compose

FOLLOW = Path(__file__).with_name("follow.py")
TWO_WORKERS = ["env.num_envs=4", "algo.collector_workers=2", "algo.total_frames=1024"]


def test_an_unknown_collector_is_one_clear_line():
    with pytest.raises(ConfigError) as err:
        resolve(compose(["experiment=corridor_back", "algo.collector=spark"]))
    assert str(err.value) == "algo.collector='spark': must be one of local, distributed, ray"


def _follow(collector: str, env: dict[str, str] | None = None) -> None:
    done = subprocess.run(
        [sys.executable, str(FOLLOW), collector],
        env={**os.environ, **(env or {})},
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert f"follow: {collector}: the workers act with the learner's weights" in done.stdout


@pytest.mark.slow
def test_torch_distributed_workers_act_with_the_learners_weights():
    _follow("distributed")


@pytest.mark.slow
def test_ray_workers_on_a_local_cluster_act_with_the_learners_weights(ray_cluster):
    address, env = ray_cluster
    _follow("ray", {**env, "RAY_ADDRESS": address})


@pytest.mark.slow
def test_rbp_train_runs_on_two_ray_workers(sweep, ray_cluster):
    """The whole run (MLflow record included) with its env workers on the cluster; the same learner loop
    runs the torch.distributed workers (the follow checks above cover both collectors' weights)."""
    address, env = ray_cluster
    _, children, done = sweep("algo.collector=ray", *TWO_WORKERS, env={**env, "RAY_ADDRESS": address})
    assert done.returncode == 0, done.stderr[-3000:]
    (run,) = children
    assert run.info.status == "FINISHED" and run.data.params["algo.collector"] == "ray"
    assert run.data.metrics["train/episodes"] > 0
