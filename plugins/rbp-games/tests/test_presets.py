"""rbp-games' presets compose, build their bolts and agent, and the English bolts read as the formulas."""

from __future__ import annotations

import pytest

from rbp_games.translator import GamesTranslator
from rbplatform.bolt_specs import BoltContext, build_bolts
from rbplatform.logic import equivalent
from rbplatform.train.config import resolve
from rbplatform.train.configs import compose, group_options
from rbplatform.train.setup import build_setup, build_trainee

EXPERIMENTS = (
    "breakout_columns",
    "breakout_columns_4x4",
    "breakout_columns_rl",
    "breakout_rows",
    "sapientino_strict",
    "sapientino_relaxed",
    "sapientino_twice",
    "sapientino_differential",
    "cocktail_party",
)


def _bolt(name: str, fluents: str):
    context = BoltContext(fluents, make_translator=GamesTranslator)
    (bolt,) = build_bolts(dict(compose([f"bolt={name}"]).bolt), context)
    return bolt


def test_every_preset_is_listed() -> None:
    assert set(EXPERIMENTS) <= set(group_options("experiment"))


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_preset_builds_its_bolt_and_agent(experiment: str) -> None:
    config = resolve(compose([f"experiment={experiment}", "env.num_envs=2", "algo.frames_per_batch=256"]))
    setup = build_setup(config)
    agent = build_trainee(config, setup)
    assert setup.bolts and agent.network.summary.startswith("mlp reads")


@pytest.mark.parametrize(
    ("english", "formula", "fluents"),
    [
        ("breakout_columns_en", "breakout_columns", "breakout"),
        ("sapientino_strict_en", "sapientino_strict", "sapientino"),
        ("sapientino_relaxed_en", "sapientino_relaxed", "sapientino"),
        ("cocktail_party_en", "cocktail_party", "cocktail_party"),
    ],
)
def test_the_english_bolt_is_the_papers_formula(english: str, formula: str, fluents: str) -> None:
    said, written = _bolt(english, fluents).rules[0], _bolt(formula, fluents).rules[0]
    assert said.sentence and equivalent(said.formula, written.formula)
