"""Every rule of every bolt stacked into flat tables, stepped for a whole batch with one gather.

Layout. Rules are laid out in *slots*, ``R`` per bolt (bolts with fewer rules get empty slots). Rule r with
``S`` states and ``k`` atoms owns ``S * 2**k * 3`` consecutive rows of :attr:`BoltTables.columns`, one per
(state q, valuation v, episode end e) with e = 0 running, 1 truncated, 2 terminated; the row holds what that
transition contributes to its bolt:

    [q' * stride (the rule's digit of the bolt state), reward, accepting(q'), dead(q'), stop]

A step is then: look up each slot's row base from the bolt states (a decode table), add the valuations
(one matmul of the fluents) and the end code, gather the rows of all slots at once and sum them per bolt
with a second matmul. Everything a reward mode needs — shaping potentials, terminal rewards, the violation
penalty, termination — was folded into the rows when the tables were built.

On CPU the same arrays are stepped through numpy; on other devices through the torch buffers. When the
bolts are small enough (:data:`PRODUCT_MAX_ROWS`), CPU steps take a shorter road still: every bolt's whole
step — next product state, reward, flags — is tabulated over (bolt state, valuation of its atoms, end) by
running the rule tables above on all combinations at once, so that a step is one gather per output. When
the bolts' joint state space is small too (:data:`JOINT_MAX_BYTES`), the bolts are tabulated jointly over
(joint state, valuation of all atoms, end): a step of every bolt is then one index and one gather per output,
however many bolts there are.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import torch

from rbplatform.bolts import Bolt, MultiBolt, as_multibolt
from rbplatform.errors import BoltError
from rbplatform.reward_modes import RuleAutomaton, transition_rewards

N_COLUMNS = 5
_STATE, _REWARD, _ACCEPTING, _DEAD, _STOP = range(N_COLUMNS)
ENDS = 3  # running, truncated, terminated
NUMPY_FLOATS = {torch.float16: np.float16, torch.float32: np.float32, torch.float64: np.float64}
EYE_MAX = 512  # up to this many states a one-hot is a row lookup
PRODUCT_MAX_ROWS = 1 << 20  # tabulate whole bolt steps when all bolts need at most this many rows
JOINT_MAX_BYTES = 1 << 25  # tabulate the bolts jointly when that table takes at most this much memory


def rule_rows(auto: RuleAutomaton, bolt: Bolt, reward: float, stride: int) -> np.ndarray:
    """``[S * 2**k * 3, 5]``: the rows of one rule, indexed ``(q * 2**k + v) * 3 + e``."""
    table = auto.table
    paid = transition_rewards(auto, reward, bolt.reward_mode)
    rows = np.zeros((*table.shape, ENDS, N_COLUMNS))
    for end in range(ENDS):
        rows[:, :, end, _REWARD] = paid.always + paid.if_done * (end >= 1) + paid.if_terminated * (end == 2)
    rows[..., _STATE] = (table * stride)[..., None]
    rows[..., _ACCEPTING] = auto.accepting[table][..., None]
    rows[..., _DEAD] = auto.dead()[table][..., None]
    rows[..., _STOP] = (paid.enters_dead & bolt.reward_mode.terminate_on_violation)[..., None]
    return rows.reshape(-1, N_COLUMNS)


@dataclass
class BoltStep:
    """One batched step of every automaton (leading dims are the batch)."""

    state: torch.Tensor  # int64 [..., n_bolts]
    onehot: torch.Tensor  # float32 [..., sum of the bolts' state counts]
    reward: torch.Tensor  # [..., n_bolts]
    total: torch.Tensor  # [..., 1]: the sum of the bolts' rewards
    satisfied: torch.Tensor  # bool [..., n_bolts]
    violated: torch.Tensor  # bool [..., n_bolts]
    stop: torch.Tensor  # bool [..., 1]: a bolt ended the episode (terminate_on_violation)


class BoltTables(torch.nn.Module):
    """The stacked tables of a :class:`~rbplatform.bolts.MultiBolt` (see the module docstring)."""

    def __init__(self, multibolt: MultiBolt, *, product: bool = True):
        super().__init__()
        self.multibolt = multibolt
        bolts = multibolt.bolts
        n_bolts = len(bolts)
        slots = max(len(b.rules) for b in bolts)
        atom_index = {a: i for i, a in enumerate(multibolt.atoms)}
        pack = np.zeros((len(atom_index), n_bolts * slots), dtype=np.int64)
        blocks, decode, row = [], [], 0
        for b, bolt in enumerate(bolts):
            bases, stride = [], 1
            for j, (auto, rule) in enumerate(zip(bolt.automata, bolt.rules, strict=True)):
                for bit, atom in enumerate(auto.atoms):
                    pack[atom_index[atom], b * slots + j] = ENDS << bit
                blocks.append(rule_rows(auto, bolt, rule.reward, stride))
                width = auto.table.shape[1] * ENDS
                bases.append(row + np.arange(auto.num_states) * width)
                row += auto.table.size * ENDS
                stride *= auto.num_states
            digits = np.array([bolt.decode(s) for s in range(bolt.num_states)], dtype=np.int64).reshape(
                bolt.num_states, -1
            )
            table = np.full((bolt.num_states, slots), -1, dtype=np.int64)
            for j, base in enumerate(bases):
                table[:, j] = base[digits[:, j]]
            decode.append(table)
        columns = np.concatenate([*blocks, np.zeros((ENDS, N_COLUMNS))])  # empty slots read zero rows
        decode_table = np.concatenate(decode)
        decode_table[decode_table < 0] = row
        sizes = np.array([b.num_states for b in bolts], dtype=np.int64)
        state_offset = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        aggregate = np.zeros((n_bolts * slots * N_COLUMNS, 4 * n_bolts + 1))
        for b in range(n_bolts):
            for j in range(slots):
                first = (b * slots + j) * N_COLUMNS
                for c in range(4):
                    aggregate[first + c, c * n_bolts + b] = 1.0
                aggregate[first + _STOP, 4 * n_bolts] = 1.0

        self.n_bolts = n_bolts
        # satisfied: every rule accepts; violated: some rule is dead; stop: some rule stopped the episode
        rule_counts = np.array([len(b.rules) for b in bolts], dtype=np.float64)
        thresholds = np.concatenate([rule_counts - 0.5, np.full(n_bolts + 1, 0.5)])
        self.onehot_size = int(sizes.sum())
        self._eye = np.eye(self.onehot_size, dtype=np.float32) if self.onehot_size <= EYE_MAX else None
        self.can_stop = any(b.reward_mode.terminate_on_violation for b in bolts)
        # a bolt that pays at the episode's end makes truncations terminations (rbplatform.reward_modes)
        self.truncation_ends = any(b.reward_mode.ends_at_truncation for b in bolts)
        self._np = {
            "pack": pack,
            "columns": columns,
            "decode": decode_table,
            "state_offset": state_offset,
            "aggregate": aggregate,
            "thresholds": thresholds,
        }
        for name, array in self._np.items():
            dtype = torch.float64 if name in ("pack", "columns", "aggregate", "thresholds") else torch.int64
            self.register_buffer(name, torch.tensor(array, dtype=dtype))
        initial = [b.initial for b in bolts]
        satisfied0 = [all(a.accepting[a.initial] for a in b.automata) for b in bolts]
        violated0 = [any(a.dead()[a.initial] for a in b.automata) for b in bolts]
        self.register_buffer("initial", torch.tensor(initial, dtype=torch.int64))
        self.register_buffer("initial_satisfied", torch.tensor(satisfied0, dtype=torch.bool))
        self.register_buffer("initial_violated", torch.tensor(violated0, dtype=torch.bool))
        rows = sum(b.num_states * 2 ** len(b.atoms) * ENDS for b in bolts)
        self._product = (
            self._tabulate_bolt_steps(atom_index) if product and rows <= PRODUCT_MAX_ROWS else None
        )
        self._joint = self._tabulate_joint_steps() if product else None
        self._no_stop: dict[tuple[int, ...], torch.Tensor] = {}

    def _tabulate_joint_steps(self) -> dict[str, np.ndarray] | None:
        """Every output of a step at every (joint state, valuation, end), or None when too large.

        Row ``Σ_b state_b * radix_b + Σ_j fluent_j * 3 * 2**j + end`` (``radix`` folds in the valuation
        width) holds what the tabulated bolt steps (or the rule tables) give for that input.
        """
        bolts = self.multibolt.bolts
        n, k = self.n_bolts, len(self.multibolt.atoms)
        sizes = [b.num_states for b in bolts]
        joint, width = int(np.prod(sizes)), 2**k * ENDS
        row_bytes = 8 * n + 4 * self.onehot_size + 12 * n + 12 + 2 * n + 1
        if joint * width * row_bytes > JOINT_MAX_BYTES:
            return None
        strides = np.concatenate([[1], np.cumprod(sizes)[:-1]]).astype(np.int64)
        rows = np.arange(joint * width, dtype=np.int64)
        q, v, e = rows // width, rows % width // ENDS, rows % ENDS
        state = torch.from_numpy((q[:, None] // strides) % np.array(sizes))
        fluents = torch.from_numpy((v[:, None] >> np.arange(k)) & 1 == 1)
        done, terminated = torch.from_numpy(e[:, None] >= 1), torch.from_numpy(e[:, None] == 2)
        run = self._step_product if self._product is not None else self._step_numpy
        out = {
            dtype: run(state, fluents, done, terminated, dtype) for dtype in (torch.float32, torch.float64)
        }
        f32, f64 = out[torch.float32], out[torch.float64]
        return {
            "radix": strides * width,
            "pack": (ENDS << np.arange(k)).astype(np.int64),
            "state": f64.state.numpy(),
            "onehot": f64.onehot.numpy(),
            "reward32": f32.reward.numpy(),
            "total32": f32.total.numpy(),
            "reward": f64.reward.numpy(),
            "total": f64.total.numpy(),
            "satisfied": f64.satisfied.numpy(),
            "violated": f64.violated.numpy(),
            "stop": f64.stop.numpy(),
        }

    def _tabulate_bolt_steps(self, atom_index: dict[str, int]) -> dict[str, np.ndarray]:
        """Each bolt's step at every (state, valuation, end), computed by its own rule tables."""
        bolts = self.multibolt.bolts
        pack = np.zeros((len(atom_index), len(bolts)), dtype=np.int64)
        states, rewards, flags, width, offset, row = [], [], [], [], [], 0
        for b, bolt in enumerate(bolts):
            k = len(bolt.atoms)
            grid = np.stack(
                np.meshgrid(np.arange(bolt.num_states), np.arange(2**k), np.arange(ENDS), indexing="ij"), -1
            ).reshape(-1, 3)
            fluents = (grid[:, 1:2] >> np.arange(k)) & 1 == 1  # bit j = bolt.atoms[j]
            ends = grid[:, 2:3]
            out = BoltTables(MultiBolt([bolt]), product=False)._step_numpy(
                torch.from_numpy(grid[:, :1].copy()),
                torch.from_numpy(fluents),
                torch.from_numpy(ends >= 1),
                torch.from_numpy(ends == 2),
                torch.float64,
            )
            states.append(out.state[:, 0].numpy())
            rewards.append(out.reward[:, 0].numpy())
            flags.append(torch.stack([out.satisfied[:, 0], out.violated[:, 0], out.stop[:, 0]], -1).numpy())
            for j, atom in enumerate(bolt.atoms):
                pack[atom_index[atom], b] = ENDS << j
            width.append(2**k * ENDS)
            offset.append(row)
            row += len(grid)
        return {
            "pack": pack,
            "width": np.array(width, dtype=np.int64),
            "offset": np.array(offset, dtype=np.int64),
            "state": np.concatenate(states),
            "reward": np.concatenate(rewards),
            "reward32": np.concatenate(rewards).astype(np.float32),
            "flags": np.concatenate(flags),
        }

    def step(
        self,
        state: torch.Tensor,
        fluents: torch.Tensor,
        done: torch.Tensor | None = None,
        terminated: torch.Tensor | None = None,
        dtype: torch.dtype = torch.float64,
    ) -> BoltStep:
        """Advance every automaton of every env by one transition.

        ``state`` int64 ``[..., n_bolts]``; ``fluents`` bool ``[..., n_atoms]`` (after the action, in
        ``multibolt.atoms`` order); ``done``/``terminated`` bool ``[..., 1]`` as the environment reported
        them (default: the episode goes on; ``terminated`` defaults to ``done``, and is ``done`` when
        :attr:`truncation_ends`); rewards come as ``dtype``.
        """
        if done is None:
            done = torch.zeros((*state.shape[:-1], 1), dtype=torch.bool, device=state.device)
        if terminated is None or self.truncation_ends:
            terminated = done
        if state.device.type != "cpu":
            return self._step_torch(state, fluents, done, terminated, dtype)
        if self._joint is not None:
            return self._step_joint(state, fluents, done, terminated, dtype)
        if self._product is not None:
            return self._step_product(state, fluents, done, terminated, dtype)
        return self._step_numpy(state, fluents, done, terminated, dtype)

    def _step_joint(self, state, fluents, done, terminated, dtype) -> BoltStep:
        j = self._joint
        index = state.numpy() @ j["radix"] + fluents.numpy() @ j["pack"]
        index += done.numpy()[..., 0]
        index += terminated.numpy()[..., 0]
        f32 = dtype == torch.float32
        reward = torch.from_numpy((j["reward32"] if f32 else j["reward"])[index])
        total = torch.from_numpy((j["total32"] if f32 else j["total"])[index]) if self.n_bolts > 1 else reward
        if reward.dtype != dtype:
            reward, total = reward.to(dtype), total.to(dtype)
        if self.can_stop:
            stop = torch.from_numpy(j["stop"][index])
        else:
            lead = index.shape
            stop = self._no_stop.get(lead)
            if stop is None:
                stop = self._no_stop[lead] = torch.zeros((*lead, 1), dtype=torch.bool)
        return BoltStep(
            state=torch.from_numpy(j["state"][index]),
            onehot=torch.from_numpy(j["onehot"][index]),
            reward=reward,
            total=total,
            satisfied=torch.from_numpy(j["satisfied"][index]),
            violated=torch.from_numpy(j["violated"][index]),
            stop=stop,
        )

    def _step_product(self, state, fluents, done, terminated, dtype) -> BoltStep:
        p = self._product
        # index of (state, valuation, end) per bolt; end = done + terminated (bools add as 0/1)
        base = state.numpy() * p["width"] + fluents.numpy() @ p["pack"]
        if self.n_bolts > 1:
            base += p["offset"]
        index = base + done.numpy() + terminated.numpy()
        flags = p["flags"][index]  # [..., n_bolts, 3]: satisfied, violated, stop
        stop = flags[..., 2].any(-1, keepdims=True)
        if self.can_stop and stop.any():  # a bolt ended these episodes: every bolt sees a termination
            index = np.where(stop, base + 2, index)
            flags = p["flags"][index]
        new_state = p["state"][index]
        rewards = p["reward32"][index] if dtype == torch.float32 else p["reward"][index]
        reward = torch.from_numpy(rewards)
        total = torch.from_numpy(rewards.sum(-1, keepdims=True)) if self.n_bolts > 1 else reward
        if reward.dtype != dtype:
            reward, total = reward.to(dtype), total.to(dtype)
        return BoltStep(
            state=torch.from_numpy(new_state),
            onehot=torch.from_numpy(self._onehot_numpy(new_state)),
            reward=reward,
            total=total,
            satisfied=torch.from_numpy(flags[..., 0]),
            violated=torch.from_numpy(flags[..., 1]),
            stop=torch.from_numpy(stop),
        )

    def _step_numpy(self, state, fluents, done, terminated, dtype) -> BoltStep:
        t, n = self._np, self.n_bolts
        st = state.numpy()
        lead = st.shape[:-1]
        one_bolt = n == 1  # its states index the decode table directly
        base = t["decode"][st[..., 0]] if one_bolt else t["decode"][st + t["state_offset"]].reshape(*lead, -1)
        end = done.numpy().astype(np.int64) + terminated.numpy()
        rows = base + fluents.numpy() @ t["pack"]
        out = t["columns"][rows + end].reshape(*lead, -1) @ t["aggregate"]
        if self.can_stop:
            stop = out[..., 4 * n :] > 0
            if stop.any():  # a bolt ended these episodes: every rule sees a termination
                end = np.where(stop, 2, end)
                out = t["columns"][rows + end].reshape(*lead, -1) @ t["aggregate"]
        new_state = out[..., :n].astype(np.int64)
        rewards = out[..., n : 2 * n].astype(NUMPY_FLOATS.get(dtype, np.float64))
        total = rewards.sum(-1, keepdims=True) if n > 1 else rewards
        flags = torch.from_numpy(out[..., 2 * n :] > t["thresholds"])
        return BoltStep(
            state=torch.from_numpy(new_state),
            onehot=torch.from_numpy(self._onehot_numpy(new_state)),
            reward=torch.from_numpy(rewards).to(dtype),
            total=torch.from_numpy(total).to(dtype),
            satisfied=flags[..., :n],
            violated=flags[..., n : 2 * n],
            stop=flags[..., 2 * n :],
        )

    def _step_torch(self, state, fluents, done, terminated, dtype) -> BoltStep:
        n = self.n_bolts
        lead = state.shape[:-1]
        base = self.decode[state + self.state_offset].reshape(*lead, -1)
        end = done.long() + terminated.long()
        rows = base + (fluents.to(torch.float64) @ self.pack).long()
        out = self.columns[rows + end].reshape(*lead, -1) @ self.aggregate
        if self.can_stop:  # where a bolt ended the episode every rule sees a termination
            end = torch.where(out[..., 4 * n :] > 0, 2, end)
            out = self.columns[rows + end].reshape(*lead, -1) @ self.aggregate
        new_state = out[..., :n].long()
        rewards = out[..., n : 2 * n].to(dtype)
        return BoltStep(
            state=new_state,
            onehot=self.onehot(new_state),
            reward=rewards,
            total=rewards.sum(-1, keepdim=True),
            satisfied=(flags := out[..., 2 * n :] > self.thresholds)[..., :n],
            violated=flags[..., n : 2 * n],
            stop=flags[..., 2 * n :],
        )

    def _onehot_numpy(self, state: np.ndarray) -> np.ndarray:
        if self._eye is not None and self.n_bolts == 1:
            return self._eye[state[..., 0]]
        index = state + self._np["state_offset"]
        if self._eye is not None:
            return self._eye[index].sum(-2)
        out = np.zeros((*state.shape[:-1], self.onehot_size), dtype=np.float32)
        np.put_along_axis(out, index, 1.0, axis=-1)
        return out

    def onehot(self, state: torch.Tensor) -> torch.Tensor:
        """The bolts' one-hots concatenated: float32 ``[..., sum of the bolts' state counts]``."""
        if state.device.type == "cpu":
            return torch.from_numpy(self._onehot_numpy(state.numpy()))
        out = torch.zeros((*state.shape[:-1], self.onehot_size), device=state.device)
        return out.scatter_(-1, state + self.state_offset, 1.0)


@dataclass
class Episode:
    """A trace run through a multi-bolt: per transition, each bolt's state, reward and flags."""

    states: list[tuple[int, ...]]
    rewards: list[tuple[float, ...]]
    satisfied: list[tuple[bool, ...]]
    violated: list[tuple[bool, ...]]
    stopped: bool

    @property
    def returns(self) -> tuple[float, ...]:
        """Undiscounted sum of each bolt's rewards."""
        return tuple(float(sum(col)) for col in zip(*self.rewards, strict=True)) if self.rewards else ()


def run_trace(
    bolts: Bolt | MultiBolt | Iterable[Bolt], trace: Sequence[Iterable[str]], end: str | None = "terminated"
) -> Episode:
    """Feed a trace (the true atoms after each action) through the bolts' batched step.

    ``end`` says how the episode ends after the last transition: ``"terminated"``, ``"truncated"`` or
    ``None`` (it goes on). A bolt that terminates on violation stops the trace early.

    >>> from rbplatform.bolts import Bolt
    >>> run_trace(Bolt([("F(a & X b)", 1.0)], mode="on_accept"), [{"a"}, {"b"}, set()]).rewards
    [(0.0,), (1.0,), (0.0,)]
    """
    if end not in ("terminated", "truncated", None):
        raise BoltError(f"end must be 'terminated', 'truncated' or None, not {end!r}")
    multibolt = as_multibolt(bolts)
    tables = BoltTables(multibolt)
    index = {a: i for i, a in enumerate(multibolt.atoms)}
    state = tables.initial.clone()
    episode = Episode([], [], [], [], False)
    for t, true_atoms in enumerate(trace):
        fluents = torch.zeros(len(index), dtype=torch.bool)
        for atom in true_atoms:
            if atom not in index:
                raise BoltError(f"trace step {t}: atom {atom!r} is not one of the bolts' {multibolt.atoms}")
            fluents[index[atom]] = True
        last = t == len(trace) - 1
        done = torch.tensor([last and end is not None])
        terminated = torch.tensor([last and end == "terminated"])
        out = tables.step(state, fluents, done, terminated)
        state = out.state
        episode.states.append(tuple(state.tolist()))
        episode.rewards.append(tuple(out.reward.tolist()))
        episode.satisfied.append(tuple(out.satisfied.tolist()))
        episode.violated.append(tuple(out.violated.tolist()))
        if out.stop.item():
            episode.stopped = True
            break
    return episode
