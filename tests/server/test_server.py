"""The tracking server under load and through a restart: every metric and artifact arrives, no step lost."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

from rbplatform.server.__main__ import main as server_main
from rbplatform.train.tracking import DESCRIPTION_TAG, EXPERIMENT_KIND, EXPERIMENT_KIND_TAG

from .conftest import ENV, RBP_TRAIN
from .writer import ARTIFACTS, FRAMES_PER_BATCH, KEYS

WRITER = str(Path(__file__).with_name("writer.py"))


def artifact_paths(client: MlflowClient, run_id: str, path: str | None = None) -> set[str]:
    out: set[str] = set()
    for item in client.list_artifacts(run_id, path):
        out |= artifact_paths(client, run_id, item.path) if item.is_dir else {item.path}
    return out


def steps(client: MlflowClient, run_id: str, key: str) -> list[int]:
    return sorted(m.step for m in client.get_metric_history(run_id, key))


def _run_writers(procs: list[subprocess.Popen], folder: Path) -> list[dict]:
    """Wait until every writer has made its run, let them all write at once, collect their reports."""
    deadline = time.monotonic() + 120
    while len(list(folder.glob("ready-*"))) < len(procs):
        failed = [p.stderr.read() for p in procs if p.poll() is not None]
        assert not failed and time.monotonic() < deadline, failed
        time.sleep(0.05)
    (folder / "go").touch()
    reports = []
    for proc in procs:
        out, err = proc.communicate(timeout=240)
        assert proc.returncode == 0, err
        reports.append(json.loads(out.strip().splitlines()[-1]))
    return reports


def test_eight_writers_at_once_lose_no_metric_and_no_artifact(tracking_server, experiment, tmp_path):
    writers, batches = 8, 40
    procs = [
        subprocess.Popen(
            [sys.executable, WRITER, tracking_server.url, experiment, str(i), str(batches), str(tmp_path)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=ENV,
        )
        for i in range(writers)
    ]
    try:
        reports = _run_writers(procs, tmp_path)
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
    assert max(r["began"] for r in reports) < min(r["ended"] for r in reports)  # they overlapped

    client = MlflowClient(tracking_server.url)
    exp = client.get_experiment_by_name(experiment)
    assert exp.tags[EXPERIMENT_KIND_TAG] == EXPERIMENT_KIND
    runs = client.search_runs([exp.experiment_id])
    assert sorted(r.info.run_id for r in runs) == sorted(r["run_id"] for r in reports)
    expected = [FRAMES_PER_BATCH * (b + 1) for b in range(batches)]
    points = 0
    for run in runs:
        assert run.info.status == "FINISHED"
        assert len(run.data.params) == 120
        for key in KEYS:
            history = steps(client, run.info.run_id, key)
            assert history == expected, (run.info.run_name, key)
            points += len(history)
        assert artifact_paths(client, run.info.run_id) == set(ARTIFACTS)
        assert "`F(at_blue & X at_green)`" in run.data.tags[DESCRIPTION_TAG]
    assert points == writers * batches * len(KEYS)
    # the artifacts are files in the server's artifact root, whole
    stored = [p for p in (tracking_server.folder / "artifacts").rglob("*") if p.is_file()]
    mine = [p for p in stored if any(r["run_id"] in p.parts for r in reports)]
    assert len(mine) == writers * len(ARTIFACTS)
    assert {p.stat().st_size for p in mine if p.name == "last.pt"} == {256 * 800}


def _wait(predicate, proc: subprocess.Popen, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if proc.poll() is not None:
            raise AssertionError(f"rbp-train ended before {what}")
        assert time.monotonic() < deadline, f"no {what} within {timeout} s"
        time.sleep(0.1)


@pytest.mark.slow
def test_a_run_survives_a_crash_and_restart_of_the_server(tracking_server, experiment, tmp_path):
    """The MLflow server is SIGKILLed mid-run and started again: the run goes on, no step is lost.

    MLflow's own HTTP retries are off here (``MLFLOW_HTTP_REQUEST_MAX_RETRIES=0``), so it is the
    Tracker's retrying that carries the run through.
    """
    out, batches, every = tmp_path / "run", 24, 2
    log = (tmp_path / "stdout.txt").open("w"), (tmp_path / "stderr.txt").open("w+")
    proc = subprocess.Popen(
        [
            RBP_TRAIN,
            "experiment=corridor_back",
            "progress=false",
            f"logger.tracking_uri={tracking_server.url}",
            f"logger.experiment_name={experiment}",
            f"hydra.run.dir={out}",
            f"algo.total_frames={batches * FRAMES_PER_BATCH}",
            f"checkpoint.every={every}",
            "eval.episodes=4",
        ],
        cwd=tmp_path,
        env={**ENV, "MLFLOW_HTTP_REQUEST_MAX_RETRIES": "0"},
        stdout=log[0],
        stderr=log[1],
    )
    client = MlflowClient(tracking_server.url)
    stderr = tmp_path / "stderr.txt"

    def arrived() -> bool:
        exp = client.get_experiment_by_name(experiment)
        runs = client.search_runs([exp.experiment_id]) if exp else []
        return bool(runs) and len(steps(client, runs[0].info.run_id, "train/fps")) >= every

    try:
        _wait(arrived, proc, 120, "the first checkpoint's metrics")
        tracking_server.mlflow.kill()
        # training goes on; the next write finds no server and is retried
        _wait(lambda: "retrying for up to" in stderr.read_text(), proc, 120, "a failed write")
        tracking_server.mlflow.start()
        proc.wait(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
        if tracking_server.mlflow.process is None:
            tracking_server.mlflow.start()
    stderr = stderr.read_text()
    assert proc.returncode == 0, stderr
    assert "retrying for up to" in stderr and "took 'log metrics' after" in stderr, stderr
    exp = client.get_experiment_by_name(experiment)
    (run,) = client.search_runs([exp.experiment_id])
    assert run.info.status == "FINISHED"
    expected = [FRAMES_PER_BATCH * (b + 1) for b in range(batches)]
    for key in ("train/fps", "train/bolt_back_satisfaction", "train/loss_objective"):
        assert steps(client, run.info.run_id, key) == expected, key  # no gap, no duplicate
    assert {"config.yaml", "learning_curve.png", "checkpoints/last.pt"} <= artifact_paths(
        client, run.info.run_id
    )


def test_the_command_line_answers_bad_input_with_one_error(tracking_server, capsys):
    folder = tracking_server.folder.parent / f"{tracking_server.folder.name}-cli"
    port = tracking_server.mlflow.port
    assert server_main(["start", "--dir", str(folder), "--port", str(port)]) == 2
    taken = f"port {port} on 127.0.0.1 is taken: give another port (0: any free one)"
    assert capsys.readouterr().err.splitlines() == [f"rbplatform.server: error: {taken}"]
    assert not folder.exists()  # nothing made, nothing started
    assert server_main(["start", "--workers", "0"]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "rbplatform.server: error: --port must be 0-65535 and --workers at least 1"
    ]
