"""Sweeps on real Hydra launchers and a local Ray cluster: the fixtures.

``ray_cluster`` starts ``ray start --head --block`` on loopback in its own session (so that stopping it
ends exactly its processes) and is skipped, with the reason, where Ray is not installed
(``pip install -e '.[ray]'``).
"""

from __future__ import annotations

import importlib.util
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from mlflow.tracking import MlflowClient

RBP_TRAIN = str(Path(sys.executable).with_name("rbp-train"))
RAY = str(Path(sys.executable).with_name("ray"))
ENV = {**os.environ, "MPLBACKEND": "Agg"}
# the corridor of the template plugin, a step-back bolt, two batches: a job takes seconds
TINY = ["experiment=corridor_back", "progress=false", "algo.total_frames=1024", "eval.episodes=0"]


@pytest.fixture
def store(tmp_path, new_store) -> str:
    """A fresh MLflow SQLite store in the test's folder: its tracking URI."""
    return new_store(tmp_path / "mlruns.db")


@pytest.fixture
def sweep(store, tmp_path) -> Callable[..., tuple[list, list, subprocess.CompletedProcess]]:
    """``sweep(*overrides, env=None)``: ``rbp-train -m`` on the tiny corridor into ``store``; the sweep's
    parent runs, its job runs and the finished process."""

    def run(*overrides: str, env: dict[str, str] | None = None, timeout: float = 300):
        done = subprocess.run(
            [
                RBP_TRAIN,
                "-m",
                *TINY,
                *overrides,
                f"logger.tracking_uri={store}",
                f"hydra.sweep.dir={tmp_path / 'sweep'}",
            ],
            cwd=tmp_path,
            env={**ENV, **(env or {})},
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        client = MlflowClient(store)
        exp = client.get_experiment_by_name("corridor_back")
        runs = client.search_runs([exp.experiment_id]) if exp else []
        parents = [r for r in runs if r.data.tags.get("rbp.role") == "sweep"]
        children = [r for r in runs if r.data.tags.get("rbp.role") != "sweep"]
        return parents, children, done

    return run


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def ray_cluster() -> Iterator[tuple[str, dict[str, str]]]:
    """A one-node Ray cluster on 127.0.0.1 with 2 CPUs: its address and the environment a client needs
    (the cluster's token; loopback addresses, which Ray otherwise swaps for the machine's own)."""
    if importlib.util.find_spec("ray") is None:
        pytest.skip("Ray is not installed (pip install -e '.[ray]')")
    port = _free_port()
    env = {
        "RAY_AUTH_TOKEN": secrets.token_hex(32),
        "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",  # a single machine: keep every Ray address on loopback
    }
    folder = Path(tempfile.mkdtemp(prefix="rbp-ray-"))
    log = (folder / "ray.log").open("w")
    head = subprocess.Popen(
        [
            RAY, "start", "--head", "--block", "--num-cpus=2", "--node-ip-address=127.0.0.1",
            f"--port={port}", "--include-dashboard=false", "--disable-usage-stats",
            # a port of its own (two pytest workers may each start a cluster; its default is fixed)
            f"--dashboard-agent-listen-port={_free_port()}",
            f"--temp-dir={folder / 'tmp'}",
        ],
        env={**os.environ, **env},
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )  # fmt: skip
    try:
        address = f"127.0.0.1:{port}"
        deadline = time.monotonic() + 60
        while b"Ray runtime started" not in (folder / "ray.log").read_bytes():
            if head.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"ray start failed: {(folder / 'ray.log').read_bytes()[-2000:]!r}")
            time.sleep(0.5)
        yield address, env
    finally:
        _stop(head)
        log.close()
        shutil.rmtree(folder, ignore_errors=True)


def _stop(head: subprocess.Popen) -> None:
    """End the cluster's own process group: SIGTERM, then SIGKILL whatever is left after 5 s."""
    for sig, wait in ((signal.SIGTERM, 5), (signal.SIGKILL, 10)):
        try:
            os.killpg(head.pid, sig)
            head.wait(timeout=wait)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            pass
        time.sleep(1)  # the group's other processes end after the head
