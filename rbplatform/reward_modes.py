"""The reward modes of a bolt: what each transition of a rule's DFA pays, tabulated once per rule.

A rule (φᵢ, rᵢ) pays through one of these modes (``d(q)`` is the rule's distance to acceptance, ``F`` its
accepting states):

``terminal``    rᵢ on the last transition of an episode (done, truncation included) if q'ᵢ ∈ Fᵢ. The trace
                ends there, so a truncation is then the end of the task too: the bolt marks it
                ``terminated`` and the learner does not bootstrap a value past it (see below).
``on_accept``   rᵢ the first time φᵢ accepts; the rule's state then remembers it was paid, so the
                reward stays a function of the (observed) automaton state.
``every_step``  rᵢ on every transition into an accepting state — the paper's R' = Σ_{i: q'ᵢ∈Fᵢ} rᵢ.
``progress``    rᵢ·(d(q) − d(q'))/max(d(q₀), 1) between live states: moving closer pays, moving away costs
                as much, so loops earn nothing and an episode that ends accepting has earned exactly rᵢ.
``shaping``     the ``shaping_base`` reward plus γΦ(q') − Φ(q), Φ(q) = rᵢ·(1 − d(q)/D) with D one more than
                the largest finite distance and Φ = 0 in dead states and after termination (Ng et al. 1999;
                Φ(terminal) = 0 keeps the shaped return a constant offset in episodic tasks, Grześ 2017).

Truncation. PPO bootstraps the value of the last observation when an episode is truncated, not
terminated: the episode is cut, the task goes on. A reward paid *because* the episode was cut is then paid
twice — once on the cut and again inside the bootstrapped value, which expects the same payment at the next
cut — and a policy that satisfies φᵢ and idles until the time limit collects both, every episode, rather than
ending the episode (a mission's success) in the accepting state. So a bolt paying ``terminal`` (alone or as
``shaping_base``) treats every truncation as a termination (:attr:`RewardMode.ends_at_truncation`): it pays
and the return stops there. The other modes pay on transitions only, which is consistent with bootstrapping,
and keep truncations as they are; in a MultiBolt one ``terminal`` bolt makes truncations terminal for all
(every mode is consistent with a termination). docs/bolts.md, "Choosing a reward mode".

``violation`` is added each time a rule enters a dead state (no accepting state reachable any more); with
``terminate_on_violation`` that transition also ends the episode. :func:`transition_rewards` gives, per
(state, valuation), what a transition pays; :mod:`rbplatform.bolt_tables` lays it out for batched steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch

from rbplatform.errors import BoltError

if TYPE_CHECKING:
    from rbplatform.logic import DFA

MODES = ("terminal", "on_accept", "every_step", "progress", "shaping")
SHAPING_BASES = ("terminal", "on_accept", "every_step")
MAX_RULE_ATOMS = 14  # a rule's dense table has 2**k columns


@dataclass(frozen=True)
class RewardMode:
    """How a bolt pays: the mode, and what ``shaping`` and violations need."""

    mode: str = "terminal"
    shaping_base: str = "terminal"
    gamma: float = 0.99
    violation: float = 0.0
    terminate_on_violation: bool = False

    def check(self, where: str) -> None:
        """Raise :class:`BoltError` (prefixed with ``where``) for a mode or setting that does not exist."""
        if self.mode not in MODES:
            raise BoltError(f"{where}: unknown reward mode {self.mode!r} (choose one of {', '.join(MODES)})")
        if self.shaping_base not in SHAPING_BASES:
            raise BoltError(
                f"{where}: shaping_base {self.shaping_base!r} must be one of {', '.join(SHAPING_BASES)}"
            )
        if not 0.0 <= self.gamma <= 1.0:
            raise BoltError(f"{where}: gamma {self.gamma} is not in [0, 1]")

    @property
    def base(self) -> str:
        """The mode whose reward is paid (``shaping`` adds its potential to ``shaping_base``'s)."""
        return self.shaping_base if self.mode == "shaping" else self.mode

    @property
    def ends_at_truncation(self) -> bool:
        """Whether a truncated episode ends the task (the bolt pays on it, so no value is bootstrapped)."""
        return self.base == "terminal"


@dataclass(frozen=True)
class RuleAutomaton:
    """A rule's DFA as dense numpy tables, with what the reward modes need (one per rule and mode).

    ``paid`` marks the states in which an ``on_accept`` reward has been paid (the DFA crossed with one bit);
    it is all False in the other modes.
    """

    atoms: tuple[str, ...]
    table: np.ndarray  # int64 [S, 2**k]
    accepting: np.ndarray  # bool [S]
    initial: int
    paid: np.ndarray  # bool [S]

    @classmethod
    def of(cls, dfa: DFA, base: str, where: str) -> RuleAutomaton:
        """The tables of ``dfa`` for a bolt paying by ``base`` (see :attr:`RewardMode.base`)."""
        if len(dfa.atoms) > MAX_RULE_ATOMS:
            raise BoltError(
                f"{where}: the rule has {len(dfa.atoms)} atoms; a bolt steps rules through dense tables of "
                f"2**k columns, so at most {MAX_RULE_ATOMS} atoms per rule — split it into several rules"
            )
        table = torch.as_tensor(dfa.table).to("cpu", torch.int64).numpy().copy()
        accepting = torch.as_tensor(dfa.accepting_mask).to("cpu", torch.bool).numpy().copy()
        paid = np.zeros(len(accepting), dtype=bool)
        auto = cls(tuple(dfa.atoms), table, accepting, int(dfa.initial), paid)
        return auto.with_paid_bit() if base == "on_accept" else auto

    @property
    def num_states(self) -> int:
        return len(self.accepting)

    def with_paid_bit(self) -> RuleAutomaton:
        """The product with a bit that is set on the first transition into an accepting state."""
        start = (self.initial, False)
        index = {start: 0}
        order = [start]
        rows: list[list[int]] = []
        for q, paid in order:  # grows while we iterate: a breadth-first search of reachable pairs
            row = []
            for q2 in self.table[q].tolist():
                nxt = (q2, paid or bool(self.accepting[q2]))
                if nxt not in index:
                    index[nxt] = len(order)
                    order.append(nxt)
                row.append(index[nxt])
            rows.append(row)
        return RuleAutomaton(
            self.atoms,
            np.array(rows, dtype=np.int64),
            np.array([self.accepting[q] for q, _ in order], dtype=bool),
            0,
            np.array([p for _, p in order], dtype=bool),
        )

    def distance(self) -> np.ndarray:
        """Fewest transitions to an accepting state (``inf`` in dead states)."""
        dist = np.where(self.accepting, 0.0, np.inf)
        for _ in range(self.num_states):
            new = np.minimum(dist, 1.0 + dist[self.table].min(axis=1))
            if np.array_equal(new, dist):
                break
            dist = new
        return dist

    def dead(self) -> np.ndarray:
        return np.isinf(self.distance())


@dataclass(frozen=True)
class TransitionRewards:
    """What each transition ``(q, v)`` of a rule pays, ``[S, 2**k]`` each, by how the episode goes on."""

    always: np.ndarray  # paid on the transition
    if_done: np.ndarray  # added when the episode ends on it (terminated or truncated)
    if_terminated: np.ndarray  # added when it terminates (not truncated) on it
    enters_dead: np.ndarray  # bool: the transition makes the rule unsatisfiable


def transition_rewards(auto: RuleAutomaton, reward: float, how: RewardMode) -> TransitionRewards:
    """Every transition's reward of a rule paying ``reward`` as ``how`` says (see the module docstring)."""
    table = auto.table
    shape = table.shape
    acc2 = auto.accepting[table]
    dist = auto.distance()
    dead = np.isinf(dist)
    dead1, dead2 = np.broadcast_to(dead[:, None], shape), dead[table]
    enters_dead = ~dead1 & dead2
    always, if_done, if_terminated = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    if how.base == "every_step":
        always += reward * acc2
    elif how.base == "on_accept":
        always += reward * (auto.paid[table] & ~auto.paid[:, None])
    elif how.base == "terminal":
        if_done += reward * acc2
    elif how.base == "progress":
        d0 = dist[auto.initial]
        scale = max(d0 if np.isfinite(d0) else 1.0, 1.0)
        live = ~dead1 & ~dead2
        d1 = np.where(live, np.broadcast_to(dist[:, None], shape), 0.0)
        d2 = np.where(live, dist[table], 0.0)
        always += reward * (d1 - d2) / scale
    if how.mode == "shaping":
        phi = potential(dist, reward)
        always += how.gamma * phi[table] - phi[:, None]
        if_terminated -= how.gamma * phi[table]  # Φ = 0 once the episode has terminated
    always += how.violation * enters_dead
    return TransitionRewards(always, if_done, if_terminated, enters_dead)


def potential(dist: np.ndarray, reward: float) -> np.ndarray:
    """Φ(q) = r·(1 − d(q)/D), D one more than the largest finite distance; 0 in dead states."""
    finite = dist[np.isfinite(dist)]
    horizon = (finite.max() if finite.size else 0.0) + 1.0
    return np.where(np.isinf(dist), 0.0, reward * (1.0 - np.minimum(dist, horizon) / horizon))
