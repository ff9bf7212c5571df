"""``algo=sarsa`` on a game: tabular Sarsa(λ) learns a small Sapientino bolt that random play rarely meets."""

from __future__ import annotations

import numpy as np

from rbplatform.train import sarsa
from rbplatform.train.config import resolve
from rbplatform.train.configs import compose
from rbplatform.train.setup import build_setup

# bip on a red cell, later on a green one, within 60 steps (the relaxed bolt with two colours)
RED_THEN_GREEN = [
    "experiment=sapientino_relaxed",
    "algo=sarsa",
    'bolt.specs=[{name: rg, formula: "<true*; red & bip; true*; green & bip>true"}]',
    "bolt.reward=10",
    "env.options.max_steps=60",
    "algo.epsilon=0.1",
    "algo.total_frames=40960",
    "eval.greedy=true",
    "progress=false",
]


def test_sarsa_learns_a_sapientino_bolt_within_a_bounded_budget(tmp_path):
    cfg = resolve(compose(RED_THEN_GREEN))
    setup = build_setup(cfg)
    result = sarsa.train(cfg, tmp_path, setup=setup, progress=False)
    untrained = sarsa.SarsaResult(0, 0, np.zeros_like(result.q), result.index)  # random ties: random play
    before = sarsa.evaluate(cfg, setup, untrained, 64, seed=3)["eval/bolt_satisfaction"]
    after = sarsa.evaluate(cfg, setup, result, 64, seed=3)["eval/bolt_satisfaction"]
    assert before <= 0.5 and after >= 0.9, (before, after)
    assert result.index.keys == ("x", "y", "beep", "color", "automaton_state")
