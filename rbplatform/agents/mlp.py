"""A plain MLP actor-critic for environments whose observations are small vectors.

**What it reads.** ``in_keys`` (``++agent.options.in_keys=[...]`` on the ``rbp-train`` command line), by
default every observation key of the environment's spec except what the environment and the bolts write
besides observations (:data:`NOT_INPUTS`: ``rbplatform.keys.NOT_FOR_AGENTS`` — ``fluents``, ``success``,
``automaton_state``, ``bolt_*`` —, the ``mission`` text tokens, and an agent's own ``recurrent_state`` /
``is_init``, a shield's ``action_mask``), in the spec's order; then ``automaton_onehot`` when the
environment has bolts — agents read the automaton only through it. Under a shield the policy obeys the mask.

**How it encodes them.** Each key is encoded from its spec, over the dimensions after the batch ones, and the
encodings are concatenated into the input vector of both heads:

- floating point: as is, flattened (``automaton_onehot`` is one);
- ``bool``, ``Binary`` or ``OneHot`` (whatever its dtype): one 0/1 float per element;
- an integer with a known finite range — ``Categorical(n)`` (values ``0..n-1``), ``MultiCategorical(nvec)``,
  or ``Bounded`` with an integer dtype (values ``low..high``, each element its own range): a one-hot per
  element, so a ``[k]`` spec of values in ``0..n-1`` is ``k`` one-hots of ``n``; at most
  :data:`MAX_CATEGORIES` (256) values per element;
- an integer key named in ``as_float`` (``++agent.options.as_float=[...]``): its value as a float;
- anything else — an integer without a usable range (``Unbounded``, ``Categorical(-1)``) or with more than
  256 values, a non-tensor or nested spec — is an :class:`~rbplatform.agents.base.AgentError` naming the key
  and what to do (leave it out with ``in_keys``, or read it as a number with ``as_float``).

The network says what it reads: ``agent.network.inputs`` is a tuple of :class:`Input` ``(key, encoding,
width)`` and ``agent.network.summary`` one line, e.g. ``mlp reads position (one-hot of 8),
automaton_onehot (5)`` (also logged at INFO). A value outside its spec's range is an error at the forward
pass, not a silently wrong one-hot. Surprises are warnings: ``in_keys`` naming a key that is not an
observation, and a one-hot input wider than :data:`WIDE_INPUT`.
"""

from __future__ import annotations

import fnmatch
import logging
import warnings
from collections.abc import Sequence
from typing import NamedTuple

import torch
from torch import nn
from torchrl.data import (
    Binary,
    Bounded,
    Categorical,
    Composite,
    MultiCategorical,
    NonTensor,
    OneHot,
    TensorSpec,
)

from rbplatform import keys
from rbplatform.agents.base import (
    ActorCritic,
    AgentError,
    build_actor_critic,
    init_linear,
    num_actions,
)
from rbplatform.keys import AUTOMATON_ONEHOT

log = logging.getLogger(__name__)

# what the environment and the bolts write besides observations (rbplatform.keys.NOT_FOR_AGENTS, and any
# other bolt_* key), the mission text, and what an agent's own wrapper adds: names or fnmatch patterns; the
# automaton one-hot is read, but added last
NOT_INPUTS = frozenset(
    {
        *keys.NOT_FOR_AGENTS,
        "bolt_*",
        keys.MISSION,
        keys.AUTOMATON_ONEHOT,
        keys.RECURRENT_STATE,
        keys.IS_INIT,
        keys.ACTION_MASK,
    }
)
MAX_CATEGORIES = 256  # the most values per element an integer key may take to be one-hot encoded
WIDE_INPUT = 4096  # one-hot inputs wider than this are warned about


def not_an_input(key: str) -> bool:
    """Whether ``key`` is one of :data:`NOT_INPUTS` (a name or a pattern there)."""
    return any(fnmatch.fnmatchcase(key, pattern) for pattern in NOT_INPUTS)


class Input(NamedTuple):
    """One key the network reads: ``encoding`` is ``float``, ``0/1``, ``one-hot`` or ``number``."""

    key: str
    encoding: str
    width: int  # its columns in the input vector
    values: tuple[int, ...] = ()  # one-hot: the number of values of each element

    def describe(self) -> str:
        """``position (one-hot of 8)``, ``automaton_onehot (5)``, ``flags (3 × 0/1)``, ..."""
        if self.encoding == "one-hot":
            k, sizes = len(self.values), sorted(set(self.values))
            if k == 1:
                return f"{self.key} (one-hot of {sizes[0]})"
            if len(sizes) == 1:
                return f"{self.key} ({k} one-hots of {sizes[0]})"
            return f"{self.key} ({k} one-hots of {sizes[0]}..{sizes[-1]}, {self.width} wide)"
        if self.encoding == "0/1":
            return f"{self.key} ({self.width} × 0/1)" if self.width > 1 else f"{self.key} (0/1)"
        if self.encoding == "number":
            return f"{self.key} ({self.width} as numbers)" if self.width > 1 else f"{self.key} (as a number)"
        return f"{self.key} ({self.width})"


class _Flat(nn.Module):
    """Flattens the event dimensions, as floats."""

    def __init__(self, event_ndim: int):
        super().__init__()
        self.event_ndim = event_ndim

    def forward(self, x: torch.Tensor, batch: torch.Size) -> torch.Tensor:
        return x.reshape(*batch, -1).float()


class _OneHot(nn.Module):
    """One one-hot per element: element ``i`` in ``low[i]..high[i]`` sets column ``start[i] + x - low[i]``."""

    def __init__(self, key: str, event_ndim: int, low: torch.Tensor, high: torch.Tensor):
        super().__init__()
        self.key, self.event_ndim = key, event_ndim
        sizes = high - low + 1
        self.width = int(sizes.sum())
        self.register_buffer("low", low, persistent=False)
        self.register_buffer("high", high, persistent=False)
        self.register_buffer("start", torch.cumsum(sizes, 0) - sizes, persistent=False)

    def forward(self, x: torch.Tensor, batch: torch.Size) -> torch.Tensor:
        flat = x.reshape(*batch, -1).long()
        outside = (flat < self.low) | (flat > self.high)
        if outside.any():
            row, i = outside.reshape(-1, flat.shape[-1]).nonzero()[0].tolist()
            value = int(flat.reshape(-1, flat.shape[-1])[row, i])
            raise AgentError(
                f"mlp agent: {self.key!r} holds {value}, outside its spec's range "
                f"{int(self.low[i])}..{int(self.high[i])} (element {i}); the environment breaks its spec"
            )
        out = torch.zeros(*batch, self.width, dtype=torch.float32, device=x.device)
        return out.scatter_(-1, flat - self.low + self.start, 1.0)


class MLPNetwork(nn.Module):
    """Encodes its inputs (see the module docstring) and feeds two MLP heads: ``-> (logits, value)``.

    ``inputs`` says what it reads and how (:class:`Input`), ``summary`` the same as one line.
    """

    def __init__(
        self,
        inputs: Sequence[Input],
        encoders: Sequence[nn.Module],
        n_actions: int,
        hidden: int,
        layers: int,
    ):
        super().__init__()
        self.inputs = tuple(inputs)
        self.encoders = nn.ModuleList(encoders)

        def mlp(out: int) -> nn.Sequential:
            mods: list[nn.Module] = []
            width = sum(i.width for i in self.inputs)
            for _ in range(layers):
                mods += [nn.Linear(width, hidden), nn.Tanh()]
                width = hidden
            return nn.Sequential(*mods, nn.Linear(width, out))

        self.actor, self.critic = mlp(n_actions), mlp(1)
        init_linear(self)
        nn.init.orthogonal_(self.actor[-1].weight, gain=0.01)

    @property
    def summary(self) -> str:
        """``mlp reads position (one-hot of 8), automaton_onehot (5)``."""
        return "mlp reads " + ", ".join(i.describe() for i in self.inputs)

    def describe(self) -> str:
        return self.summary

    def encode(self, *inputs: torch.Tensor) -> torch.Tensor:
        """The input vector ``[*batch, width]`` the heads read."""
        first = self.encoders[0]
        batch = inputs[0].shape[: inputs[0].ndim - first.event_ndim]
        return torch.cat([enc(x, batch) for enc, x in zip(self.encoders, inputs, strict=True)], -1)

    def forward(self, *inputs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = self.encode(*inputs)
        return self.actor(x), self.critic(x)


def _integer_range(spec: TensorSpec, batch_ndim: int) -> tuple[torch.Tensor, torch.Tensor] | None:
    """Per event element, the lowest and highest value the spec allows (over the batch); None if unknown."""
    shape = spec.shape
    if isinstance(spec, MultiCategorical):
        low, high = torch.zeros(shape, dtype=torch.int64), torch.as_tensor(spec.nvec).expand(shape) - 1
    elif isinstance(spec, Categorical):
        n = getattr(spec.space, "n", -1)
        if n < 1:
            return None
        low, high = torch.zeros(shape, dtype=torch.int64), torch.full(shape, n - 1, dtype=torch.int64)
    elif isinstance(spec, Bounded):
        low = torch.broadcast_to(torch.as_tensor(spec.space.low), shape)
        high = torch.broadcast_to(torch.as_tensor(spec.space.high), shape)
    else:
        return None
    events = shape[batch_ndim:].numel()
    low = low.reshape(-1, events).to("cpu", torch.int64).min(0).values
    high = high.reshape(-1, events).to("cpu", torch.int64).max(0).values
    return low, high


def _encoding(
    key: str, spec: TensorSpec, batch_ndim: int, as_float: set[str], fix: str
) -> tuple[Input, nn.Module]:
    """How the network reads ``key`` (the module docstring's rules), or an AgentError saying why it cannot."""
    if isinstance(spec, Composite | NonTensor) or not isinstance(spec, TensorSpec):
        kind = "nested (a Composite)" if isinstance(spec, Composite) else "not a tensor"
        raise AgentError(f"mlp agent: observation {key!r} is {kind}, which it cannot read; {fix}")
    event = spec.shape[batch_ndim:]
    ndim, numel = len(event), event.numel()
    if spec.dtype.is_floating_point:
        return Input(key, "float", numel), _Flat(ndim)
    if spec.dtype == torch.bool or isinstance(spec, Binary | OneHot):
        return Input(key, "0/1", numel), _Flat(ndim)
    if key in as_float:
        return Input(key, "number", numel), _Flat(ndim)
    bounds = _integer_range(spec, batch_ndim)
    if bounds is None:
        raise AgentError(
            f"mlp agent: observation {key!r} is an integer ({type(spec).__name__}, {spec.dtype}) without a "
            f"known range, so it cannot be one-hot encoded; {fix}, read it as a number with "
            f"++agent.options.as_float=[{key}], or give it a Categorical/Bounded spec in the environment"
        )
    low, high = bounds
    sizes = high - low + 1
    if int(sizes.max()) > MAX_CATEGORIES:
        raise AgentError(
            f"mlp agent: observation {key!r} takes up to {int(sizes.max())} values per element "
            f"({int(low.min())}..{int(high.max())}), more than the {MAX_CATEGORIES} it one-hot encodes; "
            f"{fix}, or read it as a number with ++agent.options.as_float=[{key}]"
        )
    encoder = _OneHot(key, ndim, low, high)
    return Input(key, "one-hot", encoder.width, tuple(int(s) for s in sizes)), encoder


def make_mlp_agent(
    observation_spec: Composite,
    action_spec: TensorSpec,
    *,
    in_keys: Sequence[str] | str | None = None,
    as_float: Sequence[str] | str = (),
    hidden: int = 64,
    layers: int = 2,
) -> ActorCritic:
    """MLP actor-critic over ``in_keys`` (default: every observation), encoded as the module docstring says.

    ``as_float``: integer keys read as their value instead of one-hot.
    """
    available = list(map(str, observation_spec.keys()))
    if isinstance(in_keys, str):
        in_keys = [in_keys]
    as_float = {as_float} if isinstance(as_float, str) else {str(k) for k in as_float}
    if in_keys:
        read = [str(k) for k in in_keys]
        unknown = [k for k in read if k not in observation_spec]
        if unknown:
            raise AgentError(f"mlp agent: unknown observation keys {unknown} (the env has {available})")
        odd = [k for k in read if not_an_input(k) and k != AUTOMATON_ONEHOT]
        if odd:
            warnings.warn(
                f"mlp agent: in_keys names {odd}, which the environment or the bolts write besides "
                f"observations (agents read the automaton through {AUTOMATON_ONEHOT!r} only)",
                stacklevel=2,
            )
    else:
        read = [k for k in available if not not_an_input(k)]
    if AUTOMATON_ONEHOT in observation_spec and AUTOMATON_ONEHOT not in read:
        read.append(AUTOMATON_ONEHOT)
    if not read:
        raise AgentError(f"mlp agent: nothing to read: the env has only {available}")
    not_read = sorted(as_float - set(read))
    if not_read:
        raise AgentError(f"mlp agent: as_float names {not_read}, which it does not read (it reads {read})")

    batch_ndim = len(observation_spec.shape)
    plans = []
    for key in read:
        others = ",".join(k for k in read if k != key)
        fix = f"leave it out with ++agent.options.in_keys=[{others}]" if others else "use another agent"
        plans.append(_encoding(key, observation_spec[key], batch_ndim, as_float, fix))
    not_integer = sorted(i.key for i, _ in plans if i.key in as_float and i.encoding != "number")
    if not_integer:
        raise AgentError(f"mlp agent: as_float names {not_integer}, which are not integer observations")
    inputs, encoders = zip(*plans, strict=True)
    network = MLPNetwork(inputs, encoders, num_actions(action_spec), hidden, layers)
    one_hot = sum(i.width for i in inputs if i.encoding == "one-hot")
    if one_hot > WIDE_INPUT:
        warnings.warn(
            f"mlp agent: its one-hot inputs are {one_hot} wide ({network.summary}); leave keys out with "
            "++agent.options.in_keys or read some as numbers with ++agent.options.as_float",
            stacklevel=2,
        )
    log.info(network.summary)
    return build_actor_critic(network, read, action_spec, action_mask=keys.ACTION_MASK in observation_spec)
