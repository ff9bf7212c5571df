"""The MLflow tracking server as a child process on a loopback port, ready once ``/health`` answers."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Mapping
from pathlib import Path

from rbplatform.server.postgres import ServerError

HOST = "127.0.0.1"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket() as sock:
        sock.bind((HOST, 0))
        return sock.getsockname()[1]


def check_port(port: int) -> None:
    """An error unless ``port`` on 127.0.0.1 is free to listen on."""
    with socket.socket() as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((HOST, port))
        except OSError:
            raise ServerError(
                f"port {port} on {HOST} is taken: give another port (0: any free one)"
            ) from None


def dashboard_url(
    url: str, experiment_id: str | None = None, run_id: str | None = None, tab: str | None = None
) -> str:
    """The MLflow UI's page of the experiments, an experiment or a run (``tab``: e.g. ``artifacts``), in
    its model-training view.

    MLflow 3.18's UI opens in its GenAI view unless the address says ``workflowType=machine_learning``
    or the browser has been switched once with the "Model training" toggle (it remembers that).
    """
    page = "/experiments"
    if experiment_id is not None:
        page += f"/{experiment_id}" + (f"/runs/{run_id}" if run_id else "") + (f"/{tab}" if tab else "")
    return f"{url}/#{page}?workflowType=machine_learning"


def healthy(url: str, timeout: float = 1.0) -> bool:
    try:
        with urllib.request.urlopen(f"{url}/health", timeout=timeout) as answer:
            return answer.status == 200
    except (urllib.error.URLError, OSError):
        return False


class MlflowServer:
    """``mlflow server`` on ``127.0.0.1:port`` over ``backend_uri``, serving artifacts from ``artifacts``.

    MLflow's GenAI job runner is switched off (rbplatform uses none of its jobs, and it starts four more
    processes); ``workers`` uvicorn processes answer requests.
    """

    def __init__(
        self,
        backend_uri: str,
        artifacts: str | Path,
        port: int,
        log: str | Path,
        env: Mapping[str, str] | None = None,
        workers: int = 2,
    ):
        self.backend_uri = backend_uri
        self.artifacts = Path(artifacts).absolute()
        self.port = port
        self.log = Path(log)
        self.env = dict(env or {})
        self.workers = workers
        self.process: subprocess.Popen[bytes] | None = None

    @property
    def url(self) -> str:
        return f"http://{HOST}:{self.port}"

    def start(self, timeout: float = 120.0) -> None:
        """Start the server and return once it answers; an error (with the log's end) if it does not."""
        check_port(self.port)
        self.artifacts.mkdir(parents=True, exist_ok=True)
        command = [
            sys.executable,
            "-m",
            "mlflow",
            "server",
            "--backend-store-uri",
            self.backend_uri,
            "--artifacts-destination",
            str(self.artifacts),
            "--host",
            HOST,
            "--port",
            str(self.port),
            "--workers",
            str(self.workers),
        ]
        env = {**os.environ, "MLFLOW_SERVER_ENABLE_JOB_EXECUTION": "false", **self.env}
        with open(self.log, "ab") as log:
            self.process = subprocess.Popen(
                command, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True
            )
        deadline = time.monotonic() + timeout
        while not healthy(self.url):
            if self.process.poll() is not None:
                raise ServerError(f"the MLflow server exited at start-up:\n{self.tail()}")
            if time.monotonic() > deadline:
                self.kill()
                raise ServerError(f"the MLflow server did not answer within {timeout:.0f} s:\n{self.tail()}")
            time.sleep(0.1)

    def tail(self, lines: int = 15) -> str:
        try:
            return "\n".join(self.log.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return "(no log)"

    def stop(self, timeout: float = 15.0) -> None:
        """SIGTERM to the server and its workers, SIGKILL after ``timeout``."""
        if self.process is None:
            return
        stop_group(self.process.pid, timeout)
        self.process.wait()
        self.process = None

    def kill(self) -> None:
        """SIGKILL to the server and its workers at once (a crash, as the restart tests need)."""
        if self.process is None:
            return
        _signal_group(self.process.pid, signal.SIGKILL)
        self.process.wait()
        self.process = None


def _signal_group(pid: int, sig: signal.Signals) -> bool:
    try:
        os.killpg(pid, sig)
    except ProcessLookupError:
        return False
    return True


def _group_alive(pid: int) -> bool:
    return _signal_group(pid, 0)


def stop_group(pid: int, timeout: float = 15.0) -> None:
    """Stop the process group led by ``pid`` (the server started it): SIGTERM, SIGKILL after ``timeout``."""
    if not _signal_group(pid, signal.SIGTERM):
        return
    deadline = time.monotonic() + timeout
    while _group_alive(pid) and time.monotonic() < deadline:
        with contextlib.suppress(ChildProcessError):  # reap the leader when it is this process's child
            os.waitpid(pid, os.WNOHANG)
        time.sleep(0.05)
    _signal_group(pid, signal.SIGKILL)
