"""A plain MLP actor-critic for environments whose observations are small vectors."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn
from torchrl.data import Composite, TensorSpec

from rbplatform.agents.base import (
    AUTOMATON_KEY,
    ActorCritic,
    AgentError,
    automaton_size,
    build_actor_critic,
    init_linear,
    num_actions,
)

# what the environment and the bolts write besides observations (the automaton one-hot is added last)
NOT_INPUTS = {
    "mission",
    AUTOMATON_KEY,
    "automaton_state",
    "bolt_reward",
    "bolt_satisfied",
    "bolt_violated",
    "bolt_possible",
    "fluents",
    "success",
}


class MLPNetwork(nn.Module):
    """Concatenates its (flattened, float) inputs and feeds two MLP heads: ``-> (logits, value)``."""

    def __init__(
        self, in_dims: Sequence[int], event_ndims: Sequence[int], n_actions: int, hidden: int, layers: int
    ):
        super().__init__()
        self.in_dims = list(in_dims)
        self.event_ndims = list(event_ndims)

        def mlp(out: int) -> nn.Sequential:
            mods: list[nn.Module] = []
            width = sum(in_dims)
            for _ in range(layers):
                mods += [nn.Linear(width, hidden), nn.Tanh()]
                width = hidden
            return nn.Sequential(*mods, nn.Linear(width, out))

        self.actor, self.critic = mlp(n_actions), mlp(1)
        init_linear(self)
        nn.init.orthogonal_(self.actor[-1].weight, gain=0.01)

    def forward(self, *inputs: torch.Tensor):
        batch = inputs[0].shape[: inputs[0].ndim - self.event_ndims[0]]
        flat = [x.reshape(*batch, -1).float() for x in inputs]
        x = torch.cat(flat, -1)
        return self.actor(x), self.critic(x)


def make_mlp_agent(
    observation_spec: Composite,
    action_spec: TensorSpec,
    *,
    in_keys: Sequence[str] | None = None,
    hidden: int = 64,
    layers: int = 2,
) -> ActorCritic:
    """MLP actor-critic over ``in_keys`` (default: every numeric observation except ``mission`` text)."""
    keys = (
        list(in_keys)
        if in_keys
        else [
            str(k) for k, spec in observation_spec.items() if k not in NOT_INPUTS and spec.dtype != torch.bool
        ]
    )
    unknown = [k for k in keys if k not in observation_spec]
    if unknown or not keys:
        raise AgentError(
            f"mlp agent: unknown observation keys {unknown} (the env has {list(observation_spec.keys())})"
        )
    batch_ndim = len(observation_spec.shape)
    event_shapes = [observation_spec[k].shape[batch_ndim:] for k in keys]
    dims = [int(torch.Size(s).numel()) if len(s) else 1 for s in event_shapes]
    if automaton_size(observation_spec):
        keys.append(AUTOMATON_KEY)
        dims.append(automaton_size(observation_spec))
        event_shapes.append(torch.Size([dims[-1]]))
    network = MLPNetwork(dims, [len(s) for s in event_shapes], num_actions(action_spec), hidden, layers)
    return build_actor_critic(network, keys, action_spec)
