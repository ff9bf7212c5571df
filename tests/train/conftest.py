"""Fixtures for training tests: composed configs and a temporary MLflow SQLite store."""

from __future__ import annotations

import pytest

from rbplatform.train.configs import compose


@pytest.fixture
def store(tmp_path, new_store):
    """A fresh, empty MLflow SQLite store in a temporary folder: its tracking URI."""
    return new_store(tmp_path / "mlruns.db")


@pytest.fixture
def make_cfg(store):
    """``make_cfg(*overrides)``: the composed config, logging to the temporary store."""

    def make(*overrides: str):
        return compose([f"logger.tracking_uri={store}", *overrides])

    return make
