"""The tracking server: PostgreSQL as MLflow's backend store and the MLflow server, in one folder.

folder/postgres/      the cluster (data/, postgres.log, password)
folder/artifacts/     the artifact root the server serves (``--artifacts-destination``)
folder/mlflow.log     the server's log
folder/server.json    what runs now: ports and process ids (for ``stop`` and ``status``)
"""

from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path
from typing import Any

from rbplatform.server.mlflow_server import MlflowServer, check_port, free_port, healthy, stop_group
from rbplatform.server.postgres import Postgres, ServerError

DATABASE = "mlflow"


class TrackingServer:
    """Start, stop and restart the pair; ``url`` is what ``logger.tracking_uri`` takes."""

    def __init__(self, folder: str | Path, port: int = 5000, workers: int = 2):
        self.folder = Path(folder).absolute()
        self.state_file = self.folder / "server.json"
        self.postgres = Postgres(self.folder / "postgres")
        self.requested_port = port
        self.workers = workers
        self.mlflow: MlflowServer | None = None

    @property
    def url(self) -> str:
        if self.mlflow is None:
            raise ServerError("the tracking server is not started")
        return self.mlflow.url

    def start(self) -> str:
        """Initialise (first time) and start PostgreSQL, then the MLflow server; the tracking URI."""
        if importlib.util.find_spec("psycopg2") is None:
            raise ServerError("psycopg2 is not installed: pip install 'rbplatform[server]'")
        state = self.read_state()
        if state and healthy(state["url"]):
            raise ServerError(f"a tracking server from {self.folder} already runs at {state['url']}")
        if self.requested_port:
            check_port(self.requested_port)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.postgres.init()
        self.postgres.stop()  # left running by a crash: its port is unknown
        self.postgres.start(free_port())
        try:
            self.postgres.create_database(DATABASE)
            self.mlflow = MlflowServer(
                self.postgres.uri(DATABASE),
                self.folder / "artifacts",
                self.requested_port or free_port(),
                self.folder / "mlflow.log",
                env={"PGPASSWORD": self.postgres.password},
                workers=self.workers,
            )
            self.mlflow.start()
        except BaseException:
            self.postgres.stop()
            raise
        self._write_state()
        return self.url

    def restart_mlflow(self, crash: bool = False) -> None:
        """Stop the MLflow server (``crash``: SIGKILL) and start it again on the same port."""
        assert self.mlflow is not None, "not started"
        if crash:
            self.mlflow.kill()
        else:
            self.mlflow.stop()
        self.mlflow.start()
        self._write_state()

    def stop(self) -> None:
        """Stop the MLflow server, then PostgreSQL (also when another process started them)."""
        if self.mlflow is not None:
            self.mlflow.stop()
            self.mlflow = None
        else:
            state = self.read_state()
            if state and state.get("mlflow_pid"):
                stop_group(int(state["mlflow_pid"]))
        self.postgres.stop()
        self.state_file.unlink(missing_ok=True)

    def status(self) -> dict[str, Any]:
        state = self.read_state() or {}
        url = state.get("url")
        return {
            "folder": str(self.folder),
            "url": url,
            "mlflow": bool(url) and healthy(url),
            "postgres": self.postgres.running(),
            "postgres_port": state.get("postgres_port"),
        }

    def read_state(self) -> dict[str, Any] | None:
        try:
            return json.loads(self.state_file.read_text())
        except (OSError, ValueError):
            return None

    def _write_state(self) -> None:
        assert self.mlflow is not None and self.mlflow.process is not None
        state = {
            "url": self.url,
            "mlflow_pid": self.mlflow.process.pid,
            "postgres_port": self.postgres.port,
            "backend_store_uri": self.postgres.uri(DATABASE),
            "artifacts": str(self.mlflow.artifacts),
            "pid": os.getpid(),
        }
        self.state_file.write_text(json.dumps(state, indent=2) + "\n")
