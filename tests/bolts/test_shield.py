"""The shield on the corridor plugin's real env: exact masks, agents that obey them, no violation left."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from rbplatform import plugins
from rbplatform.bolts import Bolt, as_multibolt
from rbplatform.errors import BoltError
from rbplatform.keys import ACTION_MASK
from rbplatform.shield import Shield
from rbplatform.transform import BoltTransform, make_env

# corridor cells: 0 red, 1 green, 2 blue, 3 yellow, 4 red, ...; action 0 left, 1 right
NEVER_BLUE = Bolt([("G !at_blue", 0.0)], fluents="corridor", violation=-1.0, name="never_blue")
# once on green stay there: the trace may end on green (weak next), but no move keeps it green
STAY_GREEN = Bolt([("G(at_green -> WX at_green)", 0.0)], fluents="corridor", name="stay_green")
REACH_END = Bolt([("F at_end", 1.0)], fluents="corridor", mode="on_accept", name="end")


def masks(env, actions: list[int]) -> list[list[bool]]:
    """The mask after reset and after each action (sub-environment 0)."""
    td = env.reset()
    out = [td[ACTION_MASK][0].tolist()]
    for action in actions:
        td["action"] = torch.tensor([action])
        td = step_mdp(env.step(td))
        out.append(td[ACTION_MASK][0].tolist())
    return out


def test_the_mask_forbids_exactly_the_steps_into_a_dead_state():
    env = make_env("corridor", "corridor-8", [NEVER_BLUE, REACH_END], num_envs=1, shield=True)
    assert env.observation_spec[ACTION_MASK].shape == (1, 2)
    # at red (0) both moves are safe; at green (1) right would enter blue (2); a violated bolt is not shielded
    assert masks(env, [1, 0, 1]) == [[True, True], [True, False], [True, True], [True, False]]
    after_violation = masks(env, [1, 1, 1])[-2:]  # the agent went into blue anyway: nothing left to save
    assert after_violation == [[True, True], [True, True]]


def test_a_step_after_which_the_trace_could_never_end_well_is_itself_masked():
    """With a strong next, being on green at all is fatal (the trace cannot end there): the DFA knows."""
    strong = Bolt([("G(at_green -> X at_green)", 0.0)], fluents="corridor", name="strong")
    assert (
        masks(make_env("corridor", "corridor-8", strong, num_envs=1, shield=True), [0]) == [[True, False]] * 2
    )


def test_where_every_action_is_fatal_all_are_allowed_and_counted():
    env = make_env("corridor", "corridor-8", STAY_GREEN, num_envs=1, shield=True)
    shield = env.transform[-1]
    assert isinstance(shield, Shield) and shield.cornered == 0
    # onto green: from there both moves leave it, so both kill the bolt — the one-step shield cannot help
    assert masks(env, [1]) == [[True, True], [True, True]]
    assert shield.cornered == 1


def shielded(bolts: list[Bolt], which: list[int] | None) -> TransformedEnv:
    multibolt = as_multibolt(bolts)
    base = plugins.load("envs", "corridor")("corridor-8", num_envs=1, fluents=multibolt.fluent_factory())
    return TransformedEnv(base, Compose(BoltTransform(multibolt), Shield(multibolt, 2, bolts=which)))


def test_only_the_chosen_bolts_are_shielded():
    assert masks(shielded([REACH_END, NEVER_BLUE], [1]), [1]) == [[True, True], [True, False]]
    assert masks(shielded([REACH_END, NEVER_BLUE], [0]), [1]) == [[True, True], [True, True]]
    with pytest.raises(BoltError, match="there is no bolt 2"):
        shielded([REACH_END, NEVER_BLUE], [2])


@pytest.mark.parametrize("agent", ["mlp"])
def test_a_shielded_random_policy_never_violates_the_bolt(agent):
    """An untrained agent samples; under the shield it obeys the mask, so it never steps into blue."""
    env = make_env("corridor", "corridor-8", [NEVER_BLUE, REACH_END], num_envs=8, seed=0, shield=True)
    actor = plugins.load("agents", agent)(env.observation_spec, env.action_spec)
    torch.manual_seed(0)
    with set_exploration_type(ExplorationType.RANDOM):
        rollout = env.rollout(200, actor.acting_policy, break_when_any_done=False)
    assert not rollout["next", "bolt_violated"][..., 0].any()
    assert rollout["next", "done"].any()  # episodes did end and restart
    # the loss's policy agrees: masked actions have probability 0
    with set_exploration_type(ExplorationType.RANDOM):
        dist = actor.policy.get_dist(rollout[:, :50].reshape(-1))
    blocked = ~rollout[:, :50].reshape(-1)[ACTION_MASK]
    assert blocked.any() and (dist.probs[blocked] == 0).all()
    unshielded = make_env("corridor", "corridor-8", [NEVER_BLUE, REACH_END], num_envs=8, seed=0)
    bare = plugins.load("agents", agent)(unshielded.observation_spec, unshielded.action_spec)
    with set_exploration_type(ExplorationType.RANDOM):
        rollout = unshielded.rollout(200, bare.acting_policy, break_when_any_done=False)
    assert rollout["next", "bolt_violated"][..., 0].any()  # without it, random play does walk into blue


def test_an_environment_without_the_hook_is_refused_before_anything_runs():
    class Plain(type(plugins.load("envs", "corridor")("corridor-8", num_envs=1))):
        successor_fluents = None

    base = Plain(length=8, num_envs=1, fluents=NEVER_BLUE.fluent_factory())
    env = TransformedEnv(base, Compose(BoltTransform(NEVER_BLUE), Shield(as_multibolt(NEVER_BLUE), 2)))
    with pytest.raises(BoltError, match="no successor_fluents hook"):
        env.reset()
