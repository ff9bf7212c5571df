"""The MiniGrid actor-critic that MiniGrid users start from: a small CNN over the raw view, tanh heads.

The architecture of the MiniGrid baselines (Willems' *rl-starter-files*, trained with torch-ac, and the
MiniGrid documentation's PPO example): three 2×2 convolutions (16, 32, 64 channels, a 2×2 max-pool after
the first) over the 7×7×3 view as floats, giving a 64-dimensional embedding, then 64-unit tanh actor and
critic heads. Optionally (``text=True``) a GRU over the instruction is joined to the embedding, as the
baselines' ``--text`` option does. As with every rbplatform agent, the bolts' automaton one-hot is joined
to the embedding before the heads. No memory (the baselines' ``--recurrence 1``).

It is ~10× cheaper per frame than the BabyAI FiLM agent; it is the agent to compare PPO implementations
with, and a fast one for levels whose instruction does not vary.
"""

from __future__ import annotations

import torch
from torch import nn
from torchrl.data import Composite, TensorSpec

from rbplatform.agents.babyai import InstructionGRU, vocabulary_size
from rbplatform.agents.base import (
    ActorCritic,
    AgentError,
    automaton_size,
    build_actor_critic,
    init_linear,
    num_actions,
)
from rbplatform.keys import ACTION_MASK, AUTOMATON_ONEHOT, IMAGE, MISSION


class SpanningConv2d(nn.Conv2d):
    """A ``Conv2d`` that, on an input exactly its kernel's size, is computed as the one matmul it is.

    At a 7×7 view the baselines' last convolution sees a 2×2 input with a 2×2 kernel: one output cell, a
    linear map of the flattened input (weights flattened in the same channel-row-column order). Its
    parameters and state dict are the ``Conv2d``'s; other input sizes take ``Conv2d.forward``.
    """

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if tuple(x.shape[-2:]) != self.kernel_size or self.padding != (0, 0) or self.groups != 1:
            return super().forward(x)
        out = nn.functional.linear(x.flatten(-3), self.weight.flatten(1), self.bias)
        return out.reshape(*out.shape, 1, 1)


class MiniGridNetwork(nn.Module):
    """``(image[, mission][, automaton_onehot]) -> (logits, value)`` over any leading batch shape."""

    def __init__(
        self,
        n_actions: int,
        view: tuple[int, int] = (7, 7),
        automaton_dim: int = 0,
        vocab_size: int = 0,
        word_dim: int = 32,
        text_dim: int = 128,
        head_hidden: int = 64,
    ):
        super().__init__()
        # the baselines' layers, computed faster: the pool before the ReLU (max and ReLU commute, values
        # and gradients alike, and the ReLU then runs on a quarter of the elements) and the last
        # convolution as the matmul it is; parameter names are the baselines' (conv.0, conv.3, conv.5)
        self.conv = nn.Sequential(
            nn.Conv2d(3, 16, 2),
            nn.MaxPool2d(2),
            nn.ReLU(),
            nn.Conv2d(16, 32, 2),
            nn.ReLU(),
            SpanningConv2d(32, 64, 2),
            nn.ReLU(),
            nn.Flatten(),
        )
        height, width = ((v - 1) // 2 - 2 for v in view)
        if height < 1 or width < 1:
            raise AgentError(f"the minigrid agent needs a view of at least 7x7 cells, got {view}")
        self.text = InstructionGRU(vocab_size, word_dim, text_dim) if vocab_size else None
        self.automaton_dim = automaton_dim
        embedding = 64 * height * width + (text_dim if vocab_size else 0) + automaton_dim
        self.actor = nn.Sequential(
            nn.Linear(embedding, head_hidden), nn.Tanh(), nn.Linear(head_hidden, n_actions)
        )
        self.critic = nn.Sequential(nn.Linear(embedding, head_hidden), nn.Tanh(), nn.Linear(head_hidden, 1))
        init_linear(self)
        nn.init.orthogonal_(self.actor[-1].weight, gain=0.01)
        nn.init.orthogonal_(self.critic[-1].weight, gain=1.0)

    def forward(self, image: torch.Tensor, *rest: torch.Tensor):
        batch = image.shape[:-3]
        x = image.reshape(-1, *image.shape[-3:]).permute(0, 3, 1, 2).float()
        parts = [self.conv(x)]
        rest_iter = iter(rest)
        if self.text is not None:
            mission = next(rest_iter)
            parts.append(self.text(mission.reshape(-1, mission.shape[-1])))
        if self.automaton_dim:
            parts.append(next(rest_iter).reshape(-1, self.automaton_dim).float())
        embedding = torch.cat(parts, -1) if len(parts) > 1 else parts[0]
        logits, value = self.actor(embedding), self.critic(embedding)
        return logits.reshape(*batch, -1), value.reshape(*batch, 1)


def make_minigrid_agent(
    observation_spec: Composite,
    action_spec: TensorSpec,
    *,
    text: bool = False,
    word_dim: int = 32,
    text_dim: int = 128,
    head_hidden: int = 64,
    vocab_size: int | None = None,
) -> ActorCritic:
    """MiniGrid-baseline CNN actor-critic over ``image`` (+ ``mission`` if ``text``, + the automaton)."""
    needed = [IMAGE] + ([MISSION] if text else [])
    missing = [k for k in needed if k not in observation_spec]
    if missing:
        raise AgentError(
            f"the minigrid agent needs observation keys {missing} that this environment lacks "
            f"(it has {sorted(map(str, observation_spec.keys()))}); try agent=mlp"
        )
    image_shape = observation_spec[IMAGE].shape[-3:]
    if len(image_shape) != 3 or image_shape[-1] != 3:
        raise AgentError(f"the minigrid agent needs an image of shape [H, W, 3], got {list(image_shape)}")
    a_dim = automaton_size(observation_spec)
    network = MiniGridNetwork(
        num_actions(action_spec),
        view=(int(image_shape[0]), int(image_shape[1])),
        automaton_dim=a_dim,
        vocab_size=(vocab_size or vocabulary_size(observation_spec, None)) if text else 0,
        word_dim=word_dim,
        text_dim=text_dim,
        head_hidden=head_hidden,
    )
    in_keys = [IMAGE] + ([MISSION] if text else []) + ([AUTOMATON_ONEHOT] if a_dim else [])
    return build_actor_critic(network, in_keys, action_spec, action_mask=ACTION_MASK in observation_spec)
