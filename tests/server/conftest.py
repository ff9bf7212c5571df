"""One real tracking server per test process: PostgreSQL and the MLflow server, started once a session.

Skipped, with the reason, where Debian's postgresql or psycopg2 is missing (`make test` installs both).
"""

from __future__ import annotations

import importlib.util
import itertools
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from rbplatform.server import ServerError, TrackingServer
from rbplatform.server.postgres import find_bindir

RBP_TRAIN = str(Path(sys.executable).with_name("rbp-train"))
ENV = {**os.environ, "MPLBACKEND": "Agg"}


def _missing() -> str | None:
    if importlib.util.find_spec("psycopg2") is None:
        return "psycopg2 is not installed (pip install -e '.[server]')"
    try:
        find_bindir()
    except ServerError as exc:
        return str(exc)
    return None


@pytest.fixture(scope="session")
def tracking_server() -> Iterator[TrackingServer]:
    """A started :class:`TrackingServer` in a fresh folder (on free ports), stopped after the session."""
    reason = _missing()
    if reason:
        pytest.skip(reason)
    # not under pytest's tmp_path: its root is private to root, and PostgreSQL runs as 'postgres'
    folder = Path(tempfile.mkdtemp(prefix="rbp-server-"))
    folder.chmod(0o755)
    server = TrackingServer(folder, port=0)
    try:
        server.start()
        yield server
    finally:
        server.stop()
        shutil.rmtree(folder, ignore_errors=True)


_names = itertools.count()


@pytest.fixture
def experiment(request) -> str:
    """An experiment name of this test's own on the shared server."""
    return f"{request.node.name[:40]}-{os.getpid()}-{next(_names)}"
