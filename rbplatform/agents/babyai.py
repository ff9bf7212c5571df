"""The BabyAI actor-critic: a convolutional view encoder conditioned on the instruction by FiLM.

Follows the architecture of Chevalier-Boisvert et al., *BabyAI* (ICLR 2019) and its 1.1 revision
(Hui et al., 2020): each cell of the 7×7×3 egocentric view is embedded as a bag of its (object, colour,
state) words, a GRU reads the instruction tokens, and FiLM layers (Perez et al., 2018) let the instruction
scale and shift the convolutional features (here at the 3×3 resolution of the view pooled once, which keeps
a CPU fast), and a linear projection gives the embedding. As in the restraining-bolt
experiments on BabyAI, the bolts' automaton state (one-hot per bolt) is joined to that embedding before the
actor and critic heads, so the agent can act on where it stands in each bolt's automaton.
"""

from __future__ import annotations

import torch
from torch import nn
from torchrl.data import Composite, TensorSpec

from rbplatform.agents.base import (
    ActorCritic,
    AgentError,
    Memory,
    automaton_size,
    build_actor_critic,
    init_linear,
    num_actions,
)
from rbplatform.keys import ACTION_MASK, AUTOMATON_ONEHOT, IMAGE, MISSION

# minigrid's image channels: object type (0-10), colour (0-5), state (0-2); one table for all three
_CELL_VALUES = 16


class CellBagOfWords(nn.Module):
    """Embeds each cell as the sum of the embeddings of its three attributes: ``[B,7,7,3] -> [B,C,7,7]``."""

    def __init__(self, channels: int):
        super().__init__()
        self.embedding = nn.EmbeddingBag(3 * _CELL_VALUES, channels, mode="sum")
        self.register_buffer("offsets", torch.arange(3) * _CELL_VALUES, persistent=False)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        ids = image.long().clamp_(0, _CELL_VALUES - 1) + self.offsets
        # the bag's sum as a product of the cells' 3-hot rows with the table: the same function of the same
        # parameters, but a dense matmul, whose backward is far cheaper on a CPU than embedding_bag's
        weight = self.embedding.weight
        hot = weight.new_zeros(ids.numel() // 3, weight.shape[0]).scatter_(1, ids.reshape(-1, 3), 1.0)
        out = hot @ weight
        return out.reshape(*image.shape[:-1], -1).permute(0, 3, 1, 2)


class FiLM(nn.Module):
    """``relu(conv(x) * gamma(text) + beta(text)) + x`` — a residual FiLM block."""

    def __init__(self, channels: int, text_dim: int):
        super().__init__()
        self.conv = nn.Conv2d(channels, channels, 3, padding=1)
        self.film = nn.Linear(text_dim, 2 * channels)

    def forward(self, x: torch.Tensor, text: torch.Tensor) -> torch.Tensor:
        gamma, beta = self.film(text).unsqueeze(-1).unsqueeze(-1).chunk(2, dim=1)
        return torch.relu(self.conv(x) * gamma + beta) + x


class InstructionGRU(nn.Module):
    """A GRU over instruction token ids (0 = padding); the state after the last real token.

    A batch holds few distinct missions (one per level sample at most), so the GRU reads each distinct
    mission once and the result is scattered back to the rows.
    """

    def __init__(self, vocab_size: int, word_dim: int, hidden: int):
        super().__init__()
        self.embedding = nn.Embedding(vocab_size, word_dim, padding_idx=0)
        self.gru = nn.GRU(word_dim, hidden, batch_first=True)
        self.vocab_size = vocab_size

    def forward(self, tokens: torch.Tensor) -> torch.Tensor:
        length = max(int((tokens != 0).sum(-1).max()), 1)  # missions are padded far beyond their length
        tokens = tokens[:, :length]
        if bool((tokens == tokens[:1]).all()):  # one mission for the whole batch
            distinct, rows = tokens[:1], torch.zeros(tokens.shape[0], dtype=torch.long, device=tokens.device)
        else:
            distinct, rows = self._distinct(tokens)
        if torch.is_grad_enabled():
            return self._encode(distinct)[rows]
        return self._cached(distinct)[rows]

    def _distinct(self, tokens: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The distinct rows of ``tokens`` and each row's index among them (as ``torch.unique(dim=0)``).

        A short mission packs exactly into one int64 (``bits`` per token), and a 1-D unique is much cheaper
        than the row-wise one; longer missions take the row-wise one.
        """
        bits = max(self.vocab_size - 1, 1).bit_length()
        if tokens.shape[-1] * bits > 62:
            return torch.unique(tokens, dim=0, return_inverse=True)
        clamped = tokens.clamp(0, self.vocab_size - 1)
        shifts = torch.arange(tokens.shape[-1], device=tokens.device) * bits
        keys = (clamped << shifts).sum(-1)
        _, first, rows = _unique_first(keys)
        return tokens[first], rows

    def _encode(self, distinct: torch.Tensor) -> torch.Tensor:
        outputs, _ = self.gru(self.embedding(distinct.clamp(0, self.vocab_size - 1)))
        last = (distinct != 0).sum(-1).clamp(min=1) - 1
        return outputs[torch.arange(distinct.shape[0], device=distinct.device), last]

    def _cached(self, distinct: torch.Tensor) -> torch.Tensor:
        """Without gradients (collecting, advantages), each mission is encoded once per parameter version."""
        version = tuple(p._version for p in self.parameters())
        if getattr(self, "_cache_version", None) != version:
            self._cache: dict[bytes, torch.Tensor] = {}
            self._cache_version = version
        keys = [
            row.numpy().tobytes() if row.device.type == "cpu" else bytes(row.tolist()) for row in distinct
        ]
        missing = [i for i, k in enumerate(keys) if k not in self._cache]
        if missing:
            for i, encoded in zip(missing, self._encode(distinct[missing]), strict=True):
                self._cache[keys[i]] = encoded
        return torch.stack([self._cache[k] for k in keys])


def _unique_first(keys: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Sorted distinct ``keys``, the index of one occurrence of each, and each key's index among them."""
    values, rows = torch.unique(keys, return_inverse=True)
    first = torch.empty(values.shape[0], dtype=torch.long, device=keys.device)
    first.scatter_(0, rows, torch.arange(keys.shape[0], device=keys.device))
    return values, first, rows


class BabyAINetwork(nn.Module):
    """``(image, mission[, automaton_onehot]) -> (logits, value)`` over any leading batch shape."""

    def __init__(
        self,
        n_actions: int,
        vocab_size: int,
        automaton_dim: int = 0,
        channels: int = 32,
        film_layers: int = 2,
        word_dim: int = 32,
        text_dim: int = 128,
        head_hidden: int = 64,
        embedding_dim: int = 128,
        memory: int = 0,
    ):
        super().__init__()
        # the cells embedded in channels/2, one 2x2 convolution (7x7 -> 6x6), ReLU and a 2x2 max-pool, then
        # FiLM at 3x3: cheap enough for a CPU. The pool comes before the ReLU: max and ReLU commute (values
        # and gradients alike), and the ReLU then runs on a quarter of the elements
        self.stem = nn.Sequential(
            CellBagOfWords(channels // 2), nn.Conv2d(channels // 2, channels, 2), nn.MaxPool2d(2), nn.ReLU()
        )
        self.text = InstructionGRU(vocab_size, word_dim, text_dim)
        self.films = nn.ModuleList(FiLM(channels, text_dim) for _ in range(film_layers))
        self.project = nn.Sequential(nn.Flatten(), nn.Linear(channels * 9, embedding_dim), nn.ReLU())
        self.automaton_dim = automaton_dim
        self.memory = Memory(embedding_dim, memory) if memory else None
        width = (memory or embedding_dim) + automaton_dim
        self.actor = nn.Sequential(
            nn.Linear(width, head_hidden), nn.Tanh(), nn.Linear(head_hidden, n_actions)
        )
        self.critic = nn.Sequential(nn.Linear(width, head_hidden), nn.Tanh(), nn.Linear(head_hidden, 1))
        init_linear(self)
        nn.init.orthogonal_(self.actor[-1].weight, gain=0.01)
        nn.init.orthogonal_(self.critic[-1].weight, gain=1.0)

    def forward(self, image: torch.Tensor, mission: torch.Tensor, *rest: torch.Tensor):
        """``rest``: the automaton one-hot (with bolts), then the memory state and ``is_init``."""
        batch = image.shape[:-3]
        x = self.stem(image.reshape(-1, *image.shape[-3:]))
        text = self.text(mission.reshape(-1, mission.shape[-1]))
        for film in self.films:
            x = film(x, text)
        embedding = self.project(x)
        if self.memory is not None:
            state, is_init = rest[-2:]
            rest = rest[:-2]
            next_state = self.memory(
                embedding, state.reshape(-1, state.shape[-1]), is_init.reshape(-1), batch
            )
            embedding = next_state
        if rest:
            embedding = torch.cat([embedding, rest[0].reshape(-1, self.automaton_dim).float()], -1)
        logits, value = self.actor(embedding), self.critic(embedding)
        if self.memory is not None:
            return logits.reshape(*batch, -1), value.reshape(*batch, 1), next_state.reshape(*batch, -1)
        return logits.reshape(*batch, -1), value.reshape(*batch, 1)


def vocabulary_size(observation_spec: Composite, default: int | None) -> int:
    """Instruction vocabulary size: the mission spec's upper bound + 1, else ``default``."""
    spec = observation_spec[MISSION]
    high = getattr(getattr(spec, "space", None), "high", None)
    if high is not None:
        return int(torch.as_tensor(high).max()) + 1
    n = getattr(getattr(spec, "space", None), "n", None)
    if n is not None:
        return int(n)
    if default is None:
        raise AgentError("the mission spec has no upper bound; set agent.vocab_size")
    return default


def make_babyai_agent(
    observation_spec: Composite,
    action_spec: TensorSpec,
    *,
    channels: int = 32,
    film_layers: int = 2,
    word_dim: int = 32,
    text_dim: int = 128,
    head_hidden: int = 64,
    embedding_dim: int = 128,
    memory: int = 0,
    vocab_size: int | None = None,
) -> ActorCritic:
    """BabyAI-style FiLM actor-critic over ``image`` and ``mission`` (+ ``automaton_onehot`` if present).

    ``memory > 0``: a GRU state of that size after the embedding, as the BabyAI agents' memory.
    """
    missing = [k for k in (IMAGE, MISSION) if k not in observation_spec]
    if missing:
        raise AgentError(
            f"the babyai agent needs observation keys {missing} that this environment lacks "
            f"(it has {sorted(map(str, observation_spec.keys()))}); try agent=mlp"
        )
    a_dim = automaton_size(observation_spec)
    network = BabyAINetwork(
        num_actions(action_spec),
        vocab_size or vocabulary_size(observation_spec, None),
        a_dim,
        channels=channels,
        film_layers=film_layers,
        word_dim=word_dim,
        text_dim=text_dim,
        head_hidden=head_hidden,
        embedding_dim=embedding_dim,
        memory=memory,
    )
    in_keys = [IMAGE, MISSION] + ([AUTOMATON_ONEHOT] if a_dim else [])
    return build_actor_critic(
        network, in_keys, action_spec, memory=memory, action_mask=ACTION_MASK in observation_spec
    )
