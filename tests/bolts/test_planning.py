"""The product planner on a corridor world model: shortest plans, dead states avoided, episodes that end."""

from __future__ import annotations

import numpy as np
import pytest

from rbplatform.bolts import Bolt
from rbplatform.logic import compile_dfa
from rbplatform.planning import Outcome, PlanningError, follow, plan, search, stuck_report

COLOURS = ("red", "green", "blue", "yellow")  # cell i has COLOURS[i % 4], as in the corridor plugin


class Corridor:
    """A corridor of 8 cells with full state: the position; actions 0 left, 1 right."""

    n_actions = 2
    atoms = ("at_red", "at_green", "at_blue", "at_yellow", "at_end")

    def __init__(self, position: int = 0, length: int = 8):
        self.position, self.length = position, length

    def snapshot(self) -> int:
        return self.position

    def restore(self, snapshot: int) -> None:
        self.position = snapshot

    def step(self, action: int) -> np.ndarray:
        self.position = min(max(self.position + (1 if action else -1), 0), self.length - 1)
        here = COLOURS[self.position % 4]
        return np.array([a == f"at_{here}" for a in self.atoms[:4]] + [self.position == self.length - 1])

    def key(self) -> int:
        return self.position


def test_the_plan_is_a_shortest_one():
    found = plan(Corridor(), "F(at_blue & X at_green)")
    assert found.actions == (1, 1, 0)  # onto blue (cell 2), back onto green (cell 1)
    assert len(found.rule_states) == 3


def test_the_episodes_end_must_find_the_goal_held():
    """The mission (reaching the end) ends the episode: the step back must come before it."""
    found = plan(Corridor(), "F(at_blue & X at_green)", ends="F at_end")
    assert found.actions == (1, 1, 0) + (1,) * 6


def test_dead_states_are_never_entered_and_an_impossible_goal_is_none():
    assert plan(Corridor(), "G !at_blue & F at_end") is None  # every way to the end crosses blue
    assert plan(Corridor(position=1), "F at_yellow").actions == (1, 1)  # through blue (cell 2)
    assert plan(Corridor(position=1), "F at_yellow & G !at_blue") is None  # and there is no other way
    assert plan(Corridor(position=3), "F at_green & G !at_blue").actions == (1, 1)  # to cell 5, not 1


def test_bounds_and_the_model_left_as_it_was():
    model = Corridor(position=4)
    assert plan(model, "F(at_blue & X at_green)", max_depth=2) is None  # it needs 3 steps
    assert plan(model, "F(at_blue & X at_green)").actions == (0, 0, 0)  # yellow, blue, green (left first)
    assert model.position == 4
    assert plan(model, "at_yellow").actions == (0,)  # the first position after the first action
    assert plan(model, "F at_red", max_nodes=0) is None


def test_a_search_says_whether_no_plan_exists_or_it_gave_up():
    impossible = search(Corridor(), "G !at_blue & F at_end")
    assert impossible.plan is None and impossible.complete  # every reachable state was tried
    gave_up = search(Corridor(), "F at_end", max_nodes=3)
    assert gave_up.plan is None and not gave_up.complete and gave_up.expanded == 3
    within = search(Corridor(), "F at_end", max_depth=6)  # the end is 7 steps away
    assert within.plan is None and within.complete


def test_bolts_as_goals_and_atoms_the_model_does_not_ground():
    bolts = [Bolt([("F at_yellow", 1.0)], name="a"), Bolt([("F at_blue", 1.0), ("G !at_red", 0.0)], name="b")]
    assert plan(Corridor(position=1), bolts).actions == (1, 1)
    with pytest.raises(PlanningError, match="does not ground at_moon"):
        plan(Corridor(), "F at_moon")


class GuidedCorridor(Corridor):
    """The corridor with a lower bound per atom: the cells to the nearest cell of its colour (or the end)."""

    def estimate(self) -> list[float]:
        cells = {a: [i for i in range(self.length) if f"at_{COLOURS[i % 4]}" == a] for a in self.atoms[:4]}
        cells["at_end"] = [self.length - 1]
        return [
            min(abs(i - self.position) for i in cells[a]) if cells[a] else float("inf") for a in self.atoms
        ]


@pytest.mark.parametrize("goal", ["F(at_blue & X at_green)", "F at_end", "F(at_yellow & F at_red)"])
def test_astar_plans_are_as_short_as_breadth_first_ones_and_cost_fewer_nodes(goal):
    bfs = search(GuidedCorridor(), goal, strategy="bfs")
    astar = search(GuidedCorridor(), goal, strategy="astar")
    assert len(astar.plan.actions) == len(bfs.plan.actions)
    assert astar.expanded <= bfs.expanded
    assert (
        search(Corridor(), goal, strategy="astar").plan.actions == bfs.plan.actions
    )  # unguided: automata only


def test_progressive_stages_reach_the_goal_and_respect_the_end_and_dead_states():
    found = plan(GuidedCorridor(), "F(at_blue & X at_green)", ends="F at_end", strategy="progressive")
    assert found.actions == (1, 1, 0) + (1,) * 6
    assert plan(GuidedCorridor(position=3), "F at_green & G !at_blue", strategy="progressive").actions == (
        1,
        1,
    )
    impossible = search(GuidedCorridor(), "G !at_blue & F at_end", strategy="progressive")
    assert impossible.plan is None and impossible.complete


def test_an_estimate_of_never_prunes_and_the_report_says_where_it_got_stuck():
    model = GuidedCorridor(length=2)  # red, green: no blue cell at all
    model.atoms = ("at_red", "at_green", "at_blue", "at_yellow", "at_end")
    found = search(model, "F(at_green & X F at_blue)", strategy="astar")
    assert found.plan is None and found.complete and found.expanded == 1  # both successors pruned
    assert search(model, "F(at_green & X F at_blue)").expanded > 1  # breadth first walks the corridor
    dfa = compile_dfa("F(at_green & X F at_blue)")
    report = stuck_report([dfa], found.closest, lambda a: a.replace("_", " "))
    assert "no plan could next" in report and "at blue" in report


class CorridorEpisode:
    """The corridor as a real episode whose first step to the right slips to the left."""

    atoms = Corridor.atoms
    mission, mission_text, steps_left = None, "", 20

    def __init__(self):
        self.world, self.slipped = Corridor(position=2), False

    def model(self) -> Corridor:
        return Corridor(position=self.world.position)

    def step(self, action: int) -> Outcome:
        if action == 1 and not self.slipped:
            self.slipped, action = True, 0
        return Outcome(self.world.step(action), False, False, False)


def test_follow_replans_when_the_automaton_moves_elsewhere_than_planned():
    goal = compile_dfa("F(at_yellow & X F at_red)")  # planned: right onto yellow, the slip lands on green
    done = follow(CorridorEpisode(), [goal], strategy="bfs")
    assert done.replans == 1 and done.satisfied and done.status == "done"
    assert goal.accepts(
        [{a for a, v in zip(Corridor.atoms, f, strict=True) if v} for f in _replay(done.actions)]
    )


def _replay(actions):
    world, slipped = Corridor(position=2), False
    for a in actions:
        if a == 1 and not slipped:
            slipped, a = True, 0
        yield world.step(a)
