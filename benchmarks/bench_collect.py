"""Collection frames/s: the single-process collector against worker processes and distributed collectors.

    .venv/bin/python benchmarks/bench_collect.py                       # BabyAI-GoToRedBall, 16 envs
    .venv/bin/python benchmarks/bench_collect.py --modes local distributed:1 distributed:2 --rounds 3

Each mode builds rbp-train's collector (``rbplatform.train.ppo.make_collector``) for the same config —
``local`` (one process), ``process:N`` (``algo.collector_workers=N``, torchrl's MultiSyncCollector),
``distributed:N`` (``algo.collector=distributed``) or ``ray:N`` (``algo.collector=ray``, a Ray instance of
N CPUs started for the benchmark on loopback) — collects one warm-up batch, then ``--batches`` batches,
sending the policy's weights to the workers after each as training does. Collection only: no learning.
Modes alternate within each round; the medians of the rounds are printed and written to
benchmarks/results/bench_collect.json with the start-up times (building the collector and its first
batch).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import torch

torch.set_num_threads(1)
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # a single machine: Ray on loopback


def _config(mode: str, env_id: str, num_envs: int, agent: str, frames_per_batch: int):
    from rbplatform.train import configs
    from rbplatform.train.config import resolve

    kind, _, n = mode.partition(":")
    workers = int(n or 1)
    collector = {"local": "local", "process": "local"}.get(kind, kind)
    return resolve(
        configs.compose(
            [
                f"env.id={env_id}",
                f"env.num_envs={num_envs}",
                f"agent={agent}",
                f"algo.frames_per_batch={frames_per_batch}",
                f"algo.collector={collector}",
                f"algo.collector_workers={workers}",
                "progress=false",
            ]
        )
    )


def measure(mode: str, args: argparse.Namespace) -> tuple[float, float]:
    """(frames/s over ``args.batches`` batches after a warm-up one, start-up seconds) for ``mode``."""
    from rbplatform.train.ppo import make_collector
    from rbplatform.train.setup import build_setup, build_trainee

    cfg = _config(mode, args.env, args.num_envs, args.agent, args.frames_per_batch)
    setup = build_setup(cfg)
    agent = build_trainee(cfg, setup)
    start = time.perf_counter()
    collector = make_collector(cfg, setup, agent, args.frames_per_batch * (args.batches + 1), seed=0)
    try:
        batches = iter(collector)
        next(batches)
        ready = time.perf_counter()
        frames = 0
        for batch in batches:
            frames += batch.numel()
            collector.update_policy_weights_()
        end = time.perf_counter()
    finally:
        collector.shutdown()
    return frames / (end - ready), ready - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    modes = ["local", "process:2", "distributed:1", "distributed:2"]
    parser.add_argument("--modes", nargs="+", default=modes)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--batches", type=int, default=4)
    parser.add_argument("--env", default="BabyAI-GoToRedBall-v0")
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--agent", default="babyai")
    parser.add_argument("--frames-per-batch", type=int, default=2048)
    parser.add_argument("--out", default=str(Path(__file__).with_name("results") / "bench_collect.json"))
    args = parser.parse_args()
    fps: dict[str, list[float]] = {m: [] for m in args.modes}
    startup: dict[str, list[float]] = {m: [] for m in args.modes}
    began = time.perf_counter()
    for r in range(args.rounds):
        for mode in args.modes:
            f, s = measure(mode, args)
            fps[mode].append(f)
            startup[mode].append(s)
            print(f"round {r + 1} {mode:>14}: {f:8.0f} frames/s  (start-up {s:5.1f} s)", flush=True)
    reference = statistics.median(fps[args.modes[0]])
    results = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "config": {k: v for k, v in vars(args).items() if k not in ("modes", "out")},
        "seconds": round(time.perf_counter() - began, 1),
        "modes": {
            m: {
                "fps_median": round(statistics.median(fps[m])),
                "fps_rounds": [round(x) for x in fps[m]],
                "vs_first": round(statistics.median(fps[m]) / reference, 2),
                "startup_s_median": round(statistics.median(startup[m]), 1),
            }
            for m in args.modes
        },
    }
    print(json.dumps(results, indent=2))
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
