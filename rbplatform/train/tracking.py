"""MLflow tracking for training runs: params, tags, buffered per-batch metrics, artifacts, sweep groups.

The default store is MLflow's embedded SQLite database ``mlruns.db`` in the working directory
(``logger.tracking_uri=sqlite:///mlruns.db``); any MLflow tracking URI works, a tracking server
(``http://...``, :mod:`rbplatform.server`) included. Metrics are buffered and written together with each
checkpoint, so what MLflow shows always ends at the last checkpoint: a killed run that resumes continues the
same MLflow run with neither a gap nor a repeated step.

With a tracking server, a write that fails because the server is away (refused or dropped connections,
timeouts, 5xx answers — after MLflow's own HTTP retries) is sent again with backoff for up to
``$RBP_TRACKING_RETRY_SECONDS`` (default 300) seconds, buffered metrics kept until they are written; the
server drops a metric it already has, so a resent batch adds nothing twice. Experiments are created as
MLflow "model training" experiments, and each run's description lists its bolts' sentences and formulas.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, TypeVar

from mlflow.entities import Metric, Param, RunTag
from mlflow.exceptions import MlflowException
from mlflow.tracking import MlflowClient

from rbplatform import __version__, plugins
from rbplatform.errors import RbpError

SWEEP_TAG = "rbp.sweep"
ROLE_TAG = "rbp.role"
# MLflow 3 shows an experiment without a kind under its GenAI views; this kind opens the runs' table
EXPERIMENT_KIND_TAG = "mlflow.experimentKind"
EXPERIMENT_KIND = "custom_model_development"
DESCRIPTION_TAG = "mlflow.note.content"  # the run page's description (Markdown)
RETRY_SECONDS_ENV = "RBP_TRACKING_RETRY_SECONDS"
SQLITE_PREFIX = "sqlite:///"
_BOLT_RECORD = re.compile(r"bolts/[^/]+/translation\.json")
_BATCH = 100  # MLflow accepts at most 100 params / 1000 metrics per log_batch call
_VALUE_LIMIT = 6000
_T = TypeVar("_T")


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
    """A client of ``uri``; a new SQLite store is created by one process at a time (two runs started at once
    into the same new ``mlruns.db`` would otherwise both make its tables, and one fail inside SQLAlchemy)."""
    try:
        with _sqlite_store_lock(uri):
            return MlflowClient(tracking_uri=uri)
    except MlflowException as exc:
        raise TrackingError(f"cannot open MLflow tracking URI {uri!r}: {exc.message}") from None


@contextlib.contextmanager
def _sqlite_store_lock(uri: str) -> Iterator[None]:
    """An exclusive lock on ``<database>.lock`` beside a ``sqlite:///`` store (nothing for other URIs)."""
    if not uri.startswith(SQLITE_PREFIX):
        yield
        return
    database = Path(uri.removeprefix(SQLITE_PREFIX).split("?", 1)[0])
    if not database.parent.is_dir():
        yield  # MLflow says what is wrong with the path
        return
    with open(database.with_name(database.name + ".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def experiment_id(client: MlflowClient, name: str) -> str:
    """The id of experiment ``name``, created (or restored) as a model-training experiment if need be."""
    try:
        exp = client.get_experiment_by_name(name)
        if exp is None:
            try:
                return client.create_experiment(name, tags={EXPERIMENT_KIND_TAG: EXPERIMENT_KIND})
            except MlflowException:
                exp = client.get_experiment_by_name(name)  # another run made it since we looked
                if exp is None:
                    raise
        if exp.lifecycle_stage == "deleted":
            client.restore_experiment(exp.experiment_id)
        if EXPERIMENT_KIND_TAG not in exp.tags:  # made before rbplatform said what kind it is
            client.set_experiment_tag(exp.experiment_id, EXPERIMENT_KIND_TAG, EXPERIMENT_KIND)
        return exp.experiment_id
    except MlflowException as exc:
        raise TrackingError(f"MLflow experiment {name!r}: {exc.message}") from None


def transient(exc: BaseException) -> bool:
    """Whether a failed tracking-server call may succeed if sent again: the server was unreachable, dropped
    the connection or timed out, or answered with a 5xx status."""
    import requests

    if isinstance(exc, requests.exceptions.RequestException):
        return True
    if isinstance(exc, MlflowException):
        cause = exc.__cause__ or exc.__context__
        return (cause is not None and transient(cause)) or exc.get_http_status_code() >= 500
    return False


def bolt_description(record: Mapping[str, Any]) -> str:
    """One Markdown line per rule of a bolt's translation record: its sentence (if any) and formula."""
    lines = []
    for rule in record.get("rules", []):
        said = f"“{rule['sentence']}” → " if rule.get("sentence") else ""
        lines.append(f"- **{record['name']}**: {said}`{rule['formula']}` (reward {rule['reward']:g})")
    return "\n".join(lines)


class Tracker:
    """One MLflow run: created fresh, or re-opened to continue after a checkpoint.

    With a tracking server every write but the run's creation is retried while the server is away
    (module docstring); ``retry_seconds`` bounds the wait (default ``$RBP_TRACKING_RETRY_SECONDS`` or 300).
    """

    def __init__(
        self,
        tracking_uri: str,
        experiment_name: str,
        run_id: str | None = None,
        retry_seconds: float | None = None,
        **start: Any,
    ):
        self.uri = tracking_uri
        self.client = _client(tracking_uri)
        remote = tracking_uri.startswith(("http://", "https://"))
        if retry_seconds is None:
            retry_seconds = _retry_seconds_from_env()
        self.retry_seconds = retry_seconds if remote else 0.0
        self.retries = 0  # calls sent again after a transient failure
        self._bolts: list[str] = []
        self._env: str | None = None
        if run_id is None:
            exp = experiment_id(self.client, experiment_name)
            tags = dict(start.get("tags") or {})
            self._env = tags.get("rbp.env")
            tags.setdefault(DESCRIPTION_TAG, self._description())
            run = self.client.create_run(exp, run_name=start.get("run_name"), tags=tags)
            self.run_id = run.info.run_id
            self.resumed = False
        else:
            try:
                self._retrying("find the run", self.client.get_run, run_id)
            except MlflowException:
                raise TrackingError(
                    f"the checkpoint belongs to MLflow run {run_id}, which is not in {tracking_uri}"
                ) from None
            self._retrying("reopen the run", self.client.update_run, run_id, status="RUNNING")
            self.run_id = run_id
            self.resumed = True
        self._metrics: list[Metric] = []

    @staticmethod
    def client_for(uri: str) -> MlflowClient:
        return _client(uri)

    def _retrying(self, what: str, call: Callable[..., _T], *args: Any, **kwargs: Any) -> _T:
        """``call(*args, **kwargs)``, sent again with backoff while it fails transiently (a server away)."""
        first = None
        delay = 0.5
        while True:
            try:
                result = call(*args, **kwargs)
            except Exception as exc:
                if not self.retry_seconds or not transient(exc):
                    raise
                now = time.monotonic()
                if first is None:
                    first = now
                    print(
                        f"rbp-train: MLflow at {self.uri} did not take '{what}' ({_short(exc)}); "
                        f"retrying for up to {self.retry_seconds:g} s",
                        file=sys.stderr,
                    )
                if now - first > self.retry_seconds:
                    waited = f"did not answer for {self.retry_seconds:g} s"
                    raise TrackingError(f"MLflow at {self.uri} {waited} ({what}): {_short(exc)}") from None
                self.retries += 1
                time.sleep(delay)
                delay = min(2 * delay, 8.0)
                continue
            if first is not None:
                print(
                    f"rbp-train: MLflow at {self.uri} took '{what}' after {time.monotonic() - first:.1f} s",
                    file=sys.stderr,
                )
            return result

    # -- params and tags ---------------------------------------------------------------------------
    def log_params(self, params: Iterable[tuple[str, Any]]) -> None:
        items = [Param(k, str(v)[:_VALUE_LIMIT]) for k, v in params]
        for i in range(0, len(items), _BATCH):
            self._retrying("log params", self.client.log_batch, self.run_id, params=items[i : i + _BATCH])

    def set_tags(self, tags: Mapping[str, str]) -> None:
        items = [RunTag(k, str(v)[:_VALUE_LIMIT]) for k, v in tags.items()]
        for i in range(0, len(items), _BATCH):
            self._retrying("set tags", self.client.log_batch, self.run_id, tags=items[i : i + _BATCH])

    def _description(self) -> str:
        where = f" on `{self._env}`" if self._env else ""
        if not self._bolts:
            return f"rbp-train{where}, no restraining bolt"
        return "\n".join([f"rbp-train{where} with restraining bolts:", "", *self._bolts])

    def describe_bolt(self, record: Mapping[str, Any]) -> None:
        """Add a bolt (its translation record, as :mod:`rbplatform.train.artifacts` logs it) to the run's
        description."""
        self._bolts.append(bolt_description(record))
        self.set_tags({DESCRIPTION_TAG: self._description()})

    # -- metrics -----------------------------------------------------------------------------------
    def log_metrics(self, metrics: Mapping[str, float], step: int) -> None:
        """Buffer one batch's metrics; :meth:`flush` writes them."""
        now = int(time.time() * 1000)
        self._metrics += [Metric(k, float(v), now, int(step)) for k, v in metrics.items()]

    def flush(self) -> None:
        """Write the buffered metrics; each chunk leaves the buffer only once MLflow has it."""
        while self._metrics:
            chunk = self._metrics[:1000]
            self._retrying("log metrics", self.client.log_batch, self.run_id, metrics=chunk)
            del self._metrics[: len(chunk)]

    def pending(self) -> list[tuple[str, float, int, int]]:
        """The buffered metrics as ``(key, value, timestamp, step)``, for a checkpoint to carry."""
        return [(m.key, m.value, m.timestamp, m.step) for m in self._metrics]

    def last_step(self, key: str) -> int | None:
        history = self.metric_history(key)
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
        self._retrying(f"log {Path(path).name}", self.client.log_artifact, self.run_id, str(path), folder)

    def log_text(self, text: str, name: str) -> None:
        self._retrying(f"log {name}", self.client.log_text, self.run_id, text, name)

    def log_dict(self, data: Mapping[str, Any], name: str) -> None:
        """Log ``data`` as JSON or YAML; a bolt's translation record also joins the run's description."""
        self._retrying(f"log {name}", self.client.log_dict, self.run_id, dict(data), name)
        if _BOLT_RECORD.fullmatch(name):
            self.describe_bolt(data)

    @contextlib.contextmanager
    def ending(self) -> Iterator[None]:
        """End the run when the block ends: FINISHED, KILLED on Ctrl-C (re-raised), FAILED on an error."""
        status = "FAILED"
        try:
            yield
            status = "FINISHED"
        except KeyboardInterrupt:
            status = "KILLED"
            raise
        finally:
            self.end(status)

    def end(self, status: str = "FINISHED") -> None:
        self._retrying("end the run", self.client.set_terminated, self.run_id, status)

    def metric_history(self, key: str) -> list[Metric]:
        return self._retrying("read metrics", self.client.get_metric_history, self.run_id, key)


def _retry_seconds_from_env() -> float:
    value = os.environ.get(RETRY_SECONDS_ENV, "300")
    try:
        seconds = float(value)
    except ValueError:
        seconds = -1.0
    if not seconds >= 0:
        raise TrackingError(f"{RETRY_SECONDS_ENV}={value!r}: must be a number of seconds, 0 or more")
    return seconds


def _short(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return text if len(text) <= 160 else text[:157] + "..."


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
