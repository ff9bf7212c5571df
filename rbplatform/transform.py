"""``BoltTransform``: restraining bolts as a torchrl transform.

The environment writes the fluents after every step and reset (``fluents``, bool ``[..., k]``, in the
bolts' atom order); the transform consumes them — the agent never sees fluents — steps every automaton of
every sub-environment with one gather, and writes

- ``automaton_state`` int64 ``[..., n_bolts]``: each bolt's mixed-radix state;
- ``automaton_onehot`` float ``[..., Σ states]``: the bolts' one-hots concatenated (what agents read);
- ``bolt_reward`` float ``[..., n_bolts]``: this transition's reward of each bolt (0 after reset), whose sum
  is added to ``reward``;
- ``bolt_satisfied`` / ``bolt_violated`` bool ``[..., n_bolts]``: all rules accepting / some rule dead.

A bolt with ``terminate_on_violation`` sets ``terminated`` and ``done`` on the violating transition; a bolt
paying ``terminal`` sets ``terminated`` on every truncation (:mod:`rbplatform.reward_modes`, "Truncation").

>>> bolt = Bolt([("F(at_red) & F(at_blue)", 1.0)], fluents="corridor", mode="on_accept")
>>> env = make_env("corridor", "corridor-8", bolt, num_envs=16)   # the template plugin's corridor
>>> env.rollout(20, break_when_any_done=False)["next", "bolt_reward"].shape
torch.Size([16, 20, 1])
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Binary, Bounded, Composite, Unbounded
from torchrl.envs import Compose, EnvBase, Transform, TransformedEnv

from rbplatform import plugins
from rbplatform.bolt_tables import BoltTables
from rbplatform.bolts import Bolt, MultiBolt, as_multibolt
from rbplatform.errors import BoltError
from rbplatform.keys import (
    AUTOMATON_ONEHOT,
    AUTOMATON_STATE,
    BOLT_OUTPUTS,
    BOLT_REWARD,
    BOLT_SATISFIED,
    BOLT_VIOLATED,
    FLUENTS,
)
from rbplatform.presence import PresenceFluents, SplitPresence
from rbplatform.shield import Shield


def _entries(td: TensorDictBase, device: torch.device) -> dict | None:
    """The key -> value dict of a plain, unlocked TensorDict on ``device`` (or none), else None.

    Writing there is what ``td._set_str(key, value, inplace=False, validated=True)`` does (torchrl writes
    its own step outputs that way) for values whose batch shape and device we built to match; the per-key
    validation of ``set`` would otherwise cost as much as stepping the automata.
    """
    if type(td) is TensorDict and not td.is_locked and (td.device is None or td.device == device):
        return td._tensordict
    return None


class BoltTransform(Transform):
    """Steps restraining bolts on the ``fluents`` of an environment and adds their rewards.

    Args:
        bolts: a :class:`~rbplatform.bolts.Bolt`, several, or a :class:`~rbplatform.bolts.MultiBolt`.
        fluents_key: where the environment writes the fluents (removed from the output and the spec).
        keep_fluents: leave ``fluents`` in the output (for debugging; agents should not read it).
    """

    def __init__(
        self,
        bolts: Bolt | MultiBolt | Iterable[Bolt],
        fluents_key: str = FLUENTS,
        *,
        keep_fluents: bool = False,
    ):
        super().__init__(in_keys=[fluents_key], out_keys=list(BOLT_OUTPUTS))
        self.multibolt = as_multibolt(bolts)
        self.tables = BoltTables(self.multibolt)
        # the hot path reads a plain attribute, not nn.Module's __getattr__ for a child module
        object.__setattr__(self, "_tables", self.tables)
        self.fluents_key = fluents_key
        self.keep_fluents = keep_fluents

    @property
    def num_bolts(self) -> int:
        return len(self.multibolt)

    def _apply(
        self, fn, *args, **kwargs
    ):  # .to(device) replaces the buffers: keep the plain reference in step
        out = super()._apply(fn, *args, **kwargs)
        object.__setattr__(self, "_tables", self.tables)
        return out

    def inv(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Nothing to invert. The input is passed on as is (``Transform.inv`` would copy it at every step);
        it is copied only when ``TransformedEnv`` is about to edit it (partial steps)."""
        if "_step" in tensordict.keys():  # noqa: SIM118 (a TensorDict has no __contains__)
            return tensordict.clone(False)
        return tensordict

    @property
    def _reward_dtype(self) -> torch.dtype:
        parent = self.parent
        return parent.full_reward_spec["reward"].dtype if parent is not None else torch.float32

    # -- running ---------------------------------------------------------------------------------------------

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        tables = self._tables
        entries = _entries(next_tensordict, tables.initial.device)
        if entries is None:
            return self._step_generic(tensordict, next_tensordict)
        key = self.fluents_key
        fluents = entries.get(key) if self.keep_fluents else entries.pop(key, None)
        if fluents is None:
            self._no_fluents()
        state = tensordict.get(AUTOMATON_STATE, None)
        if state is None:  # a step from a tensordict that never saw reset: the automata are at q0
            state = tables.initial.expand(*fluents.shape[:-1], tables.n_bolts)
        done = entries["done"]
        terminated = done if tables.truncation_ends else entries.get("terminated", done)
        reward = entries["reward"]
        out = tables.step(state, fluents, done, terminated, reward.dtype)
        if tables.can_stop:
            entries["done"] = done | out.stop
        if tables.can_stop or tables.truncation_ends:
            entries["terminated"] = terminated | out.stop
        entries.update(
            {
                "reward": reward + out.total,
                AUTOMATON_STATE: out.state,
                AUTOMATON_ONEHOT: out.onehot,
                BOLT_REWARD: out.reward,
                BOLT_SATISFIED: out.satisfied,
                BOLT_VIOLATED: out.violated,
            }
        )
        return next_tensordict

    def _step_generic(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        """:meth:`_step` through the TensorDictBase API (lazy stacks, other devices, locked tensordicts)."""
        if self.keep_fluents:
            fluents = next_tensordict.get(self.fluents_key, None)
        else:
            fluents = next_tensordict.pop(self.fluents_key, None)
        if fluents is None:
            self._no_fluents()
        tables = self._tables
        state = tensordict.get(AUTOMATON_STATE, None)
        if state is None:
            state = tables.initial.expand(*fluents.shape[:-1], tables.n_bolts)
        done = next_tensordict.get("done")
        terminated = done if tables.truncation_ends else next_tensordict.get("terminated", done)
        reward = next_tensordict.get("reward")
        out = tables.step(state, fluents, done, terminated, reward.dtype)
        if tables.can_stop:
            next_tensordict.set("done", done | out.stop)
        if tables.can_stop or tables.truncation_ends:
            next_tensordict.set("terminated", terminated | out.stop)
        next_tensordict.set("reward", reward + out.total)
        next_tensordict.set(AUTOMATON_STATE, out.state)
        next_tensordict.set(AUTOMATON_ONEHOT, out.onehot)
        next_tensordict.set(BOLT_REWARD, out.reward)
        next_tensordict.set(BOLT_SATISFIED, out.satisfied)
        next_tensordict.set(BOLT_VIOLATED, out.violated)
        return next_tensordict

    def _no_fluents(self):
        raise BoltError(
            f"BoltTransform: the environment wrote no {self.fluents_key!r}; build it with "
            "fluents=bolt.fluent_factory() (or use rbplatform.transform.make_env)"
        )

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        # The automata start in q0, the state of the empty trace, whatever holds at reset; rows that are
        # not being reset keep their values (torchrl merges reset output under the `_reset` mask).
        template = self._reset_values(tensordict_reset.batch_size)
        entries = _entries(tensordict_reset, self._tables.initial.device)
        if entries is None:
            if not self.keep_fluents:
                tensordict_reset.pop(self.fluents_key, None)
            for key, value in template.items():
                tensordict_reset.set(key, value.clone())
            return tensordict_reset
        if not self.keep_fluents:
            entries.pop(self.fluents_key, None)
        entries.update({key: value.clone() for key, value in template.items()})
        return tensordict_reset

    def _reset_values(self, batch_size: torch.Size) -> dict[str, torch.Tensor]:
        """The five outputs at reset (q0 everywhere), built once per batch shape and device."""
        t = self._tables
        key = (tuple(batch_size), t.initial.device)
        cache = self.__dict__.setdefault("_reset_cache", {})
        if key not in cache:
            shape = (*batch_size, t.n_bolts)
            state = t.initial.expand(shape).clone()
            cache[key] = {
                AUTOMATON_STATE: state,
                AUTOMATON_ONEHOT: t.onehot(state),
                BOLT_REWARD: torch.zeros(shape, dtype=self._reward_dtype, device=state.device),
                BOLT_SATISFIED: t.initial_satisfied.expand(shape).clone(),
                BOLT_VIOLATED: t.initial_violated.expand(shape).clone(),
            }
        return cache[key]

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        raise BoltError("BoltTransform steps automata inside an environment; use it in a TransformedEnv")

    forward = _call

    # -- specs -----------------------------------------------------------------------------------------------

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        spec = observation_spec.get(self.fluents_key, None)
        k = len(self.multibolt.atoms)
        if spec is None:
            raise BoltError(
                f"BoltTransform: the environment declares no {self.fluents_key!r} observation; build it with "
                "fluents=bolt.fluent_factory() (or use rbplatform.transform.make_env)"
            )
        if spec.shape[-1] != k:
            raise BoltError(
                f"BoltTransform: the environment's {self.fluents_key!r} has {spec.shape[-1]} entries but the "
                f"bolts read {k} atoms {self.multibolt.atoms}"
            )
        if not self.keep_fluents:
            del observation_spec[self.fluents_key]
        batch, device, n = observation_spec.shape, observation_spec.device, self.num_bolts
        shape = (*batch, n)
        high = torch.tensor([b.num_states - 1 for b in self.multibolt.bolts], dtype=torch.int64)
        observation_spec[AUTOMATON_STATE] = Bounded(
            low=torch.zeros(shape, dtype=torch.int64),
            high=high.expand(shape).clone(),
            shape=shape,
            dtype=torch.int64,
            device=device,
        )
        observation_spec[AUTOMATON_ONEHOT] = Bounded(
            low=0.0, high=1.0, shape=(*batch, self.tables.onehot_size), dtype=torch.float32, device=device
        )
        observation_spec[BOLT_REWARD] = Unbounded(shape=shape, dtype=self._reward_dtype, device=device)
        observation_spec[BOLT_SATISFIED] = Binary(n=n, shape=shape, dtype=torch.bool, device=device)
        observation_spec[BOLT_VIOLATED] = Binary(n=n, shape=shape, dtype=torch.bool, device=device)
        return observation_spec

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(bolts={list(self.multibolt.names)}, atoms={list(self.multibolt.atoms)})"
        )


def make_env(
    env_plugin: str,
    env_id: str,
    bolts: Bolt | MultiBolt | Iterable[Bolt] = (),
    *,
    num_envs: int = 1,
    seed: int | None = None,
    device: str = "cpu",
    count_possible: bool = False,
    keep_fluents: bool = False,
    shield: bool = False,
    **options: Any,
) -> EnvBase:
    """The ``rbplatform.envs`` plugin's environment restrained by ``bolts``: their fluent extractor and a
    :class:`BoltTransform` (the plain environment when there are none).

    With ``count_possible`` the fluents plugins' ``can_satisfy`` hooks also fill ``bolt_possible``
    (:mod:`rbplatform.presence`); with ``keep_fluents`` the bolts' ``fluents`` stay in the output (for
    recording traces; agents never read them); with ``shield`` a :class:`~rbplatform.shield.Shield` writes
    ``action_mask`` (the environment needs the ``successor_fluents`` hook). ``options`` go to the plugin's
    ``make``.
    """
    make = plugins.load("envs", env_plugin)
    if not isinstance(bolts, Bolt | MultiBolt):
        bolts = list(bolts)
    if not bolts:
        return make(env_id, num_envs=num_envs, seed=seed, fluents=None, device=device, **options)
    multibolt = as_multibolt(bolts)
    fluents = multibolt.fluent_factory()
    bolt_transform = BoltTransform(multibolt, keep_fluents=keep_fluents)
    transforms: list[Transform] = [bolt_transform]
    if count_possible:
        fluents = PresenceFluents.of(fluents, multibolt.bolts)
        transforms.insert(0, SplitPresence(len(multibolt)))
    base = make(env_id, num_envs=num_envs, seed=seed, fluents=fluents, device=device, **options)
    if shield:
        if getattr(base, "successor_fluents", None) is None:
            raise BoltError(
                f"a shield (bolt.shield=true) needs the environment's successor_fluents hook, and the "
                f"{env_plugin!r} plugin's {type(base).__name__} has none (see rbplatform.envs)"
            )
        n_actions = getattr(base.action_spec.space, "n", None)
        if n_actions is None:
            raise BoltError(
                f"a shield masks discrete actions; {env_plugin!r} has {type(base.action_spec).__name__}"
            )
        transforms.append(Shield(multibolt, int(n_actions), tables=bolt_transform.tables))
    return TransformedEnv(base, Compose(*transforms) if len(transforms) > 1 else transforms[0])
