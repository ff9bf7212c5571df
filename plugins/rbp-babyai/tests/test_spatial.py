"""Composable referent descriptors on BabyAI: the eight comparators in the agent's frame, descriptors
narrowed by them, spatial fluents, and the BabyAI locations they agree with."""

from __future__ import annotations

import contextlib
import io
import re

import gymnasium as gym
import minigrid  # noqa: F401
import pytest
from minigrid.core.grid import Grid
from minigrid.core.mission import MissionSpace
from minigrid.core.world_object import Ball, Box, Key
from minigrid.envs.babyai.core.verifier import ObjDesc
from minigrid.minigrid_env import MiniGridEnv

from rbp_babyai.fluents import BabyAIFluents, matching_objects
from rbp_babyai.vocabulary import VOCABULARY, parse_atom
from rbplatform.errors import RbpError
from rbplatform.logic import compile_dfa, evaluate, parse

LEFT, RIGHT, FORWARD, PICKUP, DROP, TOGGLE = range(6)
EAST, SOUTH, WEST, NORTH = range(4)


class Room(MiniGridEnv):
    """A walled 9×9 room with the agent and objects where a test puts them."""

    def __init__(self, agent: tuple[int, int], direction: int, objects: dict[tuple[int, int], object]):
        self.spec_agent, self.spec_dir, self.spec_objects = agent, direction, objects
        super().__init__(mission_space=MissionSpace(mission_func=lambda: "test"), grid_size=9, max_steps=50)

    def _gen_grid(self, width: int, height: int) -> None:
        self.grid = Grid(width, height)
        self.grid.wall_rect(0, 0, width, height)
        for (x, y), obj in self.spec_objects.items():
            self.put_obj(obj, x, y)
        self.agent_pos, self.agent_dir = self.spec_agent, self.spec_dir
        self.mission = "test"


def room(agent=(1, 4), direction=EAST, **cells) -> Room:
    """``room(k1=(3, 3, Key("yellow")), ...)``: reset, with the objects named for the test."""
    env = Room(agent, direction, {(x, y): obj for x, y, obj in cells.values()})
    env.reset(seed=0)
    env.named = {name: obj for name, (_, _, obj) in cells.items()}
    return env


def names(env, token: str) -> set[str]:
    (desc,) = parse_atom(f"at[{token}]").objects
    return {n for n, o in env.named.items() if any(o is m for m, _ in matching_objects(env, desc))}


# the agent at (1, 4) looking east: north (smaller y) is its left; x grows away from it
LAYOUT = dict(
    k_left=(3, 3, Key("yellow")),
    k_right=(3, 5, Key("yellow")),
    box=(3, 4, Box("green")),
    ball=(6, 4, Ball("red")),
    far_ball=(7, 1, Ball("blue")),
)


@pytest.mark.parametrize(
    ("token", "expected"),
    [
        ("key::isleftof(red_ball)", {"k_left"}),
        ("key::isrightof(red_ball)", {"k_right"}),
        ("key::isinfrontof(red_ball)", {"k_left", "k_right"}),  # nearer the viewer than the ball
        ("key::isbehind(red_ball)", set()),
        ("ball::isbehind(box)", {"ball", "far_ball"}),
        ("key::isabove(key)", {"k_left"}),  # north on the map
        ("key::isbelow(key)", {"k_right"}),
        ("key::isnextto(box)", {"k_left", "k_right"}),
        ("ball::isnextto(box)", set()),
        ("object::isbetween(agent,red_ball)", {"k_left", "k_right", "box"}),  # within one cell of the line
        ("box::isbetween(key,key)", {"box"}),
        ("key::isbetween(key,box)", set()),  # two distinct keys are needed, neither the subject
        ("ball::isleftof(box)", {"far_ball"}),
        ("key::isleftof(box::isnextto(key))", {"k_left"}),  # nested: referents narrowed first
        ("key::isleftof(ball::isbehind(red_ball))", set()),  # nothing is behind the red ball but far_ball
        ("ball::isbehind(box)::isleftof(red_ball)", {"far_ball"}),  # a chain: both relations hold
    ],
)
def test_comparators_in_the_frame_of_the_agents_initial_pose(token, expected):
    env = room(**LAYOUT)
    assert names(env, token) == expected


def test_the_frame_turns_with_the_agent():
    # looking south from (4, 1): east (larger x) is the agent's left, y grows away from it
    env = room(agent=(4, 1), direction=SOUTH, **LAYOUT)
    assert names(env, "key::isleftof(box)") == set()  # both keys are level with the box across the view
    assert names(env, "key::isinfrontof(box)") == {"k_left"}  # k_left (y 3) is nearer than the box (y 4)
    assert names(env, "ball::isleftof(box)") == {"ball", "far_ball"}
    assert names(env, "key::isabove(key)") == {"k_left"}  # above/below stay the map's rows


def test_in_front_of_and_behind_the_agent_itself_are_its_own_front_and_back():
    env = room(agent=(4, 4), direction=EAST, a=(6, 4, Ball("red")), b=(2, 4, Ball("blue")))
    assert names(env, "ball::isinfrontof(agent)") == {"a"}
    assert names(env, "ball::isbehind(agent)") == {"b"}


@pytest.mark.parametrize("level", ["BabyAI-GoToLocal-v0", "BabyAI-PickupLoc-v0"])
def test_relations_to_the_agent_are_babyais_locations_in_one_room(level):
    """In a one-room level, ``<t>::isleftof(agent)`` is ``<t>_left`` exactly (the verifier's ObjDesc)."""
    as_comparator = {"left": "isleftof", "right": "isrightof", "front": "isinfrontof", "behind": "isbehind"}
    checked = 0
    for seed in range(6):
        env = gym.make(level).unwrapped
        with contextlib.redirect_stdout(io.StringIO()):
            env.reset(seed=seed)
        for t in ("ball", "box", "key"):
            for loc, comparator in as_comparator.items():
                (desc,) = parse_atom(f"at[{t}::{comparator}(agent)]").objects
                ours = {id(o) for o, _ in matching_objects(env, desc)}
                theirs = ObjDesc(t, None, loc)
                theirs.find_matching_objs(env)
                assert ours == {id(o) for o in theirs.obj_set}, (level, seed, t, loc)
                checked += len(ours)
    assert checked > 20


def _trace(env, atoms, actions, **kw) -> list[tuple[str, ...]]:
    ex = BabyAIFluents(atoms, **kw)
    ex.reset(env)
    out = []
    for a in actions:
        env.step(a)
        out.append(tuple(x for x, v in zip(atoms, ex.step(env, a), strict=True) if v))
    return out


def test_a_spatial_atom_follows_the_agent():
    env = room(agent=(1, 4), direction=EAST, k1=(4, 2, Key("yellow")), k2=(4, 6, Key("yellow")))
    atom = "agent::isbetween(key,key)"
    # (2,4): two cells off the keys' line; (3,4): one cell, within the threshold; (4,4): on it; (5,4), (6,4)
    got = _trace(env, [atom], [FORWARD] * 5)
    assert got == [(), (atom,), (atom,), (atom,), ()]
    env = room(agent=(1, 4), direction=EAST, k1=(4, 2, Key("yellow")), k2=(4, 6, Key("yellow")))
    tight = _trace(env, [atom], [FORWARD] * 5, thresholds={"isbetween": 0.5})
    assert tight == [(), (), (atom,), (), ()]


def test_a_carried_object_is_where_the_agent_is():
    env = room(agent=(1, 4), direction=EAST, key=(2, 4, Key("yellow")), ball=(6, 4, Ball("red")))
    atom = "key::isnextto(red_ball)"
    # pick the key up and carry it east: next to the ball once the agent is at (5, 4); turn north and drop
    # it at (5, 3), diagonal to the ball and still within 1.5 cells
    got = _trace(env, [atom], [PICKUP, FORWARD, FORWARD, FORWARD, FORWARD, LEFT, DROP])
    assert got == [(), (), (), (), (atom,), (atom,), (atom,)]


def test_skill_atoms_take_the_objects_the_descriptor_resolved_at_reset():
    left = "picked_up[key::isleftof(box)]"
    right = "picked_up[key::isrightof(box)]"
    env = room(agent=(3, 1), direction=SOUTH, k_east=(4, 1, Key("yellow")), box=(3, 4, Box("green")))
    # looking south, east is left: the key at (4, 1) is left of the box; turn east (a left turn), pick it
    assert _trace(env, [left, right], [LEFT, PICKUP]) == [(), (left,)]


def test_a_bolt_over_descriptor_atoms_accepts_the_trace_minigrid_produces():
    env = room(agent=(1, 4), direction=EAST, **LAYOUT)
    goal = "F(picked_up[key::isleftof(red_ball)] & F put_next_to[key,red_ball])"
    dfa = compile_dfa(goal)
    # to (2, 4) (the box blocks the way east), north to (2, 3), face east: k_left at (3, 3); take it east to
    # (5, 3) and drop it at (6, 3), north of the red ball
    actions = [FORWARD, LEFT, FORWARD, RIGHT, PICKUP, FORWARD, FORWARD, FORWARD, DROP]
    trace = [set(step) for step in _trace(env, list(dfa.atoms), actions)]
    assert evaluate(parse(goal), trace) and not evaluate(parse(goal), trace[:-1])
    assert env.carrying is None and env.grid.get(6, 3) is env.named["k_left"]
    # the same route with the other key: picked up, but it is not the key to the left of the ball
    env = room(agent=(1, 4), direction=EAST, **LAYOUT)
    actions = [FORWARD, RIGHT, FORWARD, LEFT, PICKUP, FORWARD, FORWARD, FORWARD, DROP]
    trace = [set(step) for step in _trace(env, list(dfa.atoms), actions)]
    assert env.grid.get(6, 5) is env.named["k_right"] and not evaluate(parse(goal), trace)


def test_descriptors_that_match_nothing_are_reported_and_the_level_cannot_satisfy_them():
    env = room(**LAYOUT)
    atoms = ["at[key::isbehind(red_ball)]", "agent::isnextto(purple_box)", "at[key::isleftof(red_ball)]"]
    ex = BabyAIFluents(atoms)
    ex.reset(env)
    assert ex.unresolved() == ["key::isbehind(red_ball)", "purple_box"]
    assert BabyAIFluents.can_satisfy(atoms)(env) is False
    assert BabyAIFluents.can_satisfy(["at[key::isleftof(red_ball)]", "agent::isnextto(box)"])(env) is True


def test_descriptor_atoms_read_in_english():
    assert VOCABULARY.describe("at[key::isleftof(red_door)]") == "be at the key to the left of the red door"
    assert VOCABULARY.describe("agent::isbetween(door,door)") == "be between the two doors"
    assert (
        VOCABULARY.describe("put_next_to[key,box::isbetween(ball,ball)]")
        == "have put the key next to the box between the two balls"
    )


@pytest.mark.parametrize(
    "atom",
    [
        "at[key::isnextto(hat)]",
        "at[agent]",
        "next_to[key]",
        "flies[key]",
        "agent",
        "at[key::isleftof(agent_left)]",
    ],
)
def test_descriptor_atoms_the_domain_cannot_ground_are_unknown(atom):
    assert atom not in VOCABULARY


def test_bad_thresholds_are_errors():
    with pytest.raises(RbpError, match="unknown comparator 'isnear'"):
        BabyAIFluents(["agent::isnextto(box)"], thresholds={"isnear": 1})
    with pytest.raises(RbpError, match="isnextto=-1"):
        BabyAIFluents(["agent::isnextto(box)"], thresholds={"isnextto": -1})


@pytest.mark.parametrize(("side", "key"), [("isleftof", "k_left"), ("isrightof", "k_right")])
def test_the_planner_takes_the_key_the_descriptor_names(side, key):
    from rbp_babyai.planner import LevelModel
    from rbplatform.planning import plan

    goal = f"F picked_up[key::{side}(red_ball)]"
    atoms = list(compile_dfa(goal).atoms)
    found = plan(LevelModel(room(**LAYOUT), atoms), goal, max_depth=20)
    assert found is not None
    env = room(**LAYOUT)
    trace = [set(step) for step in _trace(env, atoms, found.actions)]
    assert evaluate(parse(goal), trace) and env.carrying is env.named[key]


@pytest.mark.parametrize(
    ("atom", "reason"),
    [
        ("at[hat::isleftof(box)]", "'hat' is not an object of babyai"),
        ("flies[key]", "'flies' is not a predicate of babyai (predicates: at, carrying"),
        ("put_next_to[key]", "put_next_to takes 2 description(s), not 1"),
        ("at[agent]", "'agent' is the agent"),
    ],
)
def test_an_unknown_descriptor_atom_says_which_part_is_unknown(atom, reason):
    from rbplatform.vocabulary import UnknownAtomError

    with pytest.raises(UnknownAtomError, match=re.escape(reason)):
        BabyAIFluents([atom])
