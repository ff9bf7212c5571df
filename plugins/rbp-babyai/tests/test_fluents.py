"""BabyAI fluents on real levels: matching as the verifier's ObjDesc, and exact traces of bot episodes."""

from __future__ import annotations

import contextlib
import io

import gymnasium as gym
import minigrid  # noqa: F401
import pytest
from minigrid.envs.babyai.core.verifier import ObjDesc
from minigrid.utils.baby_ai_bot import BabyAIBot

from rbp_babyai.fluents import BabyAIFluents, matching_objects
from rbp_babyai.vocabulary import COLORS, LOCATIONS, VOCABULARY
from rbplatform.vocabulary import ObjectDescription, UnknownAtomError

LEFT, RIGHT, FORWARD, PICKUP, DROP, TOGGLE = range(6)


def _reset(level: str, seed: int):
    env = gym.make(level).unwrapped
    with contextlib.redirect_stdout(io.StringIO()):
        env.reset(seed=seed)
    return env


def _bot_until(env, done) -> list[int]:
    """Follow minigrid's bot until ``done(env)``; the actions taken."""
    bot, actions = BabyAIBot(env), []
    while not done(env):
        action = bot.replan()
        env.step(action)
        actions.append(action)
        assert len(actions) < env.max_steps
    return actions


@pytest.mark.parametrize(
    "level",
    ["BabyAI-GoToLocal-v0", "BabyAI-PickupLoc-v0", "BabyAI-Synth-v0", "BabyAI-PutNextS5N2Carrying-v0"],
)
def test_matching_objects_are_the_verifiers(level):
    for seed in range(3):
        env = _reset(level, seed)
        for t in ("ball", "box", "key", "door"):
            for color in (None, *COLORS):
                for loc in (None, *LOCATIONS):
                    ours = {id(o) for o, _ in matching_objects(env, ObjectDescription(t, color, loc))}
                    theirs = ObjDesc(t, color, loc)
                    if level.endswith("Carrying-v0"):  # resolved before the agent was handed its object
                        env.grid.set(*env.carrying.init_pos, env.carrying)
                    theirs.find_matching_objs(env)
                    if level.endswith("Carrying-v0"):
                        env.grid.set(*env.carrying.init_pos, None)
                    assert ours == {id(o) for o in theirs.obj_set}, (level, seed, t, color, loc)


def _play(env, extractor, actions) -> list[list[bool]]:
    """Step ``env`` and ``extractor`` through ``actions``; the fluent rows after each."""
    rows = []
    for a in actions:
        env.step(a)
        rows.append(extractor.step(env, a).tolist())
    return rows


def test_pickup_trace_and_at_follows_the_object():
    level, seed = "BabyAI-PickupDist-v0", 0
    target = _reset(level, seed).instrs.desc
    d = ObjectDescription(target.type, target.color).token
    atoms = [f"at_{d}", f"carrying_{d}", f"picked_up_{d}", "carrying_object"]
    actions = _bot_until(_reset(level, seed), lambda e: e.carrying is not None)
    env = _reset(level, seed)
    ex = BabyAIFluents(atoms)
    assert not ex.reset(env).any()
    trace = _play(env, ex, actions)
    # facing the target, then picking it up: the cell in front is now empty, so no longer "at" it
    assert actions[-1] == PICKUP
    assert trace[-2] == [True, False, False, False]
    assert trace[-1] == [False, True, True, True]
    assert not any(any(row[1:]) for row in trace[:-2])
    assert _play(env, ex, [LEFT, RIGHT]) == [[False, True, False, True], [False, True, False, True]]
    _play(env, ex, [LEFT])
    assert env.grid.get(*env.front_pos).type == "wall"  # so a drop fails
    assert _play(env, ex, [DROP, RIGHT, DROP]) == [
        [False, True, False, True],
        [False, True, False, True],
        [True, False, False, False],  # dropped back there: at it, no longer carried
    ]


def test_open_door_and_box_events():
    env = _reset("BabyAI-OpenRedDoor-v0", 0)
    ex = BabyAIFluents(["open_red_door", "opened_red_door", "opened_door", "at_red_door"])
    ex.reset(env)
    actions = _bot_until(env, lambda e: getattr(e.grid.get(*e.front_pos), "is_open", False))
    env = _reset("BabyAI-OpenRedDoor-v0", 0)
    ex.reset(env)
    trace = []
    for a in actions:
        env.step(a)
        trace.append(ex.step(env, a).tolist())
    assert actions[-1] == TOGGLE
    assert trace[-1] == [True, True, True, True]
    assert all(row[:3] == [False, False, False] for row in trace[:-1])
    env.step(FORWARD)  # through the open door: still open, no event
    assert ex.step(env, FORWARD).tolist() == [True, False, False, False]

    env = _reset("BabyAI-GoToLocal-v0", 6)  # the bot ends facing the box
    assert env.mission == "go to the red box"
    ex = BabyAIFluents(["open_red_box", "opened_box", "at_red_box", "opened_door"])
    ex.reset(env)
    for a in _bot_until(env, lambda e: (c := e.grid.get(*e.front_pos)) is not None and c.type == "box"):
        ex.step(env, a)
    env.step(TOGGLE)  # the box opens and vanishes (it is empty): no box in front any more
    assert ex.step(env, TOGGLE).tolist() == [True, True, False, False]
    env.step(TOGGLE)
    assert ex.step(env, TOGGLE).tolist() == [False, False, False, False]


def test_put_next_to_trace_with_the_bot():
    env = _reset("BabyAI-PutNextLocal-v0", 1)
    move, fixed = env.instrs.desc_move, env.instrs.desc_fixed
    m = ObjectDescription(move.type, move.color).token
    f = ObjectDescription(fixed.type, fixed.color).token
    atoms = [f"put_{m}_next_to_{f}", f"{m}_next_to_{f}", f"carrying_{m}", f"picked_up_{m}"]
    ex = BabyAIFluents(atoms)
    ex.reset(env)
    actions, trace, bot = [], [], BabyAIBot(env)
    while True:
        a = bot.replan()
        _, reward, terminated, _, _ = env.step(a)
        actions.append(a)
        trace.append(ex.step(env, a).tolist())
        if terminated:
            break
    assert reward > 0 and actions[-1] == DROP
    assert trace[-1] == [True, True, False, False]
    carried = [t for t, row in enumerate(trace) if row[2]]
    picked = [t for t, row in enumerate(trace) if row[3]]
    assert picked == [carried[0]] and carried == list(range(carried[0], len(trace) - 1))
    assert not any(row[0] or row[1] for row in trace[:-1])


def test_unknown_atoms_name_the_nearest_valid_ones():
    with pytest.raises(UnknownAtomError, match=r"'at_red_bal'.*at_red_ball"):
        BabyAIFluents(["at_red_ball", "at_red_bal"])
    with pytest.raises(UnknownAtomError, match=r"put_red_ball_next_to_blue_box"):
        BabyAIFluents(["put_red_ball_near_blue_box"])
    with pytest.raises(UnknownAtomError, match="pink"):
        BabyAIFluents(["carrying_pink_key"])
    assert BabyAIFluents.vocabulary() is VOCABULARY
    assert "put_key_left_next_to_blue_door" in VOCABULARY
