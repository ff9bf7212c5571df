"""BoltTransform on the corridor plugin's real batched env: specs, exact rewards, resets, Serial/ParallelEnv.

Corridor cells are coloured red green blue yellow red ... from cell 0; the agent starts on cell 0 (red) and
moves left (0) or right (1); the last cell ends the episode with reward 1.
"""

from __future__ import annotations

import functools

import pytest
import torch
from torchrl.envs import ParallelEnv, SerialEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs, step_mdp

from rbplatform import plugins
from rbplatform.bolts import Bolt, BoltError, MultiBolt
from rbplatform.transform import BoltTransform, make_env

BLUE_THEN_RED = Bolt([("F(at_blue & X F at_red)", 1.0)], fluents="corridor", mode="on_accept", name="order")
NEVER_BLUE = Bolt(
    [("G !at_blue", 0.0)], fluents="corridor", violation=-1.0, terminate_on_violation=True, name="safe"
)
GREEN = Bolt([("F at_green", 0.5)], fluents="corridor", mode="every_step", name="green")


def drive(env, actions: list[list[int]], td=None):
    """Step ``env`` with one action per sub-env per step; return the stacked ``next`` tensordicts."""
    td = env.reset() if td is None else td
    out = []
    for row in actions:
        td["action"] = torch.tensor(row).reshape(env.batch_size)
        td = env.step(td)
        out.append(td["next"].clone())
        td = step_mdp(td)
    return torch.stack(out, -1), td


def test_specs_declare_the_automaton_and_hide_the_fluents() -> None:
    env = make_env("corridor", "corridor-8", [BLUE_THEN_RED, GREEN], num_envs=3)
    check_env_specs(env)
    spec = env.observation_spec
    assert "fluents" not in spec and "fluents" in env.base_env.observation_spec
    n_states = [b.num_states for b in env.transform.multibolt]
    assert spec["automaton_state"].shape == (3, 2)
    assert spec["automaton_state"].space.high[0].tolist() == [n - 1 for n in n_states]
    assert spec["automaton_onehot"].shape == (3, sum(n_states))
    for key in ("bolt_reward", "bolt_satisfied", "bolt_violated"):
        assert spec[key].shape == (3, 2)
    td = env.reset()
    assert "fluents" not in td
    assert td["automaton_state"].tolist() == [[0, 0]] * 3
    assert td["automaton_onehot"].sum(-1).tolist() == [2.0] * 3


def test_exact_rewards_along_driven_episodes() -> None:
    env = make_env("corridor", "corridor-8", [BLUE_THEN_RED, GREEN], num_envs=2)
    # env 0: right x4 reaches blue (cell 2) then red (cell 4); env 1 stays on red (cell 0)
    steps, _ = drive(env, [[1, 0]] * 4)
    reward = steps["bolt_reward"]  # [env, t, bolt]
    assert reward[0, :, 0].tolist() == [0.0, 0.0, 0.0, 1.0]  # blue at t=1, red at t=3: paid once
    assert reward[0, :, 1].tolist() == [0.5, 0.5, 0.5, 0.5]  # green from t=0 on, every step
    assert reward[1].tolist() == [[0.0, 0.0]] * 4
    assert steps["reward"].squeeze(-1).tolist() == [[0.5, 0.5, 0.5, 1.5], [0.0] * 4]
    assert steps["bolt_satisfied"][0, :, 0].tolist() == [False, False, False, True]
    assert steps["automaton_state"][1].tolist() == [[0, 0]] * 4
    assert "fluents" not in steps


def test_bolt_reward_is_added_to_the_environments_reward() -> None:
    env = make_env("corridor", "corridor-4", GREEN, num_envs=1)
    steps, _ = drive(env, [[1], [1], [1]])  # cells 1 2 3; cell 3 is the end: env reward 1
    assert steps["bolt_reward"][0, :, 0].tolist() == [0.5, 0.5, 0.5]
    assert steps["reward"][0, :, 0].tolist() == [0.5, 0.5, 1.5]
    assert steps["done"][0, :, 0].tolist() == [False, False, True]


def test_violation_terminates_only_the_violating_env() -> None:
    env = make_env("corridor", "corridor-8", [NEVER_BLUE, GREEN], num_envs=2)
    steps, _ = drive(env, [[1, 0], [1, 0]])  # env 0 reaches blue at step 2
    assert steps["done"].squeeze(-1).tolist() == [[False, True], [False, False]]
    assert steps["terminated"].squeeze(-1).tolist() == [[False, True], [False, False]]
    assert steps["truncated"].squeeze(-1).tolist() == [[False, False], [False, False]]
    assert steps["bolt_reward"][0, :, 0].tolist() == [0.0, -1.0]
    assert steps["bolt_violated"][0, :, 0].tolist() == [False, True]
    # the environment did not end it: success stays False, the env reward 0
    assert steps["success"][0].any().item() is False


def test_partial_reset_restarts_only_the_masked_automata() -> None:
    env = make_env("corridor", "corridor-8", [NEVER_BLUE, GREEN], num_envs=3)
    steps, td = drive(env, [[1, 1, 0], [1, 0, 0]])
    # env 0 hit blue and is done; env 1 is on green; env 2 never moved
    assert td["done"].squeeze(-1).tolist() == [True, False, False]
    before = td["automaton_state"].clone()
    assert before[1].tolist() != [0, 0]
    td = env.reset(td.set("_reset", td["done"].clone()))
    assert td["automaton_state"][0].tolist() == [0, 0]
    assert td["automaton_state"][1:].tolist() == before[1:].tolist()
    assert td["bolt_violated"][:, 0].tolist() == [False, False, False]
    # the episode that goes on continues from its state: env 1 is still on a green-accepting state
    steps, _ = drive(env, [[0, 1, 0]], td)
    assert steps["bolt_reward"][:, 0, 1].tolist() == [0.0, 0.5, 0.0]


def test_rollout_with_automatic_resets_keeps_automata_and_envs_in_step() -> None:
    env = make_env("corridor", "corridor-4", [NEVER_BLUE, GREEN], num_envs=4)
    env.set_seed(0)
    rollout = env.rollout(40, break_when_any_done=False)
    nxt = rollout["next"]
    # after each done the next root state is the initial one (automata reset with their env)
    done = nxt["done"].squeeze(-1)
    later = rollout["automaton_state"][:, 1:][done[:, :-1]]
    assert (later == 0).all()
    # 'safe' pays -1 exactly when an episode is ended by stepping on blue (cell 2)
    blue = nxt["position"] == 2
    assert torch.equal(nxt["bolt_reward"][..., 0] == -1.0, blue)
    assert torch.equal(nxt["terminated"].squeeze(-1), blue | (nxt["position"] == 3))


def reference_run(bolts: MultiBolt, actions: list[list[int]]):
    steps, _ = drive(make_env("corridor", "corridor-8", bolts, num_envs=2), actions)
    return steps


@pytest.mark.parametrize("where", ["inside", "outside"])
@pytest.mark.parametrize("kind", ["serial", "parallel"])
def test_serial_and_parallel_envs_give_the_batched_results(kind, where) -> None:
    """One worker holding a batch of 2, with the transform in the worker or on the outer env."""
    bolts = MultiBolt([BLUE_THEN_RED, GREEN, NEVER_BLUE])
    make = functools.partial(make_env, "corridor", "corridor-8", bolts, num_envs=2)
    if where == "outside":
        fluents = bolts.fluent_factory()
        make = functools.partial(plugins.load("envs", "corridor"), "corridor-8", num_envs=2, fluents=fluents)
    # fork: a spawned worker re-imports torch, which costs seconds on a loaded machine
    batched = SerialEnv(1, make) if kind == "serial" else ParallelEnv(1, make, mp_start_method="fork")
    env = batched if where == "inside" else TransformedEnv(batched, BoltTransform(bolts))
    try:
        check_env_specs(env)
        assert env.batch_size == (1, 2)
        actions = [[1, 0], [1, 1], [0, 1], [1, 1], [1, 0]]
        steps, _ = drive(env, [[row] for row in actions])
        expected = reference_run(bolts, actions)
        for key in ("automaton_state", "automaton_onehot", "bolt_reward", "reward", "done", "terminated"):
            assert torch.equal(steps[key][0], expected[key]), key
        assert expected["bolt_reward"].abs().sum() > 0
    finally:
        env.close()


def test_any_batch_shape() -> None:
    bolts = MultiBolt([BLUE_THEN_RED, GREEN])
    env = SerialEnv(2, functools.partial(make_env, "corridor", "corridor-8", bolts, num_envs=3))
    check_env_specs(env)
    steps, _ = drive(env, [[[1, 1, 0], [0, 1, 1]]] * 2)
    assert steps["automaton_state"].shape == (2, 3, 2, 2)
    assert steps["bolt_reward"][..., 1].tolist() == [
        [[0.5, 0.5], [0.5, 0.5], [0.0, 0.0]],
        [[0.0, 0.0], [0.5, 0.5], [0.5, 0.5]],
    ]
    env.close()


def test_keep_fluents_for_debugging() -> None:
    base = plugins.load("envs", "corridor")("corridor-8", num_envs=1, fluents=GREEN.fluent_factory())
    env = TransformedEnv(base, BoltTransform(GREEN, keep_fluents=True))
    check_env_specs(env)
    assert env.reset()["fluents"].tolist() == [[False]]


def test_misconfigured_envs_are_explained() -> None:
    bare = plugins.load("envs", "corridor")("corridor-8", num_envs=1)
    with pytest.raises(BoltError, match=r"declares no 'fluents'.*fluent_factory"):
        TransformedEnv(bare, BoltTransform(GREEN)).observation_spec  # noqa: B018
    wrong = plugins.load("envs", "corridor")("corridor-8", num_envs=1, fluents=BLUE_THEN_RED.fluent_factory())
    with pytest.raises(BoltError, match=r"has 2 entries but the bolts read 1 atoms \('at_green',\)"):
        TransformedEnv(wrong, BoltTransform(GREEN)).observation_spec  # noqa: B018
