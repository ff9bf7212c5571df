"""From a resolved config to what PPO needs: the bolts, a factory of (bolted) environments, the agent."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import torch
from torchrl.envs import Compose, EnvBase, TransformedEnv

from rbplatform import plugins
from rbplatform.agents import ActorCritic
from rbplatform.train.bolt_setup import BoltSpec, build_bolts
from rbplatform.train.presence import PresenceFluents, SplitPresence, objects_of


@dataclass
class Setup:
    """What one training run is made of."""

    make_env: Callable[..., EnvBase]
    bolts: list[BoltSpec]
    plugins_used: list[tuple[str, str]] = field(default_factory=list)
    count_possible: bool = False

    @property
    def bolt_names(self) -> list[str]:
        return [b.name for b in self.bolts]


def build_setup(cfg: dict[str, Any]) -> Setup:
    """Translate and compile the bolts, and prepare a factory for the environments they restrain."""
    from rbplatform.bolts import MultiBolt
    from rbplatform.transform import BoltTransform

    env_cfg = cfg["env"]
    make_base = plugins.load("envs", env_cfg["plugin"])
    used = [("envs", env_cfg["plugin"]), ("agents", cfg["agent"]["plugin"])]
    bolts = build_bolts(cfg)
    multibolt = MultiBolt([b.bolt for b in bolts]) if bolts else None
    fluent_factory: Callable[[], Any] | None = None
    count_possible = False
    if multibolt is not None:
        used += [("fluents", cfg["fluents"]["plugin"]), ("bolts", "formula")]
        if any(b.sentences for b in bolts):
            used.append(("translators", cfg["translator"]["plugin"]))
        fluent_factory = multibolt.fluent_factory()
        if cfg["bolt"].get("count_possible", True):
            vocabulary = plugins.load("fluents", cfg["fluents"]["plugin"]).vocabulary()
            objects = tuple(objects_of(b.atoms, vocabulary) for b in bolts)
            count_possible = any(objects)  # bolts over plain propositions are always possible
            if count_possible:
                fluent_factory = PresenceFluents(fluent_factory, objects)

    def make_env(num_envs: int | None = None, seed: int | None = None) -> EnvBase:
        env = make_base(
            env_cfg["id"],
            num_envs=num_envs or env_cfg["num_envs"],
            seed=cfg["seed"] if seed is None else seed,
            fluents=fluent_factory,
            device=cfg.get("device", "cpu"),
            **(env_cfg.get("options") or {}),
        )
        if multibolt is None:
            return env
        transforms = [SplitPresence(len(bolts))] if count_possible else []
        return TransformedEnv(env, Compose(*transforms, BoltTransform(multibolt)))

    return Setup(make_env=make_env, bolts=bolts, plugins_used=used, count_possible=count_possible)


def build_agent(cfg: dict[str, Any], env: EnvBase) -> ActorCritic:
    """The configured agent plugin, built for ``env``'s observation and action specs."""
    agent_cfg = cfg["agent"]
    factory = plugins.load("agents", agent_cfg["plugin"])
    torch.manual_seed(cfg["seed"])
    return factory(env.observation_spec, env.action_spec, **(agent_cfg.get("options") or {}))
