"""The full-state BabyAI expert: its plans, its traces, and the bolt rbp learn-bolt learns from them."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("rbp_babyai")

from rbp_babyai.env import make
from rbp_learn.babyai_expert import FORWARD, TOGGLE, expert_episode, main, plan_to_box
from rbplatform.cli import main as rbp
from rbplatform.learning import read_traces
from rbplatform.logic import DFA, shortest_difference

TRUE = "F(at_box & X opened_box)"
DOMAIN = "G(!(at_box & opened_box) & (!at_box -> WX !opened_box))"


def test_the_plan_faces_a_box_and_the_episode_is_the_goal_at_its_end() -> None:
    env = make("BabyAI-GoToRedBall-v0").envs[0]
    done = 0
    for seed in range(20):
        env.reset(seed=seed)
        plan = plan_to_box(env.unwrapped)
        trace = expert_episode(env, seed)
        if trace is None:
            continue
        done += 1
        assert plan and len(trace) == len(plan) + 1
        assert trace[-2:] == [["at_box"], ["opened_box"]]
        assert all(step == [] for step in trace[:-2])  # the shortest way faces no other box on the way
        front = env.unwrapped.grid.get(*env.unwrapped.front_pos)
        assert front is None  # the toggle opened the box, which held nothing, and it is gone
    assert done >= 15


def test_a_plan_never_moves_through_objects() -> None:
    env = make("BabyAI-GoToRedBall-v0").envs[0]
    env.reset(seed=3)
    for action in plan_to_box(env.unwrapped):
        u = env.unwrapped
        if action == FORWARD:
            ahead = u.grid.get(*u.front_pos)
            assert ahead is None or ahead.can_overlap()
        _, _, terminated, _, _ = env.step(action)
        assert not terminated  # it never faces the red ball, which would end the episode
    assert env.unwrapped.grid.get(*env.unwrapped.front_pos).type == "box"
    assert env.unwrapped.actions.toggle == TOGGLE


def test_a_bolt_learned_from_the_expert_differs_from_the_true_one_only_at_step_one(tmp_path, capsys) -> None:
    expert = tmp_path / "expert.jsonl"
    assert main(["--episodes", "40", "--out", str(expert)]) == 0
    assert "expert traces" in capsys.readouterr().out
    assert all(t.label for t in read_traces(expert))
    learned = tmp_path / "learned.json"
    args = ["--atoms", "at_box,opened_box", "--goal-at-end", "--domain", DOMAIN, "--compare", TRUE]
    assert rbp(["learn-bolt", str(expert), *args, "--out", str(learned)]) == 0
    record = json.loads(learned.read_text())
    # the expert always acts before it faces a box; a learner that opens the box it faces at reset
    # satisfies the learned bolt ("a box opened") but not the true one (the reset is no step of a trace)
    assert record["comparison"]["trace"] == [["opened_box"]]
    dfa = DFA.from_dict(record)
    assert shortest_difference(dfa, TRUE, f"{DOMAIN} & !opened_box") is None


def test_the_preset_installs_the_learned_dfa_on_the_cnn_learner() -> None:
    from rbplatform.train.configs import compose, group_options

    assert "learned_open_box" in group_options("experiment")
    cfg = compose(["experiment=learned_open_box"])
    shipped = "pkg://rbp_learn/data/learned_open_box.json"  # the DFA the preset's comment says how to learn
    assert [dict(s) for s in cfg.bolt.specs] == [{"name": "open_box", "dfa": shipped}]
    assert cfg.env.id == "BabyAI-GoToRedBall-v0" and cfg.agent.plugin == "minigrid"
    from rbplatform.train.config import resolve
    from rbplatform.train.setup import build_setup

    (bolt,) = build_setup(resolve(cfg)).bolts
    assert bolt.atoms == ("at_box", "opened_box") and bolt.rules[0].source == shipped
    assert bolt.rules[0].dfa.extra["provenance"]["algorithm"] == "rpni"
