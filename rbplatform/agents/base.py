"""What every agent is: a torch trunk producing action logits and a state value, wrapped for torchrl."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase
from tensordict.nn.probabilistic import InteractionType, interaction_type
from torch import nn
from torch.distributions import Categorical
from torchrl.data import Composite, TensorSpec, Unbounded
from torchrl.envs import Compose, EnvBase, InitTracker, TensorDictPrimer, TransformedEnv
from torchrl.modules import ProbabilisticActor, ValueOperator

from rbplatform.errors import RbpError
from rbplatform.keys import ACTION_MASK, AUTOMATON_ONEHOT, IS_INIT, RECURRENT_STATE


class AgentError(RbpError):
    """An agent that cannot be built for the given environment."""


@dataclass
class ActorCritic:
    """The torchrl view of an agent: ``policy`` samples actions, ``value`` estimates returns.

    ``network`` holds every parameter once (policy and value may share a trunk), for optimisers and
    checkpoints. ``sampler``, when given, acts exactly as ``policy`` does at a fraction of its cost per
    call (see :class:`Sampler`); collection and evaluation run :attr:`acting_policy`, the loss ``policy``.
    """

    policy: ProbabilisticActor
    value: ValueOperator
    network: nn.Module
    memory: int = 0  # size of the recurrent state (0: a memoryless agent)
    sampler: TensorDictModuleBase | None = None

    def parameters(self):
        return self.network.parameters()

    @property
    def acting_policy(self) -> TensorDictModuleBase:
        """What collectors and evaluation call: ``sampler`` if the agent has one, else ``policy``."""
        return self.sampler if self.sampler is not None else self.policy

    def wrap_env(self, env: EnvBase) -> EnvBase:
        """``env`` with what the agent needs besides observations: for memory, its state and ``is_init``."""
        return with_memory(env, self.memory)


def with_memory(env: EnvBase, memory: int) -> EnvBase:
    """``env`` carrying a recurrent state of ``memory`` floats (zeros at each reset) and ``is_init``."""
    if not memory:
        return env
    primer = TensorDictPrimer({RECURRENT_STATE: Unbounded(shape=(memory,))}, expand_specs=True)
    return TransformedEnv(env, Compose(InitTracker(), primer))


class Memory(nn.Module):
    """A GRU cell over the frames' embeddings, the BabyAI agents' memory.

    Step by step (collection, advantages) each frame reads the state stored with it, so any batch of frames
    is one call. Inside :func:`unrolled` (the PPO loss) a batch is ``[chunks, L]`` consecutive frames of one
    environment: the state is carried through the chunk from its first stored one, reset to zero where an
    episode starts, and gradients flow through the L steps (truncated backpropagation through time).
    """

    def __init__(self, size_in: int, size: int):
        super().__init__()
        self.cell = nn.GRUCell(size_in, size)
        self.unroll = False

    def forward(
        self, x: torch.Tensor, state: torch.Tensor, is_init: torch.Tensor, batch: torch.Size
    ) -> torch.Tensor:
        """``x [N, E]``, ``state [N, H]``, ``is_init [N]`` over the flattened ``batch``: the new states."""
        if not self.unroll:
            return self.cell(x, state)
        if len(batch) < 2:
            raise AgentError("an unrolled memory needs frames shaped [chunks, steps]")
        steps = batch[-1]
        x = x.reshape(-1, steps, x.shape[-1])
        init = is_init.reshape(-1, steps, 1)
        h = state.reshape(-1, steps, state.shape[-1])[:, 0]
        out = []
        for t in range(steps):
            h = self.cell(x[:, t], torch.where(init[:, t], torch.zeros_like(h), h))
            out.append(h)
        return torch.stack(out, 1).reshape(-1, h.shape[-1])


@contextlib.contextmanager
def unrolled(network: nn.Module) -> Iterator[None]:
    """Within the block the network's memories run over chunks of consecutive frames (:class:`Memory`)."""
    memories = [m for m in network.modules() if isinstance(m, Memory)]
    for m in memories:
        m.unroll = True
    try:
        yield
    finally:
        for m in memories:
            m.unroll = False


class SharedForward(nn.Module):
    """A two-headed network that remembers its last forward pass.

    PPO's loss calls the actor and then the critic on the same minibatch; with a shared trunk that would
    run the trunk twice. The memo returns the first pass's outputs (graph included) to the second call
    when the inputs are the very same tensors, unmodified, the parameters have not changed since, and the
    grad mode is the same — so the result is exactly what a fresh pass would compute.
    """

    def __init__(self, network: nn.Module, masked: bool = False):
        super().__init__()
        self.network = network
        self.masked = masked  # the last input is an action mask: masked actions' logits become the minimum
        self._memo: tuple[tuple[torch.Tensor, ...], tuple[int, ...], tuple[torch.Tensor, ...]] | None = None
        self._parameters_seen: tuple[torch.Tensor, ...] | None = None
        self._memories = [m for m in network.modules() if isinstance(m, Memory)]

    def _versions(self, inputs: tuple[torch.Tensor, ...]) -> tuple[int, ...]:
        if self._parameters_seen is None:  # walking the module tree on every call costs more than the rest
            self._parameters_seen = tuple(self.network.parameters())
        return (
            torch.is_grad_enabled(),
            *(m.unroll for m in self._memories),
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
        if self.masked:
            *inputs_, mask = inputs
            outputs = tuple(self.network(*inputs_))
            logits = outputs[0]
            outputs = (logits.masked_fill(~mask, torch.finfo(logits.dtype).min), *outputs[1:])
        else:
            outputs = tuple(self.network(*inputs))
        self._memo = (inputs, versions, outputs)
        return outputs


class _Head(nn.Module):
    """Selects outputs of a multi-headed network: ``network(*x)[index]`` (a tuple of them for a tuple)."""

    def __init__(self, shared: SharedForward, index: int | tuple[int, ...]):
        super().__init__()
        self.shared = shared
        self.index = index

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor | tuple[torch.Tensor, ...]:
        outputs = self.shared(*inputs)
        if isinstance(self.index, tuple):
            return tuple(outputs[i] for i in self.index)
        return outputs[self.index]


class Sampler(TensorDictModuleBase):
    """The categorical policy as collection and evaluation run it: one network pass and one draw.

    It computes what ``ProbabilisticActor(..., distribution_class=Categorical, return_log_prob=True)``
    computes, with the same operations (normalised logits, their softmax, ``torch.multinomial``; the mode
    when the interaction type is not ``RANDOM``), so the same random state draws the same actions; but it
    builds no distribution and reads and writes its keys directly, which at a collection step's batch
    size costs more than the network itself.
    """

    def __init__(
        self, shared: SharedForward, in_keys: Sequence[str], log_prob_key: str, memory: bool = False
    ):
        super().__init__()
        self.shared = shared
        self.in_keys = list(in_keys)
        self.memory = memory
        self.log_prob_key = log_prob_key
        self.out_keys = ["logits", "action", log_prob_key] + ([("next", RECURRENT_STATE)] if memory else [])

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        outputs = self.shared(*(tensordict.get(key) for key in self.in_keys))
        logits = outputs[0]
        log_pmf = logits - logits.logsumexp(-1, keepdim=True)  # Categorical(logits=...).logits
        probs = torch.softmax(log_pmf, -1)
        if (interaction_type() or InteractionType.DETERMINISTIC) is InteractionType.RANDOM:
            action = torch.multinomial(probs.reshape(-1, probs.shape[-1]), 1, True).reshape(probs.shape[:-1])
        else:  # the categorical's mode, which is what ProbabilisticActor's deterministic sample is
            action = probs.argmax(-1)
        tensordict.set("logits", logits)
        tensordict.set("action", action)
        tensordict.set(self.log_prob_key, log_pmf.gather(-1, action.unsqueeze(-1)).squeeze(-1))
        if self.memory:
            tensordict.set(("next", RECURRENT_STATE), outputs[2])
        return tensordict


def build_actor_critic(
    network: nn.Module,
    in_keys: Sequence[str],
    action_spec: TensorSpec,
    memory: int = 0,
    action_mask: bool = False,
) -> ActorCritic:
    """Wrap ``network(*inputs) -> (logits, value)`` as a categorical torchrl policy and value operator.

    With ``memory``, the network also reads ``recurrent_state`` and ``is_init`` (after ``in_keys``) and
    returns the next state third, which the policy writes to ``("next", "recurrent_state")``. With
    ``action_mask`` the policy also reads ``action_mask`` (a shield's, :mod:`rbplatform.shield`) and gives
    the actions it masks probability 0; the network never sees it. Pass
    ``action_mask=ACTION_MASK in observation_spec``.
    """
    in_keys = (
        list(in_keys)
        + ([RECURRENT_STATE, IS_INIT] if memory else [])
        + ([ACTION_MASK] if action_mask else [])
    )
    shared = SharedForward(network, masked=action_mask)
    if memory:
        logits = TensorDictModule(
            _Head(shared, (0, 2)), in_keys=in_keys, out_keys=["logits", ("next", RECURRENT_STATE)]
        )
    else:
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
    sampler = Sampler(shared, in_keys, policy.log_prob_keys[0], memory=bool(memory))
    return ActorCritic(policy=policy, value=value, network=network, memory=memory, sampler=sampler)


def num_actions(action_spec: TensorSpec) -> int:
    """The number of discrete actions of a ``Categorical`` action spec."""
    n = getattr(action_spec.space, "n", None)
    if n is None:
        raise AgentError(f"these agents need a discrete (Categorical) action space, got {action_spec}")
    return int(n)


def automaton_size(observation_spec: Composite) -> int:
    """Width of the bolts' automaton one-hot (0 for an environment without bolts)."""
    if AUTOMATON_ONEHOT not in observation_spec:
        return 0
    return int(observation_spec[AUTOMATON_ONEHOT].shape[-1])


def init_linear(module: nn.Module) -> None:
    """Orthogonal weights and zero biases, as PPO implementations usually start."""
    for m in module.modules():
        if isinstance(m, nn.Linear | nn.Conv2d):
            nn.init.orthogonal_(m.weight, gain=nn.init.calculate_gain("relu"))
            if m.bias is not None:
                nn.init.zeros_(m.bias)
