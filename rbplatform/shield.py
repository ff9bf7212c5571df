"""Shielding: the actions that would make a bolt unsatisfiable are masked before the agent acts.

When the environment can say which fluents each action would give — the ``successor_fluents`` hook of the
environment contract (:mod:`rbplatform.envs`) — the bolts' next states are known for every action before
the agent chooses one. :class:`Shield` writes ``action_mask`` (bool ``[B, n_actions]``): an action is
allowed unless it takes a shielded bolt that is not violated yet into a dead state (one from which no
accepting state can be reached). Where every action would, all are allowed: the shield cannot help there,
and :attr:`Shield.cornered` counts those steps. Agents built with ``action_mask``
(:func:`rbplatform.agents.base.build_actor_critic`) give masked actions probability 0.

This is the preemptive shield of Alshiekh et al. (AAAI 2018) with each bolt's minimal DFA as the safety
automaton: a one-step look-ahead, exact because a minimal DFA's dead states are exactly the states from
which the formula can no longer be satisfied. It does not look further ahead than one step: a state from
which every continuation fails later is not avoided before it is entered (shield the formula's safety part,
or end episodes on violation).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from torchrl.data import Binary, Composite
from torchrl.envs import Transform

from rbplatform.bolt_tables import BoltTables
from rbplatform.bolts import MultiBolt
from rbplatform.envs import hook
from rbplatform.errors import BoltError
from rbplatform.keys import ACTION_MASK, AUTOMATON_STATE, BOLT_VIOLATED


class Shield(Transform):
    """Writes ``action_mask`` after every reset and step; place it after the bolts' ``BoltTransform``.

    Args:
        multibolt: the bolts the ``BoltTransform`` steps (the same object or an equal one).
        n_actions: the size of the environment's discrete action space.
        bolts: the indices of the bolts to shield (default: all).
        tables: the ``BoltTransform``'s tables of ``multibolt``, to step instead of building them again.
    """

    def __init__(
        self,
        multibolt: MultiBolt,
        n_actions: int,
        bolts: Sequence[int] | None = None,
        tables: BoltTables | None = None,
    ):
        super().__init__(in_keys=[AUTOMATON_STATE, BOLT_VIOLATED], out_keys=[ACTION_MASK])
        self.tables = tables if tables is not None else BoltTables(multibolt)
        self.n_atoms = len(multibolt.atoms)
        self.n_actions = int(n_actions)
        chosen = range(len(multibolt)) if bolts is None else bolts
        shielded = torch.zeros(len(multibolt), dtype=torch.bool)
        for b in chosen:
            if not 0 <= b < len(multibolt):
                raise BoltError(f"Shield: there is no bolt {b} (the bolts are 0..{len(multibolt) - 1})")
            shielded[b] = True
        self.register_buffer("shielded", shielded)
        self.cornered = 0  # steps of a sub-environment on which no action was safe

    def _mask(self, td: TensorDictBase) -> TensorDictBase:
        successors = hook(self.parent, "successor_fluents")
        if successors is None:
            raise BoltError(
                "Shield: the environment has no successor_fluents hook, so which fluents an action would "
                "give is unknown (see rbplatform.envs)"
            )
        state = td.get(AUTOMATON_STATE)
        fluents = torch.as_tensor(successors(td), dtype=torch.bool)[..., : self.n_atoms]
        expected = (*state.shape[:-1], self.n_actions, self.n_atoms)
        if tuple(fluents.shape) != expected:
            raise BoltError(
                f"Shield: successor_fluents gave shape {tuple(fluents.shape)}, expected {expected}"
            )
        ahead = self.tables.step(state.unsqueeze(-2).expand(*expected[:-1], state.shape[-1]), fluents)
        alive = ~td.get(BOLT_VIOLATED) & self.shielded  # violated bolts cannot be saved any more
        mask = ~(ahead.violated & alive.unsqueeze(-2)).any(-1)
        cornered = ~mask.any(-1, keepdim=True)
        self.cornered += int(cornered.sum())
        td.set(ACTION_MASK, mask | cornered)
        return td

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        return self._mask(next_tensordict)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._mask(tensordict_reset)

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        raise BoltError("Shield reads the environment's state; use it in a TransformedEnv")

    forward = _call

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        batch, device = observation_spec.shape, observation_spec.device
        shape = (*batch, self.n_actions)
        observation_spec[ACTION_MASK] = Binary(n=self.n_actions, shape=shape, dtype=torch.bool, device=device)
        return observation_spec

    def __repr__(self) -> str:
        return f"{type(self).__name__}(bolts={self.shielded.nonzero().flatten().tolist()})"
