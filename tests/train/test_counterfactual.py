"""Counterfactual automaton experience: exact targets on driven corridor frames, and a run that learns."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from rbplatform import plugins
from rbplatform.bolt_tables import BoltTables
from rbplatform.bolts import Bolt, MultiBolt
from rbplatform.errors import RbpError
from rbplatform.keys import AUTOMATON_STATE
from rbplatform.train.app import run
from rbplatform.train.counterfactual import CounterfactualCritic
from rbplatform.transform import make_env

from .test_train import CORRIDOR, STEP_BACK

GAMMA = 0.9
BOLTS = [
    Bolt([("F(at_blue & X at_green)", 1.0)], fluents="corridor", mode="on_accept", name="back"),
    Bolt([("G !at_yellow", 0.0)], fluents="corridor", violation=-0.5, name="no_yellow"),
]


def frames(mode_bolts=BOLTS, steps=40):
    """Sampled frames of an untrained mlp agent on the corridor, flat ``[N]``, fluents kept."""
    env = make_env("corridor", "corridor-8", mode_bolts, num_envs=4, seed=0, keep_fluents=True, max_steps=12)
    agent = plugins.load("agents", "mlp")(env.observation_spec, env.action_spec)
    torch.manual_seed(1)
    with set_exploration_type(ExplorationType.RANDOM):
        batch = env.rollout(steps, agent.acting_policy, break_when_any_done=False)
    return agent, batch.reshape(-1)


def critic(agent, bolts=BOLTS, states=3) -> CounterfactualCritic:
    return CounterfactualCritic(agent, BoltTables(MultiBolt(bolts)), GAMMA, 1.0, states)


def test_at_the_real_automaton_state_the_counterfactual_is_the_real_transition():
    agent, batch = frames()
    cf = critic(agent, states=1)
    actual = batch[AUTOMATON_STATE].unsqueeze(1)
    target, nxt = cf.targets(batch, actual)
    assert torch.equal(nxt[:, 0], batch["next", AUTOMATON_STATE])  # the bolts' own next states
    with torch.no_grad():
        value_next = agent.value(batch["next"].clone())["state_value"].squeeze(-1)
    stop = batch["next", "terminated"].squeeze(-1).float()
    expected = batch["next", "reward"].squeeze(-1) + GAMMA * (1 - stop) * value_next
    assert torch.allclose(target[:, 0], expected, atol=1e-6)  # reward and bootstrap exactly as recorded


def test_from_another_state_the_bolts_are_replayed_on_the_frames_fluents():
    agent, batch = frames()
    cf = critic(agent)
    states = cf.sample_states(batch.shape[0], torch.Generator().manual_seed(0))
    assert states.shape == (batch.shape[0], 3, 2)
    assert (states >= 0).all() and (states < cf.radices).all()
    _, nxt = cf.targets(batch, states)
    tables = BoltTables(MultiBolt(BOLTS))
    for i in range(0, batch.shape[0], 7):
        for j in range(3):
            step = tables.step(states[i, j], batch["next", "fluents"][i], batch["next", "done"][i])
            assert torch.equal(nxt[i, j], step.state)
    assert (states != batch[AUTOMATON_STATE].unsqueeze(1)).any()  # other states than the real ones were drawn


def test_the_loss_trains_the_critic_at_the_other_states_only_through_its_value():
    agent, batch = frames()
    cf = critic(agent)
    loss = cf.loss(batch, torch.Generator().manual_seed(0))
    assert loss.ndim == 0 and loss > 0
    loss.backward()
    grads = {name: p.grad for name, p in agent.network.named_parameters()}
    assert any(g is not None and g.abs().sum() > 0 for g in grads.values())


def test_what_it_cannot_replay_is_refused():
    agent, _ = frames()
    stopping = [Bolt([("G !at_yellow", 0.0)], fluents="corridor", terminate_on_violation=True, name="stop")]
    with pytest.raises(RbpError, match="terminate_on_violation"):
        critic(agent, stopping)


def test_a_run_with_counterfactual_experience_learns_the_bolt(make_cfg, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # the corridor run of test_train's bolt-learning test, with the counterfactual critic on
    cfg = make_cfg(
        *CORRIDOR,
        STEP_BACK,
        "algo.total_frames=6144",
        "seed=3",
        "eval.greedy=true",
        "algo.counterfactual_coeff=0.5",
    )
    metrics = run(cfg)
    assert metrics["eval/success_rate"] == 1.0 and metrics["eval/bolt_back_satisfaction"] >= 0.9
