"""Collection speed of the batched BabyAI env against raw gymnasium stepping of the same levels.

One command: ``.venv/bin/python benchmarks/bench_env.py [--levels ...] [--num-envs 16] [--repeats 5]``.
For each level it measures, interleaved round by round so that load from other processes hits every
configuration alike, the frames per second of

- ``gymnasium``: ``gym.make(level)`` × N stepped in a Python loop with random actions, reset when done
  (the reference: raw gymnasium, standard wrappers, no tensors);
- ``rbp``: ``rbp_babyai.env.make(level, num_envs=N)`` collected by torchrl's ``Collector``, random policy;
- ``rbp+bolt``: the same with the BabyAI fluent extractor and ``rbplatform.transform.BoltTransform``
  (one bolt, the worked example of docs/fluents.md: "go to a box and immediately open it");
- ``serial``: torchrl's ``SerialEnv`` over ``GymEnv``-wrapped levels (mission dropped, which GymEnv cannot
  convert) collected the same way;

and prints the medians and their ratios to ``gymnasium``, as a Markdown table.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import platform
import statistics
import time
import warnings

import gymnasium as gym
import minigrid  # noqa: F401
import numpy as np
import torch
from torchrl.collectors import Collector

BOLT_FORMULA = "F (at_box & X opened_box)"


def raw_gymnasium(level: str, n: int, steps: int, seed: int) -> float:
    envs = [gym.make(level) for _ in range(n)]
    for i, env in enumerate(envs):
        env.reset(seed=seed + i)
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    for _ in range(steps):
        for env, action in zip(envs, rng.integers(0, 7, size=n).tolist(), strict=True):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
    return n * steps / (time.perf_counter() - start)


def collected(env, n: int, steps: int) -> float:
    collector = Collector(env, None, frames_per_batch=n * steps, total_frames=2 * n * steps)
    batches = iter(collector)
    next(batches)  # warm-up batch (first resets, lazy tables)
    start = time.perf_counter()
    next(batches)
    rate = n * steps / (time.perf_counter() - start)
    collector.shutdown()
    return rate


def rbp(level: str, n: int, steps: int, seed: int) -> float:
    from rbp_babyai.env import make

    return collected(make(level, num_envs=n, seed=seed), n, steps)


def rbp_bolt(level: str, n: int, steps: int, seed: int) -> float:
    from rbplatform.bolts import Bolt
    from rbplatform.transform import make_env

    bolt = Bolt([(BOLT_FORMULA, 1.0)], fluents="babyai", mode="terminal")
    return collected(make_env("babyai", level, bolt, num_envs=n, seed=seed), n, steps)


def serial(level: str, n: int, steps: int, seed: int) -> float:
    from gymnasium.wrappers import FilterObservation
    from torchrl.envs import GymWrapper, SerialEnv

    def one():
        return GymWrapper(FilterObservation(gym.make(level), ["image", "direction"]))

    env = SerialEnv(n, one)
    env.set_seed(seed)
    return collected(env, n, steps)


CONFIGS = {"gymnasium": raw_gymnasium, "rbp": rbp, "rbp+bolt": rbp_bolt, "serial": serial}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--levels", nargs="+", default=["BabyAI-GoToRedBall-v0", "BabyAI-BossLevel-v0"])
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--steps", type=int, default=100, help="batched steps per measurement")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    warnings.filterwarnings("ignore")
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, python "
        f"{platform.python_version()}, torch {torch.__version__}; N={args.num_envs}, "
        f"{args.steps} steps x {args.repeats} rounds\n"
    )
    print("| level | config | frames/s (median) | ratio to gymnasium |")
    print("|---|---|---|---|")
    for level in args.levels:
        rates: dict[str, list[float]] = {name: [] for name in CONFIGS}
        for r in range(args.repeats):
            for name, fn in CONFIGS.items():
                with contextlib.redirect_stdout(io.StringIO()):  # minigrid's rejection-sampling prints
                    rates[name].append(fn(level, args.num_envs, args.steps, seed=100 * r))
        ref = statistics.median(rates["gymnasium"])
        for name, values in rates.items():
            med = statistics.median(values)
            print(f"| {level} | {name} | {med:,.0f} | {med / ref:.2f} |", flush=True)


if __name__ == "__main__":
    main()
