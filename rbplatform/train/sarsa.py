"""Tabular Sarsa(λ), the restraining-bolt papers' learner (``rbp-train algo=sarsa``), on the batched envs.

The state is the mixed-radix number of the discrete observations (every ``Categorical``/bounded integer or
bool key the agent may read, or ``algo.in_keys``) and the bolts' ``automaton_state``: the papers'
"discretised features × automaton state". The Q-table is ``[states, actions]`` (numpy, float64). Each
sub-environment acts ε-greedily (ties broken at random) and keeps its own eligibility trace as its last
``algo.trace_length`` visits — replacing (a revisited pair's trace is set back to 1) or accumulating — so
that the batch's ``B`` episodes update one table side by side:

    δ = r + γ·Q(s', a')·(1 − terminated) − Q(s, a),     Q += α·δ·e,     e ← γλ·e

with the concurrent updates of an entry that several episodes' traces hold averaged, not summed
(:meth:`Traces.update`; with one sub-environment it is exactly the above).

A truncated episode bootstraps from its last state; any episode's end clears its trace. The reward is the
bolted env's (the mission's plus the bolt's, shaped as ``bolt.reward_mode`` says). Every
``algo.frames_per_batch`` frames the run logs what PPO's runs log where it applies (``train/fps``,
``train/episodes``, :func:`~rbplatform.train.stats.episode_metrics`) plus ``train/epsilon`` and
``train/q_visited`` (the fraction of the table's entries ever updated); at the end it evaluates the
greedy policy (``eval/*``) and saves the table (``q_table.npz``, also an MLflow artifact).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import Composite, TensorSpec
from tqdm import tqdm

from rbplatform.keys import (
    AUTOMATON_ONEHOT,
    AUTOMATON_STATE,
    BOLT_POSSIBLE,
    BOLT_REWARD,
    BOLT_SATISFIED,
    NOT_FOR_AGENTS,
    SUCCESS,
)
from rbplatform.train.config import ConfigError, SarsaConfig, TrainConfig
from rbplatform.train.stats import Episodes, EpisodeStats, episode_metrics

if TYPE_CHECKING:
    from rbplatform.train.setup import Setup
    from rbplatform.train.tracking import Tracker

STAT_KEYS = ("reward", "done", SUCCESS, BOLT_REWARD, BOLT_SATISFIED, BOLT_POSSIBLE)


@dataclass
class StateIndex:
    """The table row of an observation: the mixed-radix number of its discrete keys' elements."""

    keys: tuple[str, ...]
    lows: tuple[int, ...]
    radices: tuple[tuple[int, ...], ...]  # per key, the radix of each element
    num_states: int

    @classmethod
    def of(cls, spec: Composite, batch_dims: int, in_keys: list[str] | None) -> StateIndex:
        """From an env's observation spec; a key that is not discrete or bounded is one ConfigError."""
        if in_keys is None:
            keys = [
                k
                for k in spec
                if isinstance(k, str)
                and k != AUTOMATON_ONEHOT
                and (k not in NOT_FOR_AGENTS or k == AUTOMATON_STATE)
            ]
        else:
            missing = [k for k in in_keys if k not in spec]
            if missing:
                raise ConfigError(
                    f"algo.in_keys={in_keys}: no observation {missing[0]!r} "
                    f"(there are: {', '.join(sorted(map(str, spec.keys())))})"
                )
            keys = list(in_keys)
        lows, radices, total = [], [], 1
        for key in keys:
            low, high = _bounds(key, spec[key])
            elements = math.prod(spec[key].shape[batch_dims:])
            lows.append(low)
            radices.append((high - low + 1,) * elements)
            total *= (high - low + 1) ** elements
        if not keys:
            raise ConfigError("algo=sarsa: the environment has no discrete observation to make a state of")
        return cls(tuple(keys), tuple(lows), tuple(radices), total)

    def __call__(self, td: TensorDictBase) -> np.ndarray:
        """int64 ``[B]``: each row's state number."""
        index: np.ndarray | None = None
        for key, low, radices in zip(self.keys, self.lows, self.radices, strict=True):
            values = td.get(key).reshape(td.shape[0], -1).numpy(force=True).astype(np.int64) - low
            for j, radix in enumerate(radices):
                index = values[:, j] if index is None else index * radix + values[:, j]
        assert index is not None
        return index

    def describe(self) -> str:
        parts = [f"{k} ({'×'.join(map(str, r))})" for k, r in zip(self.keys, self.radices, strict=True)]
        return f"{self.num_states} states: " + ", ".join(parts)


def _bounds(key: str, spec: TensorSpec) -> tuple[int, int]:
    if spec.dtype == torch.bool:
        return 0, 1
    if spec.dtype.is_floating_point or spec.dtype.is_complex:
        raise ConfigError(
            f"algo=sarsa: observation {key!r} is {spec.dtype} (a table needs discrete values); choose the "
            f"state's keys with algo.in_keys=[...]"
        )
    n = getattr(spec.space, "n", None)
    if n is not None:
        return 0, int(n) - 1
    low, high = getattr(spec.space, "low", None), getattr(spec.space, "high", None)
    if low is None or high is None or not torch.isfinite(low.double()).all() or int(high.max()) > 2**31:
        raise ConfigError(f"algo=sarsa: observation {key!r} has no bounded range; choose algo.in_keys=[...]")
    return int(low.min()), int(high.max())


class Traces:
    """Per sub-environment, its last ``length`` visited (state, action) entries and their traces.

    ``latest`` marks each row's newest visit of an entry: with replacing traces the older ones are zeroed,
    with accumulating traces they stay and add up.
    """

    def __init__(self, num_envs: int, length: int, replacing: bool):
        self.entry = np.zeros((num_envs, length), dtype=np.int64)
        self.value = np.zeros((num_envs, length), dtype=np.float64)
        self.latest = np.zeros((num_envs, length), dtype=bool)
        self.replacing, self.length, self.t = replacing, length, 0

    def visit(self, entries: np.ndarray) -> None:
        again = self.entry == entries[:, None]
        self.latest[again] = False
        if self.replacing:
            self.value[again] = 0.0
        slot = self.t % self.length
        self.entry[:, slot], self.value[:, slot], self.latest[:, slot] = entries, 1.0, True
        self.t += 1

    def clear(self, rows: np.ndarray) -> None:
        self.value[rows] = 0.0
        self.latest[rows] = False

    def update(self, flat: np.ndarray, step: np.ndarray) -> None:
        """``flat[x] += Σ_b step_b·e_b(x) / max(1, Σ_b ē_b(x))``, ``ē_b`` the newest visit's trace.

        One sub-environment alone is Sarsa(λ)'s ``Q += α·δ·e``. Where several episodes' traces hold the same
        entry (every episode passes its start state) their updates are averaged instead of summed, so the
        step size stays α whatever the number of sub-environments (summed, B episodes dying at once would
        move a shared entry by B·α·δ and the table diverges).
        """
        live = self.value > 1e-12
        entries, inverse = np.unique(self.entry[live], return_inverse=True)
        change = np.bincount(inverse, (step[:, None] * self.value)[live], minlength=len(entries))
        presence = np.bincount(inverse, (self.value * self.latest)[live], minlength=len(entries))
        flat[entries] += change / np.maximum(presence, 1.0)


@dataclass
class SarsaResult:
    """A finished run: counters, the per-batch history, each episode's outcome in order of ending."""

    frames: int
    episodes: int
    q: np.ndarray
    index: StateIndex
    history: list[dict[str, float]] = field(default_factory=list)
    episode_log: list[Episodes] = field(default_factory=list)
    table: Path | None = None


class EpsilonGreedy:
    """ε-greedy over a Q-table's rows, ties broken at random."""

    def __init__(self, q: np.ndarray, rng: np.random.Generator):
        self.q, self.rng = q, rng

    def __call__(self, states: np.ndarray, epsilon: float) -> np.ndarray:
        values = self.q[states]
        noisy = values + self.rng.random(values.shape) * 1e-9 * (1.0 + np.abs(values))
        greedy = noisy.argmax(axis=1)
        explore = self.rng.random(len(states)) < epsilon
        return np.where(explore, self.rng.integers(0, self.q.shape[1], size=len(states)), greedy)


def train(
    cfg: TrainConfig,
    output_dir: str | Path,
    *,
    setup: Setup,
    tracker: Tracker | None = None,
    progress: bool = True,
) -> SarsaResult:
    """Run Sarsa(λ) as ``cfg.algo`` (a :class:`SarsaConfig`) says."""
    algo: SarsaConfig = cfg.algo
    env = setup.make_env(seed=cfg.seed)
    index = StateIndex.of(env.observation_spec, 1, algo.in_keys)
    actions = int(env.action_spec.space.n)
    if index.num_states * actions > algo.max_table:
        raise ConfigError(
            f"algo.max_table={algo.max_table}: the Q-table would have {index.num_states * actions} entries "
            f"({index.describe()}; {actions} actions); coarser features or algo.in_keys=[...]"
        )
    rng = np.random.default_rng(cfg.seed)
    torch.manual_seed(cfg.seed)
    q = np.full((index.num_states, actions), float(algo.initial_q))
    flat = q.reshape(-1)
    visited = np.zeros(flat.shape, dtype=bool)
    policy = EpsilonGreedy(q, rng)
    n = cfg.env.num_envs
    traces = Traces(n, algo.trace_length, algo.traces == "replacing")
    decay = algo.gamma * algo.trace_decay
    anneal_over = algo.anneal_episodes or algo.total_episodes
    stats = EpisodeStats(len(setup.bolts))
    result = SarsaResult(0, 0, q, index)
    bar = tqdm(total=algo.total_frames, unit="frames", disable=not progress)

    def epsilon() -> float:
        if algo.epsilon_final is None or not anneal_over:
            return algo.epsilon
        return algo.epsilon + (algo.epsilon_final - algo.epsilon) * min(result.episodes / anneal_over, 1.0)

    root = env.reset()
    state = index(root)
    action = policy(state, epsilon())
    steps_per_batch = algo.frames_per_batch // n
    try:
        while result.frames < algo.total_frames and (
            algo.total_episodes is None or result.episodes < algo.total_episodes
        ):
            tick, kept = time.perf_counter(), []
            for _ in range(steps_per_batch):
                root.set("action", torch.from_numpy(action))
                transition, root = env.step_and_maybe_reset(root)
                nxt = transition["next"]
                reward = nxt["reward"].reshape(n).numpy(force=True).astype(np.float64)
                terminated = nxt["terminated"].reshape(n).numpy(force=True)
                done = nxt["done"].reshape(n).numpy(force=True)
                after = index(nxt)
                eps = epsilon()
                then = policy(after, eps)
                entries = state * actions + action
                delta = reward + algo.gamma * q[after, then] * ~terminated - flat[entries]
                traces.visit(entries)
                traces.update(flat, algo.alpha * delta)
                visited[entries] = True
                traces.value *= decay
                if done.any():
                    traces.clear(done)
                    fresh = index(root)
                    then = np.where(done, policy(fresh, eps), then)
                    after = np.where(done, fresh, after)
                    result.episodes += int(done.sum())
                state, action = after, then
                kept.append(nxt.select(*(k for k in STAT_KEYS if k in nxt)))
            batch = torch.stack(kept, dim=1)
            episodes = stats.update(batch.empty().set("next", batch))
            result.frames += n * len(kept)
            result.episode_log.append(episodes)
            metrics = {
                "train/fps": n * len(kept) / (time.perf_counter() - tick),
                "train/episodes": float(result.episodes),
                "train/epsilon": epsilon(),
                "train/q_visited": float(visited.mean()),
                **episode_metrics(episodes, setup.bolt_names, "train/", count_possible=setup.count_possible),
            }
            result.history.append({"frames": result.frames, "episodes": result.episodes, **metrics})
            if tracker:
                tracker.log_metrics(metrics, step=result.frames)
            bar.update(n * len(kept))
            bar.set_postfix(_postfix(metrics), refresh=False)
    finally:
        bar.close()
        env.close()
    result.table = save_table(result, Path(output_dir))
    return result


def save_table(result: SarsaResult, output_dir: Path) -> Path:
    path = output_dir / "q_table.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, q=result.q, keys=np.array(result.index.keys), frames=result.frames)
    return path


def evaluate(
    cfg: TrainConfig, setup: Setup, result: SarsaResult, episodes: int, seed: int
) -> dict[str, float]:
    """``eval/*`` over ``episodes`` episodes of the greedy policy (``eval.greedy=false``: ε_final-greedy)."""
    algo: SarsaConfig = cfg.algo
    env = setup.make_env(seed=seed)
    policy = EpsilonGreedy(result.q, np.random.default_rng(seed))
    eps = 0.0 if cfg.eval.greedy else (algo.epsilon_final if algo.epsilon_final is not None else algo.epsilon)
    stats, parts, ended = EpisodeStats(len(setup.bolts)), [], 0
    root = env.reset()
    try:
        for _ in range(100_000):  # a cap for policies that never end an episode in an env without a limit
            root.set("action", torch.from_numpy(policy(result.index(root), eps)))
            transition, root = env.step_and_maybe_reset(root)
            nxt = transition["next"].select(*(k for k in STAT_KEYS if k in transition["next"]))
            part = stats.update(nxt.unsqueeze(1).empty().set("next", nxt.unsqueeze(1)))
            parts.append(part)
            ended += len(part)
            if ended >= episodes:
                break
    finally:
        env.close()
    done = Episodes.cat(parts, len(setup.bolts))
    done = done[torch.arange(min(episodes, len(done)))]
    metrics = episode_metrics(done, setup.bolt_names, "eval/", count_possible=setup.count_possible)
    metrics["eval/episodes"] = float(len(done))
    return metrics


def run(config: TrainConfig, output_dir: Path, open_run: Any) -> dict[str, float]:
    """``rbp-train algo=sarsa``: the setup, the MLflow run (``open_run(config, setup, None)``), training,
    the evaluation; returns the evaluation's metrics."""
    from rbplatform.train.artifacts import log_bolts, log_config, log_evaluation, log_learning_curve
    from rbplatform.train.config import flatten
    from rbplatform.train.setup import build_setup

    torch.set_num_threads(config.threads)
    setup = build_setup(config)
    probe = setup.make_env(num_envs=1, seed=config.seed)  # a bad state space fails before the run exists
    try:
        index = StateIndex.of(probe.observation_spec, 1, config.algo.in_keys)
        entries = index.num_states * int(probe.action_spec.space.n)
    finally:
        probe.close()
    if entries > config.algo.max_table:
        raise ConfigError(
            f"algo.max_table={config.algo.max_table}: the Q-table would have {entries} entries "
            f"({index.describe()}); coarser features or algo.in_keys=[...]"
        )
    tracker = open_run(config, setup, None)
    with tracker.ending():
        tracker.log_params(flatten(config.as_dict()))
        log_config(tracker, config.as_dict())
        log_bolts(tracker, setup.bolts)
        print(f"rbp-train: MLflow run {tracker.run_id} (new) in {tracker.uri}; Sarsa(λ), {index.describe()}")
        result = train(config, output_dir, setup=setup, tracker=tracker, progress=config.progress)
        log_learning_curve(tracker, result.history, setup.bolt_names, output_dir)
        tracker.log_artifact(result.table, "checkpoints")
        evaluation = {}
        if config.eval.episodes:
            evaluation = evaluate(config, setup, result, config.eval.episodes, config.seed + 1_000_003)
            log_evaluation(tracker, evaluation, result.frames)
            print("rbp-train: evaluation: " + ", ".join(f"{k}={v:.3f}" for k, v in evaluation.items()))
    print(f"rbp-train: done: {result.frames} frames, {result.episodes} episodes; Q-table {result.table}")
    return evaluation


def _postfix(metrics: dict[str, float]) -> dict[str, str]:
    shown = {"fps": f"{metrics['train/fps']:.0f}", "episodes": f"{metrics['train/episodes']:.0f}"}
    if "train/bolt_satisfaction" in metrics:
        shown["bolt"] = f"{metrics['train/bolt_satisfaction']:.2f}"
    return shown
