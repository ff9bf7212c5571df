"""From a resolved config to what PPO needs: the bolts, a factory of (bolted) environments, the agent."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import torch
from torchrl.envs import EnvBase

from rbplatform import plugins
from rbplatform.agents import ActorCritic
from rbplatform.bolt_specs import DEFAULT_PLUGIN, BoltContext, build_bolts
from rbplatform.bolts import Bolt
from rbplatform.presence import checkable
from rbplatform.transform import make_env


@dataclass
class Setup:
    """What one training run is made of."""

    make_env: Callable[..., EnvBase]
    bolts: list[Bolt]
    plugins_used: list[tuple[str, str]] = field(default_factory=list)
    count_possible: bool = False

    @property
    def bolt_names(self) -> list[str]:
        return [b.name for b in self.bolts]


def build_setup(cfg: dict[str, Any]) -> Setup:
    """Translate and compile the bolts, and prepare a factory for the environments they restrain."""
    env_cfg, bolt_cfg, translator_cfg = cfg["env"], cfg.get("bolt") or {}, cfg["translator"]
    context = BoltContext(
        fluents=cfg["fluents"]["plugin"],
        gamma=float(cfg["algo"]["gamma"]),
        make_translator=partial(
            _translator, translator_cfg["plugin"], dict(translator_cfg.get("options") or {})
        ),
    )
    bolts = build_bolts(bolt_cfg, context)
    used = [("envs", env_cfg["plugin"]), ("agents", cfg["agent"]["plugin"])]
    if bolts:
        used.append(("fluents", context.fluents))
        plugin = bolt_cfg.get("plugin") or DEFAULT_PLUGIN
        used += sorted({("bolts", spec.get("plugin", plugin)) for spec in bolt_cfg["specs"]})
        if any(b.sentences for b in bolts):
            used.append(("translators", translator_cfg["plugin"]))
    count_possible = bool(bolt_cfg.get("count_possible", True)) and checkable(bolts)

    def make(num_envs: int | None = None, seed: int | None = None) -> EnvBase:
        return make_env(
            env_cfg["plugin"],
            env_cfg["id"],
            bolts,
            num_envs=num_envs or env_cfg["num_envs"],
            seed=cfg["seed"] if seed is None else seed,
            device=cfg.get("device", "cpu"),
            count_possible=count_possible,
            **(env_cfg.get("options") or {}),
        )

    return Setup(make_env=make, bolts=bolts, plugins_used=used, count_possible=count_possible)


def _translator(name: str, options: dict[str, Any]):
    return plugins.load("translators", name)(**options)


def build_agent(cfg: dict[str, Any], env: EnvBase) -> ActorCritic:
    """The configured agent plugin, built for ``env``'s observation and action specs."""
    agent_cfg = cfg["agent"]
    factory = plugins.load("agents", agent_cfg["plugin"])
    torch.manual_seed(cfg["seed"])
    return factory(env.observation_spec, env.action_spec, **(agent_cfg.get("options") or {}))
