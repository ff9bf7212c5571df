"""Evaluation of a trained policy: mission success and per-bolt satisfaction with 95% intervals.

Each sub-environment plays a fixed share of the episodes, so short episodes are not over-represented.
Bolts can be *observed* as well (``rbp-eval --observe``): appended after the run's own, paying nothing and
ending no episode, while the policy reads only its own bolts' automaton states — so the episodes are the
ones it would play anyway, and their satisfaction of another bolt (e.g. another reading of a sentence) is
measured on them.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from rbplatform.agents.base import automaton_size
from rbplatform.bolt_specs import observed as observed_specs
from rbplatform.bolts import MultiBolt
from rbplatform.errors import RbpError
from rbplatform.keys import AUTOMATON_ONEHOT
from rbplatform.train import checkpoint as ckpt
from rbplatform.train.config import TrainConfig
from rbplatform.train.recording import Recorder, require_frames
from rbplatform.train.setup import Setup, build_agent, build_setup
from rbplatform.train.stats import Episodes, EpisodeStats, episode_metrics
from rbplatform.train.trace_recording import TraceRecorder


@dataclass
class Evaluation:
    """The outcomes of a policy's evaluation episodes."""

    episodes: Episodes
    bolt_names: list[str]
    greedy: bool
    count_possible: bool = False
    observed: int = 0  # the last ``observed`` bolts were only observed (not the policy's own)
    frames: list[np.ndarray] = field(default_factory=list)  # GIF frames of the recorded episodes
    traces: list[str] = field(default_factory=list)  # trace-file lines of the episodes (--record)

    @property
    def own_bolts(self) -> int:
        return len(self.bolt_names) - self.observed

    def metrics(self, prefix: str = "eval/") -> dict[str, float]:
        """``<prefix>episodes`` and the episodes' rates with their 95% intervals."""
        return {
            f"{prefix}episodes": float(len(self.episodes)),
            **episode_metrics(
                self.episodes,
                self.bolt_names,
                prefix,
                count_possible=self.count_possible,
                intervals=True,
                own_bolts=self.own_bolts,
            ),
        }

    def report(self) -> str:
        """The rates for people, one a line, the observed bolts marked."""
        m = self.metrics("")
        mode = "greedy" if self.greedy else "sampled"
        lines = [f"{len(self.episodes)} episodes, {mode} actions, mean length {m['episode_length']:.1f}"]
        keys = ["success_rate"] + (["bolt_satisfaction"] if self.own_bolts else [])
        keys += [f"bolt_{n}_satisfaction" for n in self.bolt_names]
        keys += [f"bolt_{n}_satisfaction_possible" for n in self.bolt_names]
        observed = {f"bolt_{n}_satisfaction" for n in self.bolt_names[self.own_bolts :]}
        shown = [k for k in keys if k in m]
        width = max(map(len, shown))
        for k in shown:
            tag = " (observed)" if k.removesuffix("_possible") in observed else ""
            lines.append(
                f"  {k:<{width}} {m[k]:.3f}  [95% CI {m[k + '_ci_low']:.3f}, {m[k + '_ci_high']:.3f}]{tag}"
            )
        return "\n".join(lines)


def play(
    env: EnvBase,
    policy: Callable[[TensorDictBase], TensorDictBase],
    episodes: int,
    n_bolts: int,
    greedy: bool = False,
    recorder: Recorder | None = None,
    traces: TraceRecorder | None = None,
) -> Episodes:
    """``episodes`` episodes split evenly over ``env``'s sub-environments (env 0's first ones filmed, every
    one's fluent trace recorded by ``traces``)."""
    n_envs = env.batch_size[0]
    quota = torch.tensor([episodes // n_envs + (i < episodes % n_envs) for i in range(n_envs)])
    done_count = torch.zeros(n_envs, dtype=torch.int64)
    stats = EpisodeStats(n_bolts)
    kept: list[Episodes] = []
    mode = ExplorationType.DETERMINISTIC if greedy else ExplorationType.RANDOM
    with torch.no_grad(), set_exploration_type(mode):
        td = env.reset()
        while (done_count < quota).any():
            if recorder is not None:
                recorder.observe(td, int(done_count[0]))
            td = policy(td)
            td, next_td = env.step_and_maybe_reset(td)
            if traces is not None:
                traces.observe(td["next"], done_count < quota)
            ended = stats.update(td.unsqueeze(-1))
            if len(ended):
                wanted = done_count[ended.env] < quota[ended.env]
                kept.append(ended[wanted])
                if recorder is not None and 0 in ended.env.tolist():
                    success = bool(ended.success[ended.env == 0][0])
                    recorder.observe(td["next"], int(done_count[0]), "success" if success else "end")
                done_count[ended.env] += 1
            td = next_td
    return Episodes.cat(kept, n_bolts)


def evaluate_policy(
    cfg: TrainConfig,
    agent,
    setup: Setup,
    episodes: int,
    greedy: bool,
    seed: int,
    record: int = 0,
    observed: int = 0,
    gif_required: bool = False,
    traces: bool = False,
) -> Evaluation:
    """Evaluate ``agent`` on fresh environments of ``cfg`` (seeded away from training).

    ``record``: film that many episodes where the environment can draw itself (with ``gif_required``,
    an environment that cannot is an error); ``observed``: the setup's last bolts are only observed, the
    policy does not read their automata; ``traces``: record every episode's fluent trace over the bolts'
    atoms (``Evaluation.traces``, lines of a trace file).
    """
    if traces and not setup.bolts:
        raise RbpError(
            "recording traces needs fluents to record, and this run has no bolts: name them with "
            "--observe '{name: monitor, formula: ...}' (the formula's atoms are recorded)"
        )
    n_envs = min(cfg.env.num_envs, max(episodes, 1))
    env = agent.wrap_env(setup.make_env(num_envs=n_envs, seed=seed, keep_fluents=traces))
    try:
        if record and gif_required:
            require_frames(env, cfg.env.plugin)
        policy = agent.acting_policy
        if observed:
            width = automaton_size(env.observation_spec) - sum(b.num_states for b in setup.bolts[-observed:])
            policy = _reading_first_automata(policy, width)
        recorder = Recorder(env, record) if record else None
        tracer = TraceRecorder(MultiBolt(setup.bolts).atoms, n_envs) if traces else None
        played = play(env, policy, episodes, len(setup.bolts), greedy, recorder, tracer)
    finally:
        env.close()
    frames = recorder.frames if recorder else []
    lines = tracer.lines if tracer else []
    return Evaluation(played, setup.bolt_names, greedy, setup.count_possible, observed, frames, lines)


def _reading_first_automata(
    policy: Callable[[TensorDictBase], TensorDictBase], width: int
) -> Callable[[TensorDictBase], TensorDictBase]:
    """``policy`` shown only the first ``width`` columns of the automaton one-hot (its own bolts')."""

    def act(td: TensorDictBase) -> TensorDictBase:
        full = td.get(AUTOMATON_ONEHOT)
        td.set(AUTOMATON_ONEHOT, full[..., :width])
        try:
            return policy(td)
        finally:
            td.set(AUTOMATON_ONEHOT, full)

    return act


def with_observed(cfg: TrainConfig, observe: Sequence[Mapping[str, Any]]) -> TrainConfig:
    """``cfg`` with the bolt specs ``observe`` appended, each paying nothing and ending no episode."""
    specs = [*copy.deepcopy(cfg.bolt.specs), *observed_specs(observe)]
    return replace(cfg, bolt=replace(cfg.bolt, specs=specs))


def load_policy(where: str | Path | ckpt.Checkpoint, seed: int = 0) -> tuple[ckpt.Checkpoint, Setup, Any]:
    """The checkpoint ``where`` names, the run's setup rebuilt from its config, and its trained agent."""
    state = where if isinstance(where, ckpt.Checkpoint) else ckpt.load(where)
    cfg = TrainConfig.from_dict(state.config)
    torch.set_num_threads(cfg.threads)
    setup = build_setup(cfg)
    probe = setup.make_env(num_envs=1, seed=seed)
    agent = build_agent(cfg, probe)
    probe.close()
    agent.network.load_state_dict(state.network)
    return state, setup, agent


def evaluate_checkpoint(
    where: str | Path | ckpt.Checkpoint,
    episodes: int,
    greedy: bool,
    seed: int,
    record: int = 0,
    observe: Sequence[Mapping[str, Any]] = (),
    gif_required: bool = False,
    traces: bool = False,
) -> Evaluation:
    """Rebuild the run of a checkpoint and evaluate its policy (with the extra bolts ``observe``; with
    ``traces``, recording each episode's fluent trace)."""
    state, setup, agent = load_policy(where, seed)
    cfg = TrainConfig.from_dict(state.config)
    if observe:
        cfg = with_observed(cfg, observe)
        setup = build_setup(cfg)
    return evaluate_policy(
        cfg, agent, setup, episodes, greedy, seed, record, len(observe), gif_required, traces
    )
