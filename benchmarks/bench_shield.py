"""What a shield costs: frames per second of a bolted BabyAI env with and without ``bolt.shield``.

One command: ``.venv/bin/python benchmarks/bench_shield.py [--level BabyAI-GoToLocal-v0] [--num-envs 16]
[--steps 300] [--rounds 5]``. Each round steps the bolted env (``rbplatform.transform.make_env``, the bolt
"never face a ball", ``G !at_ball``) with uniformly random actions, once without and once with the shield
(``successor_fluents``: seven look-ahead extractor steps per sub-environment and step, then the automata
stepped for every action), alternating so that load from other processes hits both alike. Prints the
medians, their ratio and the machine as Markdown.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import torch

from rbplatform.bolts import Bolt
from rbplatform.transform import make_env


def frames_per_second(level: str, num_envs: int, steps: int, shield: bool) -> float:
    bolt = Bolt([("G !at_ball", 0.0)], fluents="babyai", violation=-1.0, name="no_ball")
    env = make_env("babyai", level, bolt, num_envs=num_envs, seed=0, count_possible=True, shield=shield)
    td = env.reset()
    generator = torch.Generator().manual_seed(0)
    start = time.perf_counter()
    for _ in range(steps):
        td["action"] = torch.randint(0, 7, (num_envs,), generator=generator)
        _, td = env.step_and_maybe_reset(td)
    return steps * num_envs / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--level", default="BabyAI-GoToLocal-v0")
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    runs: dict[bool, list[float]] = {False: [], True: []}
    for r in range(args.rounds):
        for shield in (False, True) if r % 2 == 0 else (True, False):
            runs[shield].append(frames_per_second(args.level, args.num_envs, args.steps, shield))
    plain, shielded = statistics.median(runs[False]), statistics.median(runs[True])
    print(
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}"
    )
    print(f"{args.level}, {args.num_envs} sub-environments, {args.steps} steps x {args.rounds} rounds\n")
    print("| | frames/s (median) | per round |\n|---|---:|---|")
    for name, shield in (("bolt", False), ("bolt + shield", True)):
        rounds = " ".join(f"{v:.0f}" for v in runs[shield])
        print(f"| {name} | {statistics.median(runs[shield]):.0f} | {rounds} |")
    print(f"\nshielded / plain: {shielded / plain:.2f}x")


if __name__ == "__main__":
    main()
