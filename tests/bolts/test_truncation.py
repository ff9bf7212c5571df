"""Reward modes and truncation: a reward paid because an episode ended is never bootstrapped past that end.

The farming case of a bolt paying ``terminal``: a policy that satisfies the bolt and then idles until the
time limit would collect the bolt's reward on the truncation *and* the bootstrapped value that expects it
again — more than a policy that satisfies the bolt and completes the mission. Proved here on hand-driven
episodes of the corridor plugin's real env, with torchrl's GAE (the estimator PPO trains on).
"""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.envs.utils import step_mdp
from torchrl.objectives.value import GAE

from rbplatform.bolts import Bolt
from rbplatform.transform import make_env

GAMMA = 0.99
MAX_STEPS = 16
FINISH = [1] * 7  # right to the end of corridor-8 (cell 7): green at cell 1, then the mission's success
IDLE = [1] + [0, 1] * 7 + [0]  # onto green, then back and forth until the time limit (16 steps)


def green(mode: str, **options) -> Bolt:
    return Bolt([("F at_green", 1.0)], fluents="corridor", mode=mode, name="green", **options)


def episode(bolt: Bolt, actions: list[int]) -> TensorDict:
    """One driven episode as a ``[1, T]`` tensordict (root and ``next`` entries), as a collector gives it."""
    env = make_env("corridor", "corridor-8", bolt, num_envs=1, max_steps=MAX_STEPS)
    td, steps = env.reset(), []
    for action in actions:
        td["action"] = torch.tensor([action])
        td = env.step(td)
        steps.append(td.clone())
        td = step_mdp(td)
    assert steps[-1]["next", "done"].all()
    return torch.stack(steps, -1)


class Constant(torch.nn.Module):
    def __init__(self, value: float):
        super().__init__()
        self.value = value

    def forward(self, position: torch.Tensor) -> torch.Tensor:
        return torch.full((*position.shape, 1), self.value)


def discounted_return(td: TensorDict, value: float) -> float:
    """GAE's λ = 1 value target at the first step, with a critic that says ``value`` everywhere."""
    critic = TensorDictModule(Constant(value), in_keys=["position"], out_keys=["state_value"])
    gae = GAE(gamma=GAMMA, lmbda=1.0, value_network=critic, deactivate_vmap=True)
    return float(gae(td.clone())["value_target"][0, 0])


@pytest.mark.parametrize("mode", ["terminal", "shaping"])
def test_a_truncation_is_the_end_of_the_task_for_a_bolt_paid_at_the_end(mode):
    idle = episode(green(mode), IDLE)
    last = idle[0, -1]["next"]
    assert last["truncated"].item() and last["terminated"].item() and last["done"].item()
    assert not idle[0, :-1]["next", "terminated"].any()
    assert last["bolt_satisfied"].item()


@pytest.mark.parametrize(
    ("mode", "options"),
    [("on_accept", {}), ("every_step", {}), ("progress", {}), ("shaping", {"shaping_base": "on_accept"})],
)
def test_modes_paid_on_transitions_keep_the_truncation_bootstrapped(mode, options):
    last = episode(green(mode, **options), IDLE)[0, -1]["next"]
    assert last["truncated"].item() and not last["terminated"].item()


def test_terminal_pays_once_and_idling_to_the_time_limit_earns_less_than_finishing():
    finish, idle = episode(green("terminal"), FINISH), episode(green("terminal"), IDLE)
    assert finish["next", "reward"].squeeze().tolist() == [0.0] * 6 + [2.0]  # mission 1 + bolt 1, at the end
    assert idle["next", "reward"].squeeze().tolist() == [0.0] * 15 + [1.0]  # the bolt's 1 on the truncation
    for value in (0.0, 5.0, 100.0):  # whatever the critic believes, nothing is bootstrapped past either end
        assert discounted_return(finish, value) == pytest.approx(2.0 * GAMMA**6, abs=1e-4)
        assert discounted_return(idle, value) == pytest.approx(GAMMA**15, abs=1e-4)
    # what bootstrapping the truncation would have made of it: r + γ V(s') on top, so a confident critic
    # prefers idling to finishing, and it learns to be confident from the idling itself
    assert GAMMA**15 * (1.0 + GAMMA * 100.0) > 2.0 * GAMMA**6


def test_an_on_accept_bolt_cannot_be_farmed_by_idling_either():
    """Paid on the transition into acceptance, once: the bootstrapped truncation adds only the critic's
    estimate of the *mission's* future, as without a bolt."""
    idle = episode(green("on_accept"), IDLE)
    assert idle["next", "bolt_reward"].squeeze().tolist() == [1.0] + [0.0] * 15
    assert discounted_return(idle, 0.0) == pytest.approx(1.0)
    assert discounted_return(idle, 10.0) == pytest.approx(1.0 + GAMMA**16 * 10.0, abs=1e-4)
