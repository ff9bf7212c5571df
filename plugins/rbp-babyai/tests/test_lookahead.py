"""``successor_fluents`` against the truth: copy the level and its extractor, step the copy for real."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch
from minigrid.utils.baby_ai_bot import BabyAIBot

from rbp_babyai.env import make
from rbp_babyai.fluents import BabyAIFluents
from rbp_babyai.lookahead import NUM_ACTIONS
from rbplatform.errors import RbpError

ATOMS = [
    "at_box",
    "at_key",
    "at_ball",
    "at_door",
    "at_red_door",
    "carrying_key",
    "carrying_object",
    "picked_up_ball",
    "picked_up_key",
    "open_door",
    "open_box",
    "opened_door",
    "opened_box",
    "ball_next_to_box",
    "put_key_next_to_door",
    "put_ball_next_to_key",
]
LEVELS = [
    "BabyAI-GoToRedBall-v0",
    "BabyAI-PickupLoc-v0",
    "BabyAI-PutNextLocal-v0",
    "BabyAI-UnlockLocal-v0",  # a locked door and its key: toggling unlocks only while carrying it
    "BabyAI-KeyInBox-v0",  # toggling the box leaves the key in its place
    "BabyAI-OpenDoor-v0",
]


def truth(level, extractor, action: int) -> np.ndarray:
    """The fluents after really stepping copies of the level and its extractor."""
    twin, reader = copy.deepcopy((level, extractor))
    # the extractor keeps the ids of the objects it matched: they are the copies' now
    reader._ids = [frozenset(id(o) for o in objs) for objs in reader._objs]
    twin.step(action)
    return reader.step(twin, action)


def bot_action(bot: BabyAIBot, rng: np.random.Generator) -> int:
    try:
        return int(bot.replan())
    except AssertionError:  # the bot cannot plan some levels (KeyInBox's hidden key): act at random
        return int(rng.integers(NUM_ACTIONS - 1))


def snapshot(level, extractor) -> tuple:
    grid = [
        (type(c).__name__, getattr(c, "is_open", None), getattr(c, "is_locked", None)) if c else None
        for c in level.grid.grid
    ]
    return (
        tuple(level.agent_pos),
        int(level.agent_dir),
        id(level.carrying),
        level.step_count,
        tuple(grid),
        {k: v for k, v in vars(extractor).items() if k != "_u"}.__repr__(),
    )


@pytest.mark.parametrize("level_id", LEVELS)
def test_every_actions_fluents_are_those_of_a_real_step(level_id):
    """Two levels played by BabyAI's bot (so that keys are carried, doors unlocked, boxes opened, objects
    put down), two by random actions; at every step every action's prediction is checked."""
    env = make(level_id, num_envs=4, seed=3, fast_obs=False, fluents=lambda: BabyAIFluents(ATOMS))
    td = env.reset()
    rng = np.random.default_rng(0)
    bots: list = [BabyAIBot(level) for level in env.envs[:2]]
    checked = differing = 0
    for _ in range(40):
        predicted = env.successor_fluents(td)
        assert predicted.shape == (4, NUM_ACTIONS, len(ATOMS))
        for i, (level, extractor) in enumerate(zip(env.envs, env._local.extractors, strict=True)):
            before = snapshot(level, extractor)
            for action in range(NUM_ACTIONS):
                assert predicted[i, action].tolist() == truth(level, extractor, action).tolist(), (i, action)
                checked += 1
            assert snapshot(level, extractor) == before  # the hook changed nothing
            differing += int((predicted[i] != predicted[i, 0]).any())
        random = rng.choice(NUM_ACTIONS, size=2, p=[0.1, 0.1, 0.35, 0.15, 0.1, 0.2, 0.0]).tolist()
        td["action"] = torch.as_tensor([bot_action(bot, rng) for bot in bots] + random)
        out, td = env.step_and_maybe_reset(td)
        for i in out["next", "done"].reshape(-1).nonzero().reshape(-1).tolist():
            if i < 2:
                bots[i] = BabyAIBot(env.envs[i])
    assert checked == 40 * 4 * NUM_ACTIONS and differing > 0  # the actions' outcomes did differ


def test_without_fluents_or_with_workers_it_says_why():
    with pytest.raises(RbpError, match="without fluents"):
        make("BabyAI-GoToRedBall-v0", num_envs=1).successor_fluents(None)
    env = make("BabyAI-GoToRedBall-v0", num_envs=2, workers=2, fluents=lambda: BabyAIFluents(["at_box"]))
    try:
        with pytest.raises(RbpError, match="workers=1"):
            env.successor_fluents(None)
    finally:
        env.close()


def test_toggling_a_box_opens_it_and_leaves_it_in_place():
    env = make("BabyAI-KeyInBox-v0", num_envs=1, seed=0, fast_obs=False, fluents=lambda: BabyAIFluents(ATOMS))
    td = env.reset()
    level, extractor = env.envs[0], env._local.extractors[0]
    (x, y), box = next(
        ((i % level.width, i // level.width), c)
        for i, c in enumerate(level.grid.grid)
        if c is not None and c.type == "box"
    )
    free = next(
        (x + dx, y + dy)
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
        if level.grid.get(x + dx, y + dy) is None
    )
    level.agent_pos, level.agent_dir = (
        free,
        [(1, 0), (0, 1), (-1, 0), (0, -1)].index((x - free[0], y - free[1])),
    )
    extractor.reset(level)
    predicted = env.successor_fluents(td)[0]
    column = {a: i for i, a in enumerate(ATOMS)}
    # toggle: opened (the key inside was not on the grid at reset, so BabyAI's at_key does not match it)
    assert predicted[5, column["opened_box"]] and not predicted[5, column["at_key"]]
    assert not predicted[6, column["opened_box"]] and predicted[6, column["at_box"]]  # done: nothing moves
    for action in range(NUM_ACTIONS):
        assert predicted[action].tolist() == truth(level, extractor, action).tolist(), action
    assert level.grid.get(x, y) is box


def test_a_shielded_babyai_agent_never_faces_the_forbidden_object():
    """The FiLM agent, untrained, sampling: under the shield no episode ever has a ball in front of it."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from rbplatform import plugins
    from rbplatform.bolts import Bolt
    from rbplatform.transform import make_env

    bolt = Bolt([("G !at_ball", 0.0)], fluents="babyai", violation=-1.0, name="no_ball")
    violations = []
    for shield in (True, False):
        env = make_env(
            "babyai", "BabyAI-GoToLocal-v0", bolt, num_envs=6, seed=1, count_possible=True, shield=shield
        )
        agent = plugins.load("agents", "babyai")(env.observation_spec, env.action_spec)
        torch.manual_seed(0)
        with set_exploration_type(ExplorationType.RANDOM):
            rollout = env.rollout(150, agent.acting_policy, break_when_any_done=False)
        violations.append(int(rollout["next", "bolt_violated"].sum()))
    assert violations[0] == 0 and violations[1] > 0, violations
