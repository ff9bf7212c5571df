"""What every agent is: a torch trunk producing action logits and a state value, wrapped for torchrl."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torch.distributions import Categorical
from torchrl.data import Composite, TensorSpec
from torchrl.modules import ProbabilisticActor, ValueOperator

from rbplatform.errors import RbpError

AUTOMATON_KEY = "automaton_onehot"


class AgentError(RbpError):
    """An agent that cannot be built for the given environment."""


@dataclass
class ActorCritic:
    """The torchrl view of an agent: ``policy`` samples actions, ``value`` estimates returns.

    ``network`` holds every parameter once (policy and value may share a trunk), for optimisers and
    checkpoints.
    """

    policy: ProbabilisticActor
    value: ValueOperator
    network: nn.Module

    def parameters(self):
        return self.network.parameters()


class SharedForward(nn.Module):
    """A two-headed network that remembers its last forward pass.

    PPO's loss calls the actor and then the critic on the same minibatch; with a shared trunk that would
    run the trunk twice. The memo returns the first pass's outputs (graph included) to the second call
    when the inputs are the very same tensors, unmodified, the parameters have not changed since, and the
    grad mode is the same — so the result is exactly what a fresh pass would compute.
    """

    def __init__(self, network: nn.Module):
        super().__init__()
        self.network = network
        self._memo: tuple[tuple[torch.Tensor, ...], tuple[int, ...], tuple[torch.Tensor, ...]] | None = None
        self._parameters_seen: tuple[torch.Tensor, ...] | None = None

    def _versions(self, inputs: tuple[torch.Tensor, ...]) -> tuple[int, ...]:
        if self._parameters_seen is None:  # walking the module tree on every call costs more than the rest
            self._parameters_seen = tuple(self.network.parameters())
        return (
            torch.is_grad_enabled(),
            *(x._version for x in inputs),
            *(p._version for p in self._parameters_seen),
        )

    def forward(self, *inputs: torch.Tensor) -> tuple[torch.Tensor, ...]:
        versions = self._versions(inputs)
        memo = self._memo
        if (
            memo is not None
            and len(memo[0]) == len(inputs)
            and all(a is b for a, b in zip(memo[0], inputs, strict=True))
            and memo[1] == versions
        ):
            return memo[2]
        outputs = tuple(self.network(*inputs))
        self._memo = (inputs, versions, outputs)
        return outputs


class _Head(nn.Module):
    """Selects one output of a two-headed network: ``network(*x)[index]``."""

    def __init__(self, shared: SharedForward, index: int):
        super().__init__()
        self.shared = shared
        self.index = index

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        return self.shared(*inputs)[self.index]


def build_actor_critic(network: nn.Module, in_keys: Sequence[str], action_spec: TensorSpec) -> ActorCritic:
    """Wrap ``network(*inputs) -> (logits, value)`` as a categorical torchrl policy and value operator."""
    in_keys = list(in_keys)
    shared = SharedForward(network)
    logits = TensorDictModule(_Head(shared, 0), in_keys=in_keys, out_keys=["logits"])
    policy = ProbabilisticActor(
        logits,
        in_keys=["logits"],
        out_keys=["action"],
        spec=action_spec,
        distribution_class=Categorical,
        # no argument checks on every distribution built (each collection step and minibatch): the
        # logits come from the network and the actions from the policy or the buffer
        distribution_kwargs={"validate_args": False},
        return_log_prob=True,
    )
    value = ValueOperator(_Head(shared, 1), in_keys=in_keys)
    return ActorCritic(policy=policy, value=value, network=network)


def num_actions(action_spec: TensorSpec) -> int:
    """The number of discrete actions of a ``Categorical`` action spec."""
    n = getattr(action_spec.space, "n", None)
    if n is None:
        raise AgentError(f"these agents need a discrete (Categorical) action space, got {action_spec}")
    return int(n)


def automaton_size(observation_spec: Composite) -> int:
    """Width of the bolts' automaton one-hot (0 for an environment without bolts)."""
    if AUTOMATON_KEY not in observation_spec:
        return 0
    return int(observation_spec[AUTOMATON_KEY].shape[-1])


def init_linear(module: nn.Module) -> None:
    """Orthogonal weights and zero biases, as PPO implementations usually start."""
    for m in module.modules():
        if isinstance(m, nn.Linear | nn.Conv2d):
            nn.init.orthogonal_(m.weight, gain=nn.init.calculate_gain("relu"))
            if m.bias is not None:
                nn.init.zeros_(m.bias)
