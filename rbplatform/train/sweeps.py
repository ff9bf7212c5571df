"""The Hydra callback that groups a sweep's runs under one parent MLflow run, and gives a hyper-parameter
search (``hydra/sweeper=optuna``) the MLflow metric it optimises.

Hydra builds its callbacks for every ``rbp-train`` start, so this module is light: MLflow is imported
only when a sweep (``-m``) starts.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from hydra.core.utils import JobStatus
from hydra.experimental.callback import Callback

from rbplatform.errors import RbpError

OPTUNA_RESULTS = "optimization_results.yaml"  # what hydra-optuna-sweeper writes into the sweep folder


class ObjectiveError(RbpError):
    """The sweep's objective metric is not among a job's MLflow metrics."""


class SweepParentCallback(Callback):
    """Hydra callback: one parent MLflow run per ``-m`` sweep, so the dashboard groups the sweep's runs.

    Every job of the sweep tags its run ``rbp.sweep=<sweep dir>`` and ``rbp.sweep_job=<job number>`` and
    nests under the parent (``mlflow.parentRunId``), found by that tag whichever launcher ran the job.
    ``objective`` (``hydra.callbacks.mlflow_sweep.objective=eval/bolt_satisfaction``): each job returns that
    metric's last value as MLflow has it (the value a sweeper such as Optuna optimises) instead of
    ``eval/success_rate``; the parent run records an Optuna study's best parameters and value.
    """

    def __init__(self, objective: str | None = None, **_: Any):
        self.objective = objective
        self._run: tuple[Any, str] | None = None

    def on_multirun_start(self, config: Any, **_: Any) -> None:
        from rbplatform.train.tracking import ROLE_TAG, SWEEP_TAG, Tracker, experiment_id, start_tags

        logger = config.logger
        client = Tracker.client_for(logger.tracking_uri)
        exp = experiment_id(client, logger.experiment_name)
        sweep = str(config.hydra.sweep.dir)
        extra = {SWEEP_TAG: sweep, ROLE_TAG: "sweep"}
        if self.objective:
            extra["rbp.objective"] = self.objective
        run = client.create_run(exp, run_name=f"sweep {Path(sweep).name}", tags=start_tags(extra))
        self._run = (client, run.info.run_id)

    def on_job_end(self, config: Any, job_return: Any, **_: Any) -> None:
        """In the job's process: its return value becomes the objective read back from its MLflow run."""
        if not self.objective or job_return.status != JobStatus.COMPLETED:
            return
        try:
            job_return.return_value = job_objective(config, self.objective)
        except RbpError as exc:
            print(f"rbp-train: error: {exc}", file=sys.stderr)
            job_return.status = JobStatus.FAILED
            job_return.return_value = exc

    def on_multirun_end(self, config: Any, **_: Any) -> None:
        if not self._run:
            return
        client, run_id = self._run
        results = Path(str(config.hydra.sweep.dir)) / OPTUNA_RESULTS
        if results.is_file():
            _log_study(client, run_id, results)
        client.set_terminated(run_id, "FINISHED")


def job_objective(config: Any, objective: str) -> float:
    """The last value of metric ``objective`` in the MLflow run of this sweep job (``config``'s)."""
    from rbplatform.train.tracking import SWEEP_TAG, Tracker

    hc = config.hydra
    client = Tracker.client_for(config.logger.tracking_uri)
    exp = client.get_experiment_by_name(config.logger.experiment_name)
    runs = []
    if exp is not None:
        runs = client.search_runs(
            [exp.experiment_id],
            filter_string=(
                f"tags.`{SWEEP_TAG}` = '{hc.sweep.dir}' and tags.`rbp.sweep_job` = '{hc.job.num}'"
            ),
            max_results=1,
        )
    if not runs:
        raise ObjectiveError(f"objective {objective!r}: no MLflow run of sweep job {hc.job.num} found")
    metrics = runs[0].data.metrics
    if objective not in metrics:
        raise ObjectiveError(
            f"objective {objective!r} (hydra.callbacks.mlflow_sweep.objective): run "
            f"{runs[0].info.run_id} logged no such metric; it has {', '.join(sorted(metrics))}"
        )
    return float(metrics[objective])


def _log_study(client: Any, run_id: str, results: Path) -> None:
    """An Optuna study's best parameters (``best.<key>`` params) and value on the sweep's parent run."""
    import yaml

    data = yaml.safe_load(results.read_text()) or {}
    params = data.get("best_params") or {}
    for key, value in params.items():
        client.log_param(run_id, f"best.{key}", value)
    if isinstance(data.get("best_value"), int | float):
        client.log_metric(run_id, "best_value", float(data["best_value"]))
    client.log_artifact(run_id, str(results))
