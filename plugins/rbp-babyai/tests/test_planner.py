"""The automaton-guided planner on real BabyAI levels: its plans, run by minigrid itself, do what they say."""

from __future__ import annotations

import pytest

from rbp_babyai.env import _make_one
from rbp_babyai.planner import LevelModel, execute, main, solve_level
from rbplatform.logic import compile_dfa
from rbplatform.planning import plan

OPEN_BOX = "F(at_box & X opened_box)"


@pytest.mark.parametrize("seed", range(4))
def test_a_plan_for_the_bolt_and_the_mission_satisfies_both_when_minigrid_runs_it(seed):
    row = solve_level("BabyAI-GoToRedBall-v0", seed, OPEN_BOX, with_mission=True, max_nodes=100_000)
    assert row["feasible"] and row["satisfied"] and row["mission_success"], row


def test_a_safety_bolt_is_kept_all_the_way_to_the_mission():
    for seed in range(3):  # the red ball, never facing a box on the way
        row = solve_level("BabyAI-GoToRedBall-v0", seed, "G !at_box", with_mission=True, max_nodes=100_000)
        assert row["feasible"] and row["satisfied"] and row["mission_success"], row


def test_planning_leaves_the_level_as_it_was_and_plans_are_shortest():
    level = _make_one("BabyAI-PickupLoc-v0", {})
    level.reset(seed=1)
    model = LevelModel(level, ["carrying_object", "at_box", "opened_box"])
    before = model.key(), [type(c).__name__ if c else None for c in level.grid.grid]
    found = plan(model, "F carrying_object")
    assert (model.key(), [type(c).__name__ if c else None for c in level.grid.grid]) == before
    # nothing shorter: a plan one step shorter cannot exist within that depth
    assert plan(model, "F carrying_object", max_depth=len(found.actions) - 1) is None
    assert execute("BabyAI-PickupLoc-v0", 1, found.actions, compile_dfa("F carrying_object"))["satisfied"]


def test_an_impossible_goal_is_reported_infeasible_and_bad_input_is_one_line(capsys):
    row = solve_level("BabyAI-GoToRedBall-v0", 0, "F at_purple_door", with_mission=False, max_nodes=5_000)
    assert not row["feasible"]
    assert main(["--level", "BabyAI-GoToRedBal-v0", "--formula", OPEN_BOX, "--seeds", "1"]) == 2
    assert capsys.readouterr().err.startswith("rbp_babyai.planner: error: unknown BabyAI/MiniGrid level")
