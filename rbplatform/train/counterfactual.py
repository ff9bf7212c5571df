"""Counterfactual automaton experience for PPO's critic: every frame, replayed from other automaton states.

The bolts' automata are known, so a collected transition ``(s, a, s')`` with its fluents says what the
bolts would have done from *any* automaton state q: the next state q' = δ(q, fluents') and the reward
r_q. Reward machines' CRM (Toro Icarte et al., JAIR 2022) feeds such experience to off-policy learners;
PPO is on-policy, so here it trains only the critic, as an auxiliary loss, at no environment cost:

    L_cf = c · mean over frames and K sampled states q of  ρ̄ · (V(s, q) − y)²,
    y = r_env + r_q + γ (1 − terminated_q) V(s', q')        (no gradient through y),
    ρ̄ = min(1, π(a | s, q) / π(a | s, q_actual))             (V-trace's truncated importance weight).

The action was chosen at the automaton state the agent was really in, so without ρ the target would be
the value of the behaviour's action at q, not of π at q; truncating ρ at 1 bounds the variance (Espeholt et
al., ICML 2018). The policy loss is PPO's own and sees only real states. ``algo.counterfactual_coeff`` (c,
0 = off) and ``algo.counterfactual_states`` (K) set it; it needs a memoryless agent that reads the
automaton one-hot and bolts that do not end episodes on violation (the environment's own termination is
then what the batch records).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from rbplatform.agents import ActorCritic
from rbplatform.bolt_tables import BoltTables
from rbplatform.errors import RbpError
from rbplatform.keys import ACTION_MASK, AUTOMATON_ONEHOT, AUTOMATON_STATE, BOLT_REWARD, FLUENTS

# what a minibatch must carry for the counterfactual loss, besides what PPO's loss reads
KEYS = (
    AUTOMATON_STATE,
    ("next", FLUENTS),
    ("next", "reward"),
    ("next", BOLT_REWARD),
    ("next", "done"),
    ("next", "terminated"),
)


class CounterfactualCritic:
    """The auxiliary critic loss of the module docstring for one run's agent and bolts."""

    def __init__(self, agent: ActorCritic, tables: BoltTables, gamma: float, coeff: float, states: int):
        if agent.memory:
            raise RbpError("algo.counterfactual_coeff: counterfactual experience needs a memoryless agent")
        if AUTOMATON_ONEHOT not in agent.value.in_keys:
            raise RbpError(
                "algo.counterfactual_coeff: the agent does not read the automaton state "
                f"({AUTOMATON_ONEHOT!r}), so no other state can be put in its place"
            )
        if tables.can_stop:
            raise RbpError(
                "algo.counterfactual_coeff: a bolt ends episodes on violation (terminate_on_violation), "
                "so the batch's terminations are not the environment's own"
            )
        self.agent, self.tables = agent, tables
        self.gamma, self.coeff, self.states = gamma, coeff, states
        self.radices = torch.tensor([b.num_states for b in tables.multibolt.bolts], dtype=torch.int64)
        # the observations the critic reads, now and next (the minibatch must carry them)
        self.keys = [*KEYS, *(("next", k) for k in agent.value.in_keys if k != AUTOMATON_ONEHOT)]

    def sample_states(self, n: int, generator: torch.Generator | None = None) -> torch.Tensor:
        """int64 ``[n, K, n_bolts]``: each bolt's state drawn uniformly, K per frame."""
        u = torch.rand((n, self.states, len(self.radices)), generator=generator)
        return (u * self.radices).long().clamp_max(self.radices - 1)

    def targets(self, batch: TensorDictBase, states: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """For frames ``batch`` (flat ``[N]``) and states ``[N, K, n_bolts]``: the TD targets y ``[N, K]`` and
        the next states q' (what the bolts would have done from each q)."""
        n, k = states.shape[:2]
        fluents = batch.get(("next", FLUENTS)).unsqueeze(1).expand(n, k, -1)
        done = batch.get(("next", "done")).unsqueeze(1).expand(n, k, 1)
        terminated = batch.get(("next", "terminated")).unsqueeze(1).expand(n, k, 1)
        out = self.tables.step(states, fluents, done, terminated, torch.float32)
        env_reward = batch.get(("next", "reward")) - batch.get(("next", BOLT_REWARD)).sum(-1, keepdim=True)
        with torch.no_grad():
            value_next = self._value(batch.get("next"), out.state)
        reward = env_reward.unsqueeze(1) + out.total  # [N, K, 1]
        cut = self.tables.truncation_ends  # a terminal-paid bolt makes every episode end a termination
        stop = (done if cut else terminated).float()
        return (reward + self.gamma * (1.0 - stop) * value_next).squeeze(-1), out.state

    def loss(self, batch: TensorDictBase, generator: torch.Generator | None = None) -> torch.Tensor:
        """The weighted auxiliary loss on a flat minibatch (with gradients into the critic)."""
        n = batch.shape[0]
        states = self.sample_states(n, generator)
        target, _ = self.targets(batch, states)
        logits, value = self._heads(batch, states)
        with torch.no_grad():
            action = batch.get("action").reshape(n, 1, 1).expand(n, self.states, 1)
            log_pi = torch.log_softmax(logits, -1).gather(-1, action).squeeze(-1)
            behaviour = batch.get(self._log_prob_key()).reshape(n, 1)
            rho = torch.exp(log_pi - behaviour).clamp_max(1.0)
        return self.coeff * (rho * (value.squeeze(-1) - target) ** 2).mean()

    # -- the agent at other automaton states -----------------------------------------------------------
    def _value(self, frames: TensorDictBase, states: torch.Tensor) -> torch.Tensor:
        return self._heads(frames, states)[1]

    def _heads(self, frames: TensorDictBase, states: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The agent's logits ``[N, K, A]`` and values ``[N, K, 1]`` on ``frames``' observations with the
        automaton one-hot of ``states`` ``[N, K, n_bolts]`` in place of their own."""
        n, k = states.shape[:2]
        inputs = []
        for key in self.agent.value.in_keys:
            if key == AUTOMATON_ONEHOT:
                inputs.append(self.tables.onehot(states.reshape(n * k, -1)))
            elif key != ACTION_MASK:  # the policy applies a shield's mask, not the network
                x = frames.get(key)
                inputs.append(x.unsqueeze(1).expand(n, k, *x.shape[1:]).reshape(n * k, *x.shape[1:]))
        logits, value = self.agent.network(*inputs)[:2]
        logits = logits.reshape(n, k, -1)
        if ACTION_MASK in self.agent.value.in_keys:
            mask = frames.get(ACTION_MASK).unsqueeze(1)
            logits = logits.masked_fill(~mask, torch.finfo(logits.dtype).min)
        return logits, value.reshape(n, k, 1)

    def _log_prob_key(self):
        return self.agent.policy.log_prob_keys[0]
