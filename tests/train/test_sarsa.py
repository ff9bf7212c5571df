"""``algo=sarsa``: the traces, learning a bolt for real, the MLflow record, and bad options as one line."""

from __future__ import annotations

import numpy as np
import pytest
from mlflow.tracking import MlflowClient

from rbplatform.errors import RbpError
from rbplatform.train import sarsa
from rbplatform.train.app import run
from rbplatform.train.config import SarsaConfig, TrainConfig, resolve
from rbplatform.train.setup import build_setup

# the template plugin's corridor with "step back from blue to green once", which walking straight never does
CORRIDOR = [
    "env=corridor",
    "fluents=corridor",
    "algo=sarsa",
    "algo.frames_per_batch=512",
    "progress=false",
    "eval.episodes=32",
    "eval.greedy=true",
    'bolt.specs=[{name: back, formula: "F(at_blue & X at_green)"}]',
]


@pytest.mark.parametrize(("replacing", "expected"), [(True, 1.0), (False, 1.5)])
def test_a_revisited_entry_is_replaced_or_accumulated(replacing, expected):
    traces = sarsa.Traces(1, 4, replacing)
    traces.visit(np.array([5]))
    traces.value *= 0.5
    traces.visit(np.array([5]))
    flat = np.zeros(8)
    traces.update(flat, np.array([2.0]))  # one sub-environment: exactly Q += step·e
    assert flat[5] == pytest.approx(2.0 * expected) and not flat[np.arange(8) != 5].any()


def test_concurrent_updates_of_a_shared_entry_are_averaged():
    traces = sarsa.Traces(2, 3, True)
    traces.visit(np.array([1, 1]))
    traces.visit(np.array([2, 3]))
    flat = np.zeros(4)
    traces.update(flat, np.array([2.0, 4.0]))
    assert flat.tolist() == [0.0, 3.0, 2.0, 4.0]
    traces.clear(np.array([True, False]))
    flat[:] = 0
    traces.update(flat, np.array([2.0, 4.0]))
    assert flat.tolist() == [0.0, 4.0, 0.0, 4.0]


def test_the_state_is_every_discrete_observation_and_the_automaton(make_cfg):
    cfg = resolve(make_cfg(*CORRIDOR))
    env = build_setup(cfg).make_env(num_envs=2)
    index = sarsa.StateIndex.of(env.observation_spec, 1, None)
    assert index.keys == ("position", "automaton_state")
    td = env.reset()
    n_automaton = index.radices[1][0]
    assert index(td).tolist() == (td["position"] * n_automaton + td["automaton_state"][:, 0]).tolist()


def test_a_run_learns_the_bolt_and_logs_what_ppo_runs_log(make_cfg, store, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    evaluation = run(make_cfg(*CORRIDOR, "algo.total_frames=20480"))
    assert evaluation["eval/bolt_satisfaction"] >= 0.9, evaluation  # learning from nothing: rbp-games' tests
    client = MlflowClient(store)
    (r,) = client.search_runs([e.experiment_id for e in client.search_experiments()])
    metrics = r.data.metrics
    for key in ("train/episodes", "train/episode_return", "train/bolt_satisfaction", "train/epsilon",
                "train/fps", "eval/bolt_satisfaction"):  # fmt: skip
        assert key in metrics, key
    assert len(client.get_metric_history(r.info.run_id, "train/episodes")) == 40  # one point per 512 frames
    assert r.data.params["algo.name"] == "sarsa" and r.info.status == "FINISHED"
    assert "checkpoints/q_table.npz" in {a.path for a in client.list_artifacts(r.info.run_id, "checkpoints")}


def test_total_episodes_stops_the_run(make_cfg, tmp_path):
    cfg = resolve(make_cfg(*CORRIDOR, "algo.total_episodes=50", "env.num_envs=4", "algo.frames_per_batch=8"))
    result = sarsa.train(cfg, tmp_path, setup=build_setup(cfg), progress=False)
    assert 50 <= result.episodes < 50 + 4 * 2 and result.frames < cfg.algo.total_frames
    assert sum(len(e) for e in result.episode_log) == result.episodes


def test_a_saved_config_comes_back_as_sarsa(make_cfg):
    cfg = resolve(make_cfg(*CORRIDOR, "algo.traces=accumulating"))
    again = TrainConfig.from_dict(cfg.as_dict())
    assert isinstance(again.algo, SarsaConfig) and again.algo.traces == "accumulating"
    assert type(resolve(make_cfg("env=corridor", "fluents=corridor")).algo).__name__ == "PPOConfig"


BAD = [
    ("algo.traces=dutch", "algo.traces='dutch': must be one of replacing, accumulating"),
    ("algo.alpha=0", "algo.alpha=0.0: must be in (0, 1]"),
    ("algo.trace_decay=1.5", "algo.trace_decay=1.5: must be between 0 and 1"),
    ("algo.frames_per_batch=100", "algo.frames_per_batch=100: must be a multiple of env.num_envs=8"),
    ("algo.total_episodes=0", "algo.total_episodes=0: must be a whole number of at least 1, or null"),
    ("algo.in_keys=[nope]", "algo.in_keys=['nope']: no observation 'nope' (there are: "),
    ("algo.in_keys=[automaton_onehot]", "algo=sarsa: observation 'automaton_onehot' is torch.float32"),
    ("algo.max_table=10", "algo.max_table=10: the Q-table would have 48 entries (24 states: position (8)"),
]


@pytest.mark.parametrize(("override", "message"), BAD, ids=[o for o, _ in BAD])
def test_a_bad_option_is_one_clear_error_and_no_run(
    make_cfg, store, tmp_path, monkeypatch, override, message
):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RbpError) as err:
        run(make_cfg(*CORRIDOR, override))
    assert str(err.value).splitlines()[0].startswith(message), str(err.value)
    client = MlflowClient(store)
    assert not client.search_runs([e.experiment_id for e in client.search_experiments()])


def test_a_ppo_option_is_refused_while_composing(make_cfg):
    with pytest.raises(Exception) as err:
        make_cfg(*CORRIDOR, "algo.lr=0.1")
    assert "Key 'lr' not in 'SarsaConfig'" in f"{err.value} {err.value.__cause__}"


def test_actions_are_epsilon_greedy_with_random_ties():
    q = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    policy = sarsa.EpsilonGreedy(q, np.random.default_rng(0))
    ties = policy(np.zeros(3000, dtype=np.int64), 0.0)
    assert set(np.bincount(ties, minlength=3) > 800) == {True}
    assert (policy(np.ones(100, dtype=np.int64), 0.0) == 1).all()
    explored = policy(np.ones(3000, dtype=np.int64), 0.3)
    assert 0.15 < (explored != 1).mean() < 0.25  # ε·2/3 of the actions are not the greedy one
