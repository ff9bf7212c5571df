"""The product planner on a corridor world model: shortest plans, dead states avoided, episodes that end."""

from __future__ import annotations

import numpy as np
import pytest

from rbplatform.bolts import Bolt
from rbplatform.planning import PlanningError, plan, search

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
