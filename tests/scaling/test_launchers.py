"""Sweeps on real Hydra launchers (submitit, Ray) and an Optuna search, grouped under an MLflow parent run,
and the cores each launcher's jobs get (``update_threads=auto``)."""

from __future__ import annotations

import pytest
from mlflow.tracking import MlflowClient

from rbplatform.train.launchers import job_cores
from rbplatform.train.ppo import update_threads

JOBLIB = "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher"
SUBMITIT_LOCAL = "hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher"
SUBMITIT_SLURM = "hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher"
RAY = "hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher"
BASIC = "hydra._internal.core_plugins.basic_launcher.BasicLauncher"


@pytest.mark.parametrize(
    ("launcher", "cores"),
    [
        (None, 8),  # not a sweep
        ({"_target_": BASIC}, 8),  # one job after the other
        ({"_target_": JOBLIB, "n_jobs": 4}, 2),
        ({"_target_": JOBLIB, "n_jobs": 16}, 1),
        ({"_target_": SUBMITIT_LOCAL, "cpus_per_task": None}, 1),
        ({"_target_": SUBMITIT_SLURM, "cpus_per_task": 6}, 6),
        ({"_target_": RAY, "ray": {"init": {}, "remote": {}}}, 1),
        ({"_target_": RAY, "ray": {"init": {}, "remote": {"num_cpus": 4}}}, 4),
        ({"_target_": "somewhere.else.KubeLauncher"}, 8),
    ],
)
def test_each_launchers_jobs_get_their_cores(launcher, cores):
    assert job_cores(launcher, usable=8) == cores
    assert update_threads("auto", cores=job_cores(launcher, usable=8)) == min(2, cores)


def _grouped(parents, children, seeds=("1", "2")) -> None:
    assert len(parents) == 1 and len(children) == len(seeds)
    assert sorted(r.data.params["seed"] for r in children) == sorted(seeds)
    for child in children:
        assert child.data.tags["mlflow.parentRunId"] == parents[0].info.run_id
        assert child.info.status == "FINISHED"
    assert parents[0].info.status == "FINISHED"


@pytest.mark.slow
def test_a_submitit_local_sweep_groups_its_jobs_and_gives_each_one_core(sweep):
    parents, children, done = sweep("seed=1,2", "hydra/launcher=submitit_local")
    assert done.returncode == 0, done.stderr[-3000:]
    _grouped(parents, children)
    # cpus_per_task unset: each job one core (before, each took both of the machine's for its updates)
    assert {r.data.params["update_threads"] for r in children} == {"1"}


@pytest.mark.slow
def test_a_ray_launcher_sweep_on_a_local_cluster(sweep, ray_cluster):
    address, env = ray_cluster
    parents, children, done = sweep(
        "seed=1,2",
        "hydra/launcher=ray",
        f"hydra.launcher.ray.init.address={address}",
        # hydra-ray-launcher 1.2.2 asks ray.init for an object store, which joining a cluster refuses
        "+hydra.launcher.ray.init.object_store_memory=null",
        "+hydra.launcher.ray.remote.num_cpus=1",
        env=env,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    _grouped(parents, children)
    assert {r.data.params["update_threads"] for r in children} == {"1"}
    assert "Connecting to existing Ray cluster" in done.stderr


@pytest.mark.slow
def test_an_optuna_search_optimises_an_mlflow_metric_with_trials_as_child_runs(sweep, store):
    objective = "train/bolt_satisfaction"
    parents, children, done = sweep(
        "hydra/sweeper=optuna",
        "hydra.sweeper.n_trials=3",
        "hydra.sweeper.direction=maximize",
        "hydra.sweeper.sampler.seed=0",
        "algo.lr=tag(log,interval(0.0003,0.01))",
        f"hydra.callbacks.mlflow_sweep.objective={objective}",
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert len(parents) == 1 and len(children) == 3
    parent = parents[0]
    assert parent.data.tags["rbp.objective"] == objective
    for child in children:
        assert child.data.tags["mlflow.parentRunId"] == parent.info.run_id
        assert 0.0003 <= float(child.data.params["algo.lr"]) <= 0.01
    best = max(children, key=lambda r: r.data.metrics[objective])
    assert parent.data.metrics["best_value"] == pytest.approx(best.data.metrics[objective])
    assert float(parent.data.params["best.algo.lr"]) == pytest.approx(float(best.data.params["algo.lr"]))
    artifacts = MlflowClient(store).list_artifacts(parent.info.run_id)
    assert [a.path for a in artifacts] == ["optimization_results.yaml"]


@pytest.mark.slow
def test_an_objective_no_run_logs_is_one_error_line(sweep):
    parents, children, done = sweep(
        "hydra/sweeper=optuna",
        "hydra.sweeper.n_trials=1",
        "algo.lr=tag(log,interval(0.0003,0.01))",
        "hydra.callbacks.mlflow_sweep.objective=eval/nope",
    )
    assert done.returncode != 0 and len(parents) == len(children) == 1  # the run itself is kept
    line = next(x for x in done.stderr.splitlines() if x.startswith("rbp-train: error:"))
    assert "objective 'eval/nope' (hydra.callbacks.mlflow_sweep.objective): run " in line
    assert "logged no such metric; it has " in line and "train/bolt_satisfaction" in line
