"""MLflow tracking for training runs: params, tags, buffered per-batch metrics, artifacts, sweep groups.

The default store is MLflow's embedded SQLite database ``mlruns.db`` in the working directory
(``logger.tracking_uri=sqlite:///mlruns.db``); any MLflow tracking URI works. Metrics are buffered and
written together with each checkpoint, so what MLflow shows always ends at the last checkpoint: a killed run
that resumes continues the same MLflow run with neither a gap nor a repeated step.
"""

from __future__ import annotations

import subprocess
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from mlflow.entities import Metric, Param, RunTag
from mlflow.exceptions import MlflowException
from mlflow.tracking import MlflowClient

from rbplatform import __version__, plugins
from rbplatform.errors import RbpError

SWEEP_TAG = "rbp.sweep"
ROLE_TAG = "rbp.role"
_BATCH = 100  # MLflow accepts at most 100 params / 1000 metrics per log_batch call
_VALUE_LIMIT = 6000


class TrackingError(RbpError):
    """The MLflow store cannot be reached or a run cannot be resumed."""


def git_commit(path: str | Path | None = None) -> str | None:
    """The commit of the source tree rbplatform runs from, if it is a git checkout."""
    where = Path(path) if path else Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "-C", str(where), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def plugin_tags(used: Iterable[tuple[str, str]]) -> dict[str, str]:
    """``rbp.plugin.<group>.<name> = <distribution>==<version>`` for each (group, name) in ``used``."""
    tags = {}
    for group, name in used:
        info = plugins.describe(group, name)
        tags[f"rbp.plugin.{group}.{name}"] = f"{info.distribution}=={info.version}"
    return tags


def _client(uri: str) -> MlflowClient:
    try:
        return MlflowClient(tracking_uri=uri)
    except MlflowException as exc:
        raise TrackingError(f"cannot open MLflow tracking URI {uri!r}: {exc.message}") from None


def experiment_id(client: MlflowClient, name: str) -> str:
    try:
        exp = client.get_experiment_by_name(name)
        if exp is None:
            return client.create_experiment(name)
        if exp.lifecycle_stage == "deleted":
            client.restore_experiment(exp.experiment_id)
        return exp.experiment_id
    except MlflowException as exc:
        raise TrackingError(f"MLflow experiment {name!r}: {exc.message}") from None


class Tracker:
    """One MLflow run: created fresh, or re-opened to continue after a checkpoint."""

    def __init__(self, tracking_uri: str, experiment_name: str, run_id: str | None = None, **start: Any):
        self.uri = tracking_uri
        self.client = _client(tracking_uri)
        if run_id is None:
            exp = experiment_id(self.client, experiment_name)
            run = self.client.create_run(exp, run_name=start.get("run_name"), tags=start.get("tags") or {})
            self.run_id = run.info.run_id
            self.resumed = False
        else:
            try:
                self.client.get_run(run_id)
            except MlflowException:
                raise TrackingError(
                    f"the checkpoint belongs to MLflow run {run_id}, which is not in {tracking_uri}"
                ) from None
            self.client.update_run(run_id, status="RUNNING")
            self.run_id = run_id
            self.resumed = True
        self._metrics: list[Metric] = []

    @staticmethod
    def client_for(uri: str) -> MlflowClient:
        return _client(uri)

    # -- params and tags ---------------------------------------------------------------------------
    def log_params(self, params: Iterable[tuple[str, Any]]) -> None:
        items = [Param(k, str(v)[:_VALUE_LIMIT]) for k, v in params]
        for i in range(0, len(items), _BATCH):
            self.client.log_batch(self.run_id, params=items[i : i + _BATCH])

    def set_tags(self, tags: Mapping[str, str]) -> None:
        items = [RunTag(k, str(v)[:_VALUE_LIMIT]) for k, v in tags.items()]
        for i in range(0, len(items), _BATCH):
            self.client.log_batch(self.run_id, tags=items[i : i + _BATCH])

    # -- metrics -----------------------------------------------------------------------------------
    def log_metrics(self, metrics: Mapping[str, float], step: int) -> None:
        """Buffer one batch's metrics; :meth:`flush` writes them."""
        now = int(time.time() * 1000)
        self._metrics += [Metric(k, float(v), now, int(step)) for k, v in metrics.items()]

    def flush(self) -> None:
        for i in range(0, len(self._metrics), 1000):
            self.client.log_batch(self.run_id, metrics=self._metrics[i : i + 1000])
        self._metrics = []

    def pending(self) -> list[tuple[str, float, int, int]]:
        """The buffered metrics as ``(key, value, timestamp, step)``, for a checkpoint to carry."""
        return [(m.key, m.value, m.timestamp, m.step) for m in self._metrics]

    def last_step(self, key: str) -> int | None:
        history = self.client.get_metric_history(self.run_id, key)
        return max((m.step for m in history), default=None)

    def replay(self, pending: Iterable[tuple[str, float, int, int]], key: str = "train/fps") -> int:
        """Write a checkpoint's pending metrics that a kill kept from MLflow (steps after ``key``'s last)."""
        last = self.last_step(key)
        missing = [Metric(k, v, t, s) for k, v, t, s in pending if last is None or s > last]
        self._metrics = missing + self._metrics
        self.flush()
        return len(missing)

    # -- artifacts ---------------------------------------------------------------------------------
    def log_artifact(self, path: str | Path, folder: str | None = None) -> None:
        self.client.log_artifact(self.run_id, str(path), folder)

    def log_text(self, text: str, name: str) -> None:
        self.client.log_text(self.run_id, text, name)

    def log_dict(self, data: Mapping[str, Any], name: str) -> None:
        self.client.log_dict(self.run_id, dict(data), name)

    def end(self, status: str = "FINISHED") -> None:
        self.client.set_terminated(self.run_id, status)

    def metric_history(self, key: str) -> list[Metric]:
        return self.client.get_metric_history(self.run_id, key)


def start_tags(extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """Tags every run gets: rbplatform version and git commit of the source tree."""
    tags = {"rbp.version": __version__}
    commit = git_commit()
    if commit:
        tags["mlflow.source.git.commit"] = commit
        tags["rbp.git_commit"] = commit
    return {**tags, **(extra or {})}


def sweep_parent(client: MlflowClient, experiment: str, sweep: str) -> str | None:
    """The id of the parent run of ``sweep`` (made by :mod:`rbplatform.train.sweeps`), if there is one."""
    exp = client.get_experiment_by_name(experiment)
    if exp is None:
        return None
    runs = client.search_runs(
        [exp.experiment_id],
        filter_string=f"tags.`{SWEEP_TAG}` = '{sweep}' and tags.`{ROLE_TAG}` = 'sweep'",
        max_results=1,
    )
    return runs[0].info.run_id if runs else None
