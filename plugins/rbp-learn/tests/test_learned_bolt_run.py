"""A learned bolt end to end on the template plugin's corridor: learned from traces, installed through
``bolt.specs`` (``dfa: FILE``), trained for two batches with its provenance in MLflow, and the trained
policy's episodes recorded as a trace file by ``rbp-eval --record``."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

from mlflow.tracking import MlflowClient

from rbplatform.cli import main as rbp
from rbplatform.learning import read_traces, trace_line
from rbplatform.logic import compile_dfa, equivalent, load_dfa
from rbplatform.train.app import run
from rbplatform.train.configs import compose
from rbplatform.train.eval_app import main as rbp_eval

BACK = "F(at_blue & X at_green)"  # step back from blue to green once
CORRIDOR_MOVES = "G !(at_blue & at_green)"


def _labelled_traces(path: Path) -> Path:
    """Every trace of up to 4 steps over one colour at a time, labelled by BACK."""
    target = compile_dfa(BACK)
    steps = [[], ["at_blue"], ["at_green"]]
    words = [w for k in range(5) for w in itertools.product(steps, repeat=k)]
    path.write_text("".join(trace_line(w, target.accepts([set(s) for s in w])) + "\n" for w in words))
    return path


def test_a_learned_bolt_trains_and_its_policy_records_traces(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    _labelled_traces(tmp_path / "traces.jsonl")
    assert rbp(["learn-bolt", "traces.jsonl", "--domain", CORRIDOR_MOVES, "--out", "back.json"]) == 0
    assert equivalent(load_dfa("back.json"), BACK, CORRIDOR_MOVES)
    uri = f"sqlite:///{tmp_path / 'mlruns.db'}"
    cfg = compose(
        [
            f"logger.tracking_uri={uri}",
            "env=corridor",
            "agent=mlp",
            "fluents=corridor",
            "algo.frames_per_batch=512",
            "algo.minibatch_size=128",
            "algo.total_frames=1024",
            "progress=false",
            "eval.episodes=0",
            "bolt.specs=[{name: back, dfa: back.json}]",  # relative: read from where the run started
        ]
    )
    run(cfg)
    client = MlflowClient(uri)
    (r,) = client.search_runs([client.get_experiment_by_name("rbplatform").experiment_id])
    assert r.info.status == "FINISHED" and "train/bolt_back_satisfaction" in r.data.metrics
    local = client.download_artifacts(r.info.run_id, "bolts/back/translation.json", str(tmp_path))
    (rule,) = json.loads(Path(local).read_text())["rules"]
    assert rule["formula"] == "<dfa from back.json>" and rule["source"] == str(tmp_path / "back.json")
    assert rule["provenance"]["provenance"]["algorithm"] == "rpni"
    assert rule["provenance"]["provenance"]["traces"] == 121 and "learn_seconds" in rule["provenance"]
    assert {"bolts/back/rule0_dfa.dot", "bolts/back/rule0_dfa.svg"} <= {
        a.path for a in client.list_artifacts(r.info.run_id, "bolts/back")
    }

    observe = '{name: goal, formula: "F at_end"}'
    assert rbp_eval([str(tmp_path), "--episodes", "16", "--observe", observe, "--record", "rec.jsonl"]) == 0
    assert "traces: rec.jsonl (16 episodes)" in capsys.readouterr().out
    recorded = read_traces("rec.jsonl")
    assert len(recorded) == 16
    for trace in recorded:
        assert trace.atoms <= {"at_blue", "at_end", "at_green"}
        # the corridor succeeds exactly when it reaches its end, and the episode ends there
        assert trace.label == ("at_end" in trace.steps[-1])
