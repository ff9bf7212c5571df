"""``bolt.shield=true`` through rbp-train: the trained and evaluated policies never violate the bolt."""

from __future__ import annotations

import pytest
from mlflow.tracking import MlflowClient

from rbplatform.errors import RbpError
from rbplatform.train.app import run

CORRIDOR = [
    "env=corridor",
    "agent=mlp",
    "fluents=corridor",
    "algo.frames_per_batch=256",
    "algo.minibatch_size=64",
    "algo.total_frames=512",
    "progress=false",
    "eval.episodes=16",
    "logger.experiment_name=shield",
]
# the mission (the corridor's end, past the blue cells) against a bolt that forbids blue
NEVER_BLUE = 'bolt.specs=[{name: safe, formula: "G !at_blue", reward: 0.0}]'


def test_a_shielded_run_never_enters_the_forbidden_cells(make_cfg, store, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run(make_cfg(*CORRIDOR, NEVER_BLUE, "bolt.violation=-1.0", "bolt.shield=true"))
    client = MlflowClient(store)
    (r,) = client.search_runs([client.get_experiment_by_name("shield").experiment_id])
    assert r.data.params["bolt.shield"] == "True"
    assert r.data.metrics["eval/bolt_safe_satisfaction"] == 1.0  # every evaluation episode stayed off blue
    history = client.get_metric_history(r.info.run_id, "train/bolt_safe_satisfaction")
    assert history and all(m.value == 1.0 for m in history)  # and so did every training episode


def test_a_shield_without_bolts_is_refused_before_the_run(make_cfg, store, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RbpError, match=r"^bolt.shield=true: there is no bolt to shield"):
        run(make_cfg(*CORRIDOR, "bolt.shield=true"))
    client = MlflowClient(store)
    assert not client.search_runs([e.experiment_id for e in client.search_experiments()])
