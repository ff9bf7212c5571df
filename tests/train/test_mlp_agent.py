"""The ``mlp`` agent: which keys it reads, how each spec is encoded, and what it says about it."""

from __future__ import annotations

import pytest
import torch
from torchrl.data import Binary, Bounded, Categorical, Composite, MultiCategorical, OneHot, Unbounded

from rbplatform import plugins
from rbplatform.agents.base import AgentError
from rbplatform.agents.mlp import Input, make_mlp_agent
from rbplatform.bolts import Bolt
from rbplatform.transform import make_env

B = 2  # sub-environments
ACTIONS = Categorical(3, shape=(B,))


def spec(**keys) -> Composite:
    return Composite(keys, shape=(B,))


@pytest.fixture(scope="module")
def corridor():
    return plugins.load("envs", "corridor")("corridor-4", num_envs=B)


def test_the_corridor_position_is_a_one_hot_and_the_policy_acts_on_a_rollout(corridor):
    agent = make_mlp_agent(corridor.observation_spec, corridor.action_spec)
    assert agent.network.inputs == (Input("position", "one-hot", 4, (4,)),)  # success is not an input
    assert agent.network.summary == "mlp reads position (one-hot of 4)"
    x = agent.network.encode(torch.tensor([3, 0]))
    assert torch.equal(x, torch.tensor([[0.0, 0, 0, 1], [1, 0, 0, 0]]))
    rollout = corridor.rollout(6, agent.policy, break_when_any_done=False)  # episodes may end early
    assert rollout["action"].shape == (B, 6) and rollout["logits"].shape == (B, 6, 2)
    out = agent.value(agent.policy(rollout.clone()))  # any leading batch shape: [B, T]
    assert out["state_value"].shape == (B, 6, 1)
    # the heads read exactly the one-hot of the position
    one_hot = torch.nn.functional.one_hot(rollout["position"], 4).float()
    assert torch.allclose(agent.network.actor(one_hot), rollout["logits"])


def test_a_bolted_corridor_adds_the_automaton_one_hot_last():
    back = Bolt([("F(at_blue & X at_green)", 1.0)], fluents="corridor", name="back")
    env = make_env("corridor", "corridor-8", back, num_envs=2, seed=0)
    agent = plugins.load("agents", "mlp")(env.observation_spec, env.action_spec)
    n = env.observation_spec["automaton_onehot"].shape[-1]
    assert [i.key for i in agent.network.inputs] == ["position", "automaton_onehot"]
    assert agent.network.summary == f"mlp reads position (one-hot of 8), automaton_onehot ({n})"
    td = env.reset()
    out = agent.value(agent.policy(td))
    assert out["logits"].shape == (2, 2) and out["state_value"].shape == (2, 1)
    # the automaton reaches the heads: another automaton state, another value
    other = td.clone()
    other["automaton_onehot"] = other["automaton_onehot"].roll(1, -1)
    assert not torch.allclose(agent.value(other)["state_value"], out["state_value"])


def test_each_spec_is_encoded_exactly():
    obs = spec(
        speed=Unbounded(shape=(B, 2), dtype=torch.float32),
        flags=Binary(n=2, shape=(B, 2), dtype=torch.bool),
        bits=Binary(n=3, shape=(B, 3)),  # int8, still one 0/1 per element
        cells=Categorical(3, shape=(B, 2)),  # two ints in 0..2: two one-hots of 3
        pair=Bounded(low=torch.tensor([[1, 0]] * B), high=torch.tensor([[2, 3]] * B), dtype=torch.int64),
        dice=MultiCategorical([2, 3], shape=(B, 2)),
        choice=OneHot(3, shape=(B, 3), dtype=torch.int64),  # already a one-hot: as 0/1
        success=Binary(n=1, shape=(B, 1), dtype=torch.bool),
        bolt_reward=Unbounded(shape=(B, 1)),
        mission=Bounded(0, 10, shape=(B, 4), dtype=torch.int64),
    )
    agent = make_mlp_agent(obs, ACTIONS)
    net = agent.network
    assert net.inputs == (
        Input("speed", "float", 2),
        Input("flags", "0/1", 2),
        Input("bits", "0/1", 3),
        Input("cells", "one-hot", 6, (3, 3)),
        Input("pair", "one-hot", 6, (2, 4)),
        Input("dice", "one-hot", 5, (2, 3)),
        Input("choice", "0/1", 3),
    )
    assert net.summary == (
        "mlp reads speed (2), flags (2 × 0/1), bits (3 × 0/1), cells (2 one-hots of 3), "
        "pair (2 one-hots of 2..4, 6 wide), dice (2 one-hots of 2..3, 5 wide), choice (3 × 0/1)"
    )
    assert net.actor[0].in_features == 27
    x = net.encode(
        torch.tensor([[0.5, -2.0], [1.0, 0.0]]),
        torch.tensor([[True, False], [False, True]]),
        torch.tensor([[1, 0, 1], [0, 0, 0]], dtype=torch.int8),
        torch.tensor([[2, 0], [1, 1]]),
        torch.tensor([[1, 3], [2, 0]]),
        torch.tensor([[1, 2], [0, 0]]),
        torch.tensor([[0, 0, 1], [1, 0, 0]]),
    )
    expected = [
        [0.5, -2.0, 1, 0, 1, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1, 0, 0, 1],
        [1.0, 0.0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 1, 1, 0, 0, 0, 1, 0, 1, 0, 0, 1, 0, 0],
    ]
    assert torch.equal(x, torch.tensor(expected))
    values = [obs[i.key].rand() for i in net.inputs]
    values[4] = torch.tensor([[2, 3], [3, 0]])  # pair, second row: 3 is outside 1..2
    with pytest.raises(AgentError, match=r"'pair' holds 3, outside its spec's range 1..2 \(element 0\)"):
        net.encode(*values)


def test_bool_observations_are_read_and_the_automaton_comes_last():
    obs = spec(
        automaton_onehot=Bounded(0.0, 1.0, shape=(B, 5)),
        automaton_state=Bounded(0, 4, shape=(B, 1), dtype=torch.int64),
        door_open=Categorical(2, shape=(B, 1), dtype=torch.bool),
        position=Categorical(8, shape=(B,)),
    )
    agent = make_mlp_agent(obs, ACTIONS)
    assert agent.network.summary == "mlp reads door_open (0/1), position (one-hot of 8), automaton_onehot (5)"
    td = obs.rand()
    out = agent.policy(td)
    assert out["logits"].shape == (B, 3)
    flipped = td.clone()
    flipped["door_open"] = ~flipped["door_open"]
    assert not torch.allclose(agent.policy(flipped)["logits"], out["logits"])


@pytest.mark.parametrize(
    ("observation", "message"),
    [
        (Unbounded(shape=(B, 1), dtype=torch.int64), r"'steps' is an integer \(UnboundedDiscrete"),
        (Categorical(-1, shape=(B,)), r"'steps' is an integer \(Categorical.*without a known range"),
        (Bounded(0, 999, shape=(B,), dtype=torch.int64), r"'steps' takes up to 1000 values .*than the 256"),
        (Composite(a=Unbounded(shape=(B, 1)), shape=(B,)), r"'steps' is nested"),
    ],
)
def test_an_observation_it_cannot_encode_is_an_error_saying_what_to_do(observation, message):
    obs = spec(position=Categorical(8, shape=(B,)), steps=observation)
    with pytest.raises(AgentError, match=message) as info:
        make_mlp_agent(obs, ACTIONS)
    assert "++agent.options.in_keys=[position]" in str(info.value)


def test_in_keys_and_as_float_choose_what_is_read_and_how():
    obs = spec(position=Categorical(8, shape=(B,)), steps=Unbounded(shape=(B, 1), dtype=torch.int64))
    assert make_mlp_agent(obs, ACTIONS, in_keys=["position"]).network.summary == (
        "mlp reads position (one-hot of 8)"
    )
    net = make_mlp_agent(obs, ACTIONS, as_float=["steps"]).network
    assert net.summary == "mlp reads position (one-hot of 8), steps (as a number)"
    assert torch.equal(
        net.encode(torch.tensor([1, 0]), torch.tensor([[7], [30]]))[:, -1], torch.tensor([7.0, 30])
    )
    with pytest.raises(AgentError, match=r"unknown observation keys \['postion'\]"):
        make_mlp_agent(obs, ACTIONS, in_keys=["postion"])
    with pytest.raises(AgentError, match=r"as_float names \['position'\], which are not integer"):
        make_mlp_agent(spec(position=Unbounded(shape=(B,))), ACTIONS, as_float=["position"])
    with pytest.raises(AgentError, match=r"as_float names \['steps'\], which it does not read"):
        make_mlp_agent(obs, ACTIONS, in_keys=["position"], as_float=["steps"])
    with pytest.warns(UserWarning, match=r"in_keys names \['success'\]"):
        make_mlp_agent(
            spec(success=Binary(n=1, shape=(B, 1), dtype=torch.bool)), ACTIONS, in_keys=["success"]
        )
    with pytest.raises(AgentError, match="nothing to read"):
        make_mlp_agent(spec(success=Binary(n=1, shape=(B, 1), dtype=torch.bool)), ACTIONS)


def test_a_very_wide_one_hot_input_is_a_warning():
    obs = spec(image=Bounded(0, 255, shape=(B, 7, 7, 3), dtype=torch.uint8))
    with pytest.warns(
        UserWarning, match=r"one-hot inputs are 37632 wide \(mlp reads image \(147 one-hots of 256\)"
    ):
        make_mlp_agent(obs, ACTIONS, hidden=8, layers=1)
