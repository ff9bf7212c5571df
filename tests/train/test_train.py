"""Real training runs: MLflow metrics and artifacts, resumption after a kill, learning, sweeps, errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from hydra.errors import MissingConfigException
from mlflow.tracking import MlflowClient

from rbplatform.errors import RbpError
from rbplatform.logic import parse
from rbplatform.train.app import run
from rbplatform.train.eval_app import main as evaluate_main
from rbplatform.train.policy_eval import evaluate_checkpoint

RBP_TRAIN = str(Path(sys.executable).with_name("rbp-train"))
ENV = {**os.environ, "MPLBACKEND": "Agg"}

# a few thousand frames of the template plugin's corridor: PPO learns it in seconds
CORRIDOR = [
    "env=corridor",
    "agent=mlp",
    "fluents=corridor",
    "algo.frames_per_batch=512",
    "algo.minibatch_size=128",
    "progress=false",
    "eval.episodes=16",
]
# "step back from blue to green once": the vanilla agent, walking straight to the end, never does
STEP_BACK = 'bolt.specs=[{name: back, formula: "F(at_blue & X at_green)"}]'


def only_run(uri: str, experiment: str = "rbplatform"):
    client = MlflowClient(uri)
    exp = client.get_experiment_by_name(experiment)
    runs = client.search_runs([exp.experiment_id])
    assert len(runs) == 1, [r.info.run_id for r in runs]
    return client, runs[0]


def artifact_paths(client: MlflowClient, run_id: str, path: str | None = None) -> set[str]:
    out: set[str] = set()
    for item in client.list_artifacts(run_id, path):
        out |= artifact_paths(client, run_id, item.path) if item.is_dir else {item.path}
    return out


def _steps(client, run_id, key):
    return [m.step for m in sorted(client.get_metric_history(run_id, key), key=lambda m: m.step)]


@pytest.mark.slow
def test_babyai_run_from_english_logs_metrics_and_artifacts(make_cfg, store, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = make_cfg(
        "algo.total_frames=2048",
        "algo.frames_per_batch=1024",
        "env.num_envs=8",
        "progress=false",
        "eval.episodes=4",
        "eval.gif_episodes=1",
        "translator=cfg",
        "bolt.specs=[{name: box, sentence: 'go to a box'}]",
        "agent.options.memory=16",  # the recurrent path too: chunked minibatches, the primed evaluation env
    )
    evaluation = run(cfg)
    client, r = only_run(store)
    assert r.info.status == "FINISHED"
    metrics = set(r.data.metrics)
    for key in (
        "train/fps",
        "train/episode_return",
        "train/success_rate",
        "train/bolt_satisfaction",
        "train/bolt_box_satisfaction",
        "train/bolt_reward",
        "train/loss_objective",
        "train/loss_critic",
        "train/loss_entropy",
        "train/explained_variance",
        "train/lr",
        "train/bolt_box_possible",
        "eval/success_rate",
        "eval/success_rate_ci_low",
        "eval/bolt_box_satisfaction",
        "eval/bolt_box_satisfaction_ci_high",
    ):
        assert key in metrics, key
    assert _steps(client, r.info.run_id, "train/fps") == [1024, 2048]  # per batch, step = frames
    assert evaluation["eval/episodes"] == 4
    assert r.data.params["algo.total_frames"] == "2048"
    assert r.data.params["bolt.specs.0.sentence"] == "go to a box"
    assert r.data.tags["rbp.plugin.envs.babyai"].startswith("rbp-babyai==")
    assert r.data.tags["rbp.plugin.translators.cfg"].startswith("rbp-cfg==")
    assert "rbp.git_commit" in r.data.tags
    paths = artifact_paths(client, r.info.run_id)
    for path in (
        "config.yaml",
        "bolts/box/translation.json",
        "bolts/box/rule0_dfa.svg",
        "learning_curve.png",
        "eval.gif",
        "checkpoints/last.pt",
    ):
        assert path in paths, (path, paths)
    local = Path(client.download_artifacts(r.info.run_id, "bolts/box/translation.json", str(tmp_path)))
    record = json.loads(local.read_text())
    rule = record["rules"][0]
    assert rule["sentence"] == "go to a box"
    assert parse(rule["formula"]) == parse("F at_box")
    assert rule["derivation"], rule


def _wait_for_checkpoint(path: Path, proc: subprocess.Popen, update: int, timeout: float = 120) -> None:
    start = time.time()
    while time.time() - start < timeout:
        if proc.poll() is not None:
            raise AssertionError(f"rbp-train ended early:\n{proc.stderr.read()}")
        if path.is_file():
            try:
                if torch.load(path, weights_only=False)["update"] >= update:
                    return
            except Exception:  # being replaced right now
                pass
        time.sleep(0.2)
    raise AssertionError("no checkpoint in time")


@pytest.mark.slow
def test_killed_run_resumes_into_the_same_mlflow_run(store, tmp_path):
    """From the template plugin's own preset (its configs found through rbplatform.configs)."""
    out = tmp_path / "run"
    args = [
        RBP_TRAIN,
        "experiment=corridor_back",
        "progress=false",
        f"logger.tracking_uri={store}",
        f"hydra.run.dir={out}",
        "algo.total_frames=5120000",
        "checkpoint.every=2",
        "eval.episodes=4",
    ]
    proc = subprocess.Popen(
        args, cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    last = out / "checkpoints" / "last.pt"
    try:
        _wait_for_checkpoint(last, proc, update=2)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    state = torch.load(last, weights_only=False)
    client, r = only_run(store, "corridor_back")
    assert r.info.status == "RUNNING"  # killed: nobody closed it
    logged = _steps(client, r.info.run_id, "train/fps")
    # MLflow has every batch up to the checkpoint, except those a kill between the checkpoint's save and
    # its flush kept back; the checkpoint carries those
    pending = [s for k, _, _, s in state["pending_metrics"] if k == "train/fps"]
    assert sorted(set(logged) | set(pending)) == [512 * (i + 1) for i in range(state["update"])]

    final = state["frames"] + 3 * 512
    done = subprocess.run(
        [RBP_TRAIN, f"resume={out}", f"algo.total_frames={final}", "progress=false"],
        cwd=tmp_path,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "(resumed)" in done.stdout
    client, r = only_run(store, "corridor_back")  # still one run
    assert r.info.status == "FINISHED"
    steps = _steps(client, r.info.run_id, "train/fps")
    assert steps == [512 * (i + 1) for i in range(final // 512)]  # no gap, no duplicate
    assert _steps(client, r.info.run_id, "train/bolt_back_satisfaction")[-1] == final
    assert client.get_metric_history(r.info.run_id, "eval/success_rate")[0].step == final


def _train_eval(make_cfg, tmp_path, *overrides):
    cfg = make_cfg(*CORRIDOR, STEP_BACK, "algo.total_frames=6144", "seed=3", "eval.greedy=true", *overrides)
    return run(cfg)


def test_bolt_satisfaction_rises_well_above_the_vanilla_agents(make_cfg, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # the vanilla agent sees the same automaton state but earns no bolt reward
    vanilla = _train_eval(make_cfg, tmp_path, "bolt.reward=0.0", "logger.experiment_name=vanilla")
    bolted = _train_eval(make_cfg, tmp_path, "bolt.reward=1.0", "logger.experiment_name=bolted")
    assert vanilla["eval/success_rate"] == 1.0 and bolted["eval/success_rate"] == 1.0
    assert vanilla["eval/bolt_back_satisfaction"] <= 0.2
    assert bolted["eval/bolt_back_satisfaction"] >= 0.9


def test_evaluation_observes_bolts_the_policy_was_not_trained_with(make_cfg, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _train_eval(make_cfg, tmp_path, "bolt.reward=1.0", "eval.episodes=0")
    alone = evaluate_checkpoint(tmp_path, 32, greedy=False, seed=5)
    again = {"name": "again", "formula": "F(at_blue & X at_green)"}  # the trained bolt, observed
    never = {"name": "never", "formula": "G !at_green"}  # every corridor walk crosses green
    observed = evaluate_checkpoint(tmp_path, 32, greedy=False, seed=5, observe=[again, never])
    m, m_alone = observed.metrics(), alone.metrics()
    assert observed.bolt_names == ["back", "again", "never"] and observed.observed == 2
    # observing pays nothing and ends nothing, and the policy reads only its own automaton:
    # the same episodes, and the observed copy of the trained bolt is satisfied exactly when it is
    seen, played = observed.episodes, alone.episodes
    assert (seen.success == played.success).all() and (seen.length == played.length).all()
    assert (seen.bolt_satisfied[:, 1] == seen.bolt_satisfied[:, 0]).all()
    assert m["eval/bolt_back_satisfaction"] == m_alone["eval/bolt_back_satisfaction"] >= 0.9
    assert m["eval/bolt_satisfaction"] == m_alone["eval/bolt_satisfaction"]  # over its own bolts only
    assert m["eval/bolt_never_satisfaction"] == 0.0
    assert (
        evaluate_main([str(tmp_path), "--episodes", "8", "--observe", "{name: never, formula: G !at_green}"])
        == 0
    )
    assert "bolt_never_satisfaction" in capsys.readouterr().out
    assert evaluate_main([str(tmp_path), "--observe", "{name: x, formula: F at_green, reward: 1}"]) == 2
    assert "an observed bolt pays nothing" in capsys.readouterr().err
    assert evaluate_main([str(tmp_path), "--observe", "{name: x, formula: F at_purple}"]) == 2
    assert "at_purple" in capsys.readouterr().err


@pytest.mark.slow
def test_a_joblib_sweep_groups_runs_under_a_parent(store, tmp_path):
    """Two jobs in joblib's worker processes, each composing the template plugin's preset."""
    done = subprocess.run(
        [
            RBP_TRAIN,
            "-m",
            "experiment=corridor_back",
            "progress=false",
            "algo.total_frames=1024",
            "eval.episodes=0",
            "seed=1,2",
            "hydra/launcher=joblib",
            "hydra.launcher.n_jobs=2",
            f"logger.tracking_uri={store}",
            f"hydra.sweep.dir={tmp_path / 'sweep'}",
        ],
        cwd=tmp_path,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    client = MlflowClient(store)
    exp = client.get_experiment_by_name("corridor_back")
    runs = client.search_runs([exp.experiment_id])
    parents = [r for r in runs if r.data.tags.get("rbp.role") == "sweep"]
    children = [r for r in runs if r.data.tags.get("rbp.role") != "sweep"]
    assert len(parents) == 1 and len(children) == 2
    assert {r.data.params["seed"] for r in children} == {"1", "2"}
    for child in children:
        assert child.data.tags["mlflow.parentRunId"] == parents[0].info.run_id
        assert child.data.tags["rbp.sweep"] == parents[0].data.tags["rbp.sweep"]
        assert child.info.status == "FINISHED"
        assert (child.data.params["env.plugin"], child.data.params["bolt.specs.0.name"]) == (
            "corridor",
            "back",
        )


BAD_CONFIGS = [
    (["env.plugin=nope"], "no plugin named 'nope' in group 'rbplatform.envs'"),
    (
        ["agent.plugin=mpl"],
        "no plugin named 'mpl' in group 'rbplatform.agents'; did you mean 'mlp'? "
        "(available: babyai, minigrid, mlp)",
    ),
    (["algo.total_frames=-5"], "algo.total_frames=-5: must be a whole number of at least 1"),
    (["algo.total_frames=0"], "algo.total_frames=0: must be a whole number of at least 1"),
    (["algo.frames_per_batch=0"], "algo.frames_per_batch=0: must be a whole number of at least 1"),
    (["algo.lr=-0.001"], "algo.lr=-0.001: must be a number greater than 0"),
    (["algo.lr=0"], "algo.lr=0.0: must be a number greater than 0"),
    (["algo.minibatch_size=0"], "algo.minibatch_size=0: must be a whole number of at least 1"),
    (["algo.minibatch_size=1024"], "algo.minibatch_size=1024: must divide algo.frames_per_batch=512"),
    (["algo.minibatch_size=300"], "algo.minibatch_size=300: must divide algo.frames_per_batch=512"),
    (["algo.epochs=0"], "algo.epochs=0: must be a whole number of at least 1"),
    (["algo.gamma=1.5"], "algo.gamma=1.5: must be between 0 and 1"),
    (["algo.gae_lambda=-0.1"], "algo.gae_lambda=-0.1: must be between 0 and 1"),
    (["algo.loss_critic_type=l3"], "algo.loss_critic_type='l3': must be one of l1, l2, smooth_l1"),
    (["algo.collector_workers=3"], "algo.collector_workers=3: must divide env.num_envs=8"),
    (["env.num_envs=0"], "env.num_envs=0: must be a whole number of at least 1"),
    (["env.num_envs=3"], "algo.frames_per_batch=512: must be a multiple of env.num_envs=3"),
    (["device=gpu"], "device='gpu': not a torch device"),
    (["device=cuda:99"], "device='cuda:99': "),
    (["threads=0"], "threads=0: must be a whole number of at least 1"),
    (["update_threads=0"], "update_threads=0: must be 'auto' or a whole number of at least 1"),
    (["update_threads=many"], "update_threads='many': must be 'auto' or a whole number of at least 1"),
    (["checkpoint.every=0"], "checkpoint.every=0: must be a whole number of at least 1"),
    (["eval.episodes=-1"], "eval.episodes=-1: must be 0 or more"),
    (["resume=/no/such/run"], "no checkpoint at /no/such/run"),
    (["bolt.specs=[{name: b}]"], "bolt 'b' (bolt.specs[0]): give either a sentence (English) or a formula"),
    (["bolt.specs=[{name: b, formula: 'F a', colour: red}]"], "unknown keys ['colour']"),
    (["bolt.specs=[{name: b, formula: 'F(at_red'}]"], "bolt 'b' (bolt.specs[0]): formula 'F(at_red'"),
    (["bolt.specs=[{name: b, formula: 'F at_nowhere'}]"], "unknown fluent 'at_nowhere'"),
    (["bolt.specs=[{name: b, sentence: 'fly to the moon'}]"], "bolt 'b' (bolt.specs[0]): "),
    (["bolt.specs=[{name: b, formula: F at_red}]", "bolt.plugin=nope"], "no plugin named 'nope' in group"),
    (["bolt.reward_mode=often", "bolt.specs=[{name: b, formula: F at_red}]"], "unknown reward mode 'often'"),
    (
        ["env=babyai", "fluents=babyai", "agent=babyai", "agent.options.memory=8", "algo.recurrence=7"],
        "algo.recurrence=7 must divide the steps per environment in a batch (32)",
    ),
    (
        ["agent.options.hidden=-3"],
        "agent.options={'hidden': -3, 'layers': 2, 'in_keys': None, 'as_float': []}: the 'mlp' agent",
    ),
    (["algo.total_frames=???"], "missing value for algo.total_frames"),
]


@pytest.mark.parametrize(("overrides", "message"), BAD_CONFIGS, ids=[" ".join(o) for o, _ in BAD_CONFIGS])
def test_a_bad_config_is_one_clear_message_and_no_mlflow_run(
    make_cfg, store, tmp_path, monkeypatch, overrides, message
):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RbpError) as err:
        run(make_cfg(*CORRIDOR, *overrides))
    assert message in str(err.value).splitlines()[0]  # (a formula or sentence then shows where, with a caret)
    if (tmp_path / "mlruns.db").exists():
        client = MlflowClient(store)
        assert not client.search_runs([e.experiment_id for e in client.search_experiments()])


@pytest.mark.parametrize(
    ("override", "message"),
    [("algo.lr=fast", "Value 'fast' of type 'str' could not be converted to Float"), ("algo.lrr=1", "lrr")],
)
def test_a_wrong_type_or_key_is_refused_while_composing(make_cfg, override, message):
    with pytest.raises(Exception) as err:  # Hydra's own error, before rbp-train runs
        make_cfg(*CORRIDOR, override)
    assert message in f"{err.value} {err.value.__cause__}"


def test_unknown_group_option_names_the_options(make_cfg):
    with pytest.raises(MissingConfigException) as err:
        make_cfg("env=nope")
    assert "Could not find 'env/nope'" in str(err.value)


def test_command_line_error_is_one_line_without_traceback_or_run(tmp_path):
    """What a person sees (the messages of every bad value are checked in-process above)."""
    done = subprocess.run(
        [RBP_TRAIN, *CORRIDOR, "algo.total_frames=-5", f"logger.tracking_uri=sqlite:///{tmp_path}/m.db"],
        cwd=tmp_path,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "rbp-train: error: algo.total_frames=-5: must be a whole number of at least 1"
    ]
    assert not (tmp_path / "m.db").exists()  # nothing written: no MLflow store, no empty run
    assert not (tmp_path / "outputs").exists() or not any((tmp_path / "outputs").rglob("*.pt"))


def test_collector_worker_processes_train_on_the_whole_batch(make_cfg, tmp_path):
    """``algo.collector_workers=2``: torchrl's MultiSyncCollector, each worker half the environments."""
    from rbplatform.train.config import resolve
    from rbplatform.train.ppo import train

    cfg = resolve(make_cfg(*CORRIDOR, "algo.total_frames=1024", "algo.collector_workers=2", "env.num_envs=4"))
    result = train(cfg, tmp_path, progress=False)
    assert result.frames == 1024 and result.updates == 2 and result.episodes > 0
    assert [round(h["frames"]) for h in result.history] == [512, 1024]
