"""Does counterfactual automaton experience make PPO learn a bolt in fewer frames? Paired corridor runs.

One command: ``.venv/bin/python benchmarks/bench_counterfactual.py [--seeds 0 1 2 3 4] [--coeffs 0 0.5]
[--frames 12288]``. Each seed trains the mlp agent on the template plugin's corridor (``corridor-8``) with a
two-part bolt — step back from blue to green, and later from yellow to blue
(``F(at_blue & X at_green) & F(at_yellow & X at_blue)``, paid on acceptance) — once per
``algo.counterfactual_coeff`` (0 = plain PPO), the runs of one seed alternating, and reports per run the
frames until a batch's bolt satisfaction first reaches 0.9 and the last batch's satisfaction; then the
medians. Learning curves only, no MLflow. Writes ``benchmarks/results/bench_counterfactual.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
from pathlib import Path

import torch

from rbplatform.train.config import resolve
from rbplatform.train.configs import compose
from rbplatform.train.ppo import train
from rbplatform.train.setup import build_setup, build_trainee

FORMULA = "F(at_blue & X at_green) & F(at_yellow & X at_blue)"
OVERRIDES = [
    "env=corridor",
    "agent=mlp",
    "fluents=corridor",
    "bolt.reward_mode=on_accept",
    "algo.frames_per_batch=512",
    "algo.minibatch_size=128",
    "progress=false",
    "update_threads=1",
]
RESULTS = Path(__file__).resolve().parent / "results" / "bench_counterfactual.json"


def one_run(seed: int, coeff: float, args: argparse.Namespace) -> dict:
    overrides = [
        *OVERRIDES,
        f'bolt.specs=[{{name: two, formula: "{args.formula}"}}]',
        f"env.id={args.env}",
        f"+env.options.max_steps={args.max_steps}",
        f"seed={seed}",
        f"algo.total_frames={args.frames}",
        f"algo.counterfactual_coeff={coeff}",
    ]
    cfg = resolve(compose(overrides))
    setup = build_setup(cfg)
    agent = build_trainee(cfg, setup)
    with tempfile.TemporaryDirectory() as tmp:
        result = train(cfg, tmp, setup=setup, agent=agent, progress=False)
    curve = [(h["frames"], h.get("train/bolt_two_satisfaction", float("nan"))) for h in result.history]
    reached = next((f for f, s in curve if s >= 0.9), None)
    return {"seed": seed, "coeff": coeff, "frames_to_0.9": reached, "final": curve[-1][1], "curve": curve}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--coeffs", type=float, nargs="+", default=[0.0, 0.5])
    parser.add_argument("--frames", type=int, default=12288)
    parser.add_argument("--env", default="corridor-8", help="the corridor: corridor-N, N cells")
    parser.add_argument("--max-steps", type=int, default=32)
    parser.add_argument("--formula", default=FORMULA)
    args = parser.parse_args()
    torch.set_num_threads(1)
    runs = []
    for i, seed in enumerate(args.seeds):
        order = args.coeffs if i % 2 == 0 else list(reversed(args.coeffs))
        for coeff in order:
            runs.append(one_run(seed, coeff, args))
            r = runs[-1]
            print(
                f"seed {seed} coeff {coeff}: frames to 0.9 {r['frames_to_0.9']}, final {r['final']:.2f}",
                flush=True,
            )
    where = platform.processor() or platform.machine()
    print(f"\n{where}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    print("\n| counterfactual_coeff | runs reaching 0.9 | frames to 0.9 (median of those) | final (median) |")
    print("|---:|---:|---:|---:|")
    for coeff in args.coeffs:
        mine = [r for r in runs if r["coeff"] == coeff]
        reached = [r["frames_to_0.9"] for r in mine if r["frames_to_0.9"] is not None]
        median = f"{statistics.median(reached):.0f}" if reached else "-"
        final = statistics.median(r["final"] for r in mine)
        print(f"| {coeff:g} | {len(reached)} of {len(mine)} | {median} | {final:.2f} |")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    machine = {"processor": platform.processor(), "cores": os.cpu_count(), "load": os.getloadavg()}
    RESULTS.write_text(json.dumps({"machine": machine, "args": vars(args), "runs": runs}, indent=1) + "\n")


if __name__ == "__main__":
    main()
