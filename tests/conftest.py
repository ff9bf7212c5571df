"""Shared test set-up: one torch thread per process (two threads on two cores is far slower), and MLflow
stores copied from one migrated template (making an SQLite store's tables takes seconds, a copy does not).
"""

import os
import shutil
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest
import torch

torch.set_num_threads(1)


@pytest.fixture(scope="session")
def _migrated_store(tmp_path_factory) -> Path:
    """An empty MLflow SQLite store whose tables MLflow made, once per test process."""
    from mlflow.tracking import MlflowClient

    path = tmp_path_factory.mktemp("mlflow-template") / "mlruns.db"
    MlflowClient(f"sqlite:///{path}").search_experiments()
    return path


@pytest.fixture(scope="session")
def new_store(_migrated_store) -> Callable[[Path], str]:
    """``new_store(path)``: a fresh, empty MLflow store at ``path`` (a copy of the template); its URI."""

    def make(path: Path) -> str:
        shutil.copyfile(_migrated_store, path)
        return f"sqlite:///{path}"

    return make
