"""The meaning of every BabyAI level's mission, checked against the level's own success signal.

For each level and seed: compile ``instr_to_formula(env.instrs)`` with rbplatform's compiler, run the DFA on
the fluents of a real rollout (the trace convention: letters are the fluents after each action, reset leaves
the automaton in ``q0``) and require that the first accepting step is exactly the step where minigrid's
verifier reports success — on minigrid's own bot, on the bot with 30% random actions, and on a random policy.
"""

from __future__ import annotations

import contextlib
import io

import gymnasium as gym
import minigrid  # noqa: F401
import numpy as np
import pytest
from minigrid.utils.baby_ai_bot import BabyAIBot

from rbp_babyai.env import level_ids
from rbp_babyai.fluents import BabyAIFluents
from rbp_babyai.semantics import instr_to_formula
from rbplatform.logic import compile_dfa

LEVELS = level_ids("BabyAI-")
# minigrid's bot documents that it cannot solve these (it starts carrying, or must open a box)
BOT_UNSOLVABLE = {
    "BabyAI-PutNextS5N2Carrying-v0",
    "BabyAI-PutNextS6N3Carrying-v0",
    "BabyAI-PutNextS7N4Carrying-v0",
    "BabyAI-KeyInBox-v0",
}
SEEDS = (0, 1)
RANDOM_STEPS = 300  # random rollouts of the big levels are cut here; the check still holds on the prefix


def _reset(level: str, seed: int):
    env = gym.make(level).unwrapped
    with contextlib.redirect_stdout(io.StringIO()):
        env.reset(seed=seed)
    return env


def rollout(level: str, seed: int, policy: str, dfa) -> tuple[int | None, int | None, int]:
    """(step of success, first accepting step, steps taken); steps count from 1."""
    env = _reset(level, seed)
    extractor = BabyAIFluents(dfa.atoms)
    extractor.reset(env)
    rng = np.random.default_rng(seed)
    bot = BabyAIBot(env) if policy != "random" else None
    action = bot.replan() if bot else None
    q, accepted, success = dfa.initial, None, None
    accepting = set(dfa.accepting)
    limit = env.max_steps if policy != "random" else min(env.max_steps, RANDOM_STEPS)
    t = 0
    for t in range(1, limit + 1):
        if bot is None or (policy == "noisy" and rng.random() < 0.3):
            action = int(rng.integers(7))
        _, reward, terminated, truncated, _ = env.step(action)
        fluents = extractor.step(env, action)
        q = dfa.next_state(q, sum(1 << i for i, b in enumerate(fluents) if b))
        if accepted is None and q in accepting:
            accepted = t
        if terminated:
            success = t if reward > 0 else None
            break
        if truncated:
            break
        if bot is not None:
            try:
                action = bot.replan(action)
            except Exception:  # the bot gives up on some states random actions lead to
                bot = None
    return success, accepted, t


@pytest.mark.parametrize("level", LEVELS)
def test_first_accepting_step_is_the_success_step(level):
    policies = ("random",) if level in BOT_UNSOLVABLE else ("bot", "noisy", "random")
    solved = 0
    for seed in SEEDS:
        env = _reset(level, seed)
        formula = instr_to_formula(env.instrs)
        dfa = compile_dfa(formula)
        for policy in policies:
            success, accepted, steps = rollout(level, seed, policy, dfa)
            assert accepted == success, (
                f"{level} seed {seed} {policy}: mission {env.mission!r}, formula {formula}: "
                f"verifier success at step {success}, DFA first accepts at {accepted} ({steps} steps)"
            )
            solved += policy == "bot" and success is not None
    if level not in BOT_UNSOLVABLE and not level.endswith("Debug-v0"):  # strict: a wrong door fails
        assert solved == len(SEEDS), f"minigrid's bot should solve {level}"


def test_formulas_of_the_compound_missions():
    from minigrid.envs.babyai.core.verifier import (
        AfterInstr,
        AndInstr,
        BeforeInstr,
        GoToInstr,
        ObjDesc,
        OpenInstr,
        PickupInstr,
        PutNextInstr,
    )

    go = GoToInstr(ObjDesc("ball", "red"))
    pick = PickupInstr(ObjDesc("key", loc="left"))
    opening = OpenInstr(ObjDesc("door", "blue"))
    put = PutNextInstr(ObjDesc("box"), ObjDesc(None, "grey"))
    assert instr_to_formula(go) == "F at_red_ball"
    assert instr_to_formula(put) == "X F put_box_next_to_grey_object"
    assert instr_to_formula(AndInstr(go, pick)) == "(F at_red_ball & F picked_up_key_left)"
    assert instr_to_formula(AfterInstr(opening, go)) == "F (at_red_ball & F opened_blue_door)"
    assert (
        instr_to_formula(BeforeInstr(AndInstr(go, pick), put))
        == "(F (at_red_ball & X F put_box_next_to_grey_object)"
        " & F (picked_up_key_left & X F put_box_next_to_grey_object))"
    )
