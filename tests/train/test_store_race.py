"""Runs started at the same moment into one store: each gets its run, none fails on the tables or on
making the experiment another run is making."""

from __future__ import annotations

import subprocess
import sys
import time

from mlflow.tracking import MlflowClient

from rbplatform.train.tracking import experiment_id

OPEN = """
import sys, time
from pathlib import Path
from rbplatform.train.tracking import Tracker
go = Path(sys.argv[2])
while not go.exists():
    time.sleep(0.005)
Tracker(sys.argv[1], "race").end()
"""


def test_four_runs_starting_at_once_into_a_new_store_all_get_their_run(tmp_path):
    uri = f"sqlite:///{tmp_path / 'mlruns.db'}"
    go = tmp_path / "go"
    procs = [
        subprocess.Popen([sys.executable, "-c", OPEN, uri, str(go)], stderr=subprocess.PIPE, text=True)
        for _ in range(4)
    ]
    time.sleep(6)  # every process has imported MLflow and waits for the signal
    go.touch()
    errors = [p.communicate(timeout=120)[1] for p in procs]
    assert [p.returncode for p in procs] == [0] * 4, errors
    client = MlflowClient(uri)
    assert len(client.search_runs([client.get_experiment_by_name("race").experiment_id])) == 4


def test_an_experiment_made_by_another_run_between_lookup_and_creation_is_used(tmp_path):
    """The window the four runs above race through, opened on purpose: another process creates the
    experiment after this one found none and before it creates it."""
    uri = f"sqlite:///{tmp_path / 'mlruns.db'}"
    other = MlflowClient(uri)
    made = other.create_experiment("race")
    client = MlflowClient(uri)
    lookup = client.get_experiment_by_name
    calls = []

    def stale_first_lookup(name: str):
        calls.append(name)
        return None if len(calls) == 1 else lookup(name)

    client.get_experiment_by_name = stale_first_lookup
    assert experiment_id(client, "race") == made
    assert len(calls) == 2
