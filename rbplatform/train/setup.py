"""From a checked config to what PPO needs: the bolts, a factory of (bolted) environments, the agent.

Everything here can fail on bad input (a sentence that does not translate, an atom the fluents cannot
ground, an agent that does not fit the environment), so ``rbp-train`` builds it before it creates the
MLflow run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import torch
from torchrl.envs import EnvBase

from rbplatform import plugins
from rbplatform.agents import ActorCritic
from rbplatform.bolt_specs import BoltContext, build_bolts
from rbplatform.bolts import Bolt
from rbplatform.errors import RbpError
from rbplatform.presence import checkable
from rbplatform.train.config import ConfigError, TrainConfig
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


def build_setup(cfg: TrainConfig) -> Setup:
    """Translate and compile the bolts, and prepare a factory for the environments they restrain."""
    env, bolt, translator = cfg.env, cfg.bolt, cfg.translator
    context = BoltContext(
        fluents=cfg.fluents.plugin,
        gamma=cfg.algo.gamma,
        make_translator=partial(_translator, translator.plugin, dict(translator.options)),
    )
    bolts = build_bolts(vars(bolt), context)
    used = [("envs", env.plugin), ("agents", cfg.agent.plugin)]
    if bolts:
        used.append(("fluents", cfg.fluents.plugin))
        used += sorted({("bolts", spec.get("plugin", bolt.plugin)) for spec in bolt.specs})
        if any(b.sentences for b in bolts):
            used.append(("translators", translator.plugin))
    count_possible = bolt.count_possible and checkable(bolts)
    if bolt.shield and not bolts:
        raise ConfigError("bolt.shield=true: there is no bolt to shield (bolt.specs is empty)")

    def make(num_envs: int | None = None, seed: int | None = None, keep_fluents: bool = False) -> EnvBase:
        return make_env(
            env.plugin,
            env.id,
            bolts,
            num_envs=num_envs or env.num_envs,
            seed=cfg.seed if seed is None else seed,
            device=cfg.device,
            count_possible=count_possible,
            keep_fluents=keep_fluents,
            shield=bolt.shield,
            **env.options,
        )

    return Setup(make_env=make, bolts=bolts, plugins_used=used, count_possible=count_possible)


def _translator(name: str, options: dict[str, Any]):
    return plugins.build("translators", name, options)


def build_agent(cfg: TrainConfig, env: EnvBase) -> ActorCritic:
    """The configured agent plugin, built for ``env``'s observation and action specs.

    A factory that fails on its options (an unknown one, a value torch cannot build) is one ConfigError
    naming ``agent.options``, not a traceback from inside torch.
    """
    factory = plugins.load("agents", cfg.agent.plugin)
    torch.manual_seed(cfg.seed)
    try:
        return factory(env.observation_spec, env.action_spec, **cfg.agent.options)
    except RbpError:
        raise
    except (TypeError, ValueError, RuntimeError) as exc:
        detail = str(exc).splitlines()[0] if str(exc) else ""
        raise ConfigError(
            f"agent.options={cfg.agent.options}: the {cfg.agent.plugin!r} agent cannot be built with them "
            f"({type(exc).__name__}: {detail})"
        ) from None


def build_trainee(cfg: TrainConfig, setup: Setup) -> ActorCritic:
    """The agent for ``setup``'s environment, checked against how PPO will cut its batches."""
    probe = setup.make_env(num_envs=1, seed=cfg.seed)
    try:
        agent = build_agent(cfg, probe)
    finally:
        probe.close()
    algo = cfg.algo
    steps = algo.frames_per_batch // cfg.env.num_envs
    if agent.memory and (steps % algo.recurrence or algo.minibatch_size % algo.recurrence):
        raise ConfigError(
            f"algo.recurrence={algo.recurrence} must divide the steps per environment in a batch ({steps}) "
            f"and algo.minibatch_size={algo.minibatch_size}"
        )
    return agent
