"""Episodes to the maximum on the papers' anchors: Sarsa(λ) and PPO on the same episode axis.

    python plugins/rbp-games/experiments/anchors.py --algo sarsa --seeds 0 1 2 --episodes 2000 \
        experiment=breakout_columns bolt.reward_mode=progress bolt.reward=10

Runs ``rbp-train``'s training loop in-process (no MLflow) for each seed with the given overrides and prints,
per seed, the first episode at which the moving average (``--window`` episodes, 100 as in the papers) of bolt
satisfaction reaches ``--threshold`` (the papers' "reaches the maximum"; never: ``-``), the final moving
average, episodes, frames and seconds; then the median over seeds. ``--json`` appends one line per run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from rbplatform.train.config import resolve
from rbplatform.train.configs import compose
from rbplatform.train.setup import build_setup, build_trainee


def first_reaching(satisfied: np.ndarray, window: int, threshold: float) -> int | None:
    if len(satisfied) < window:
        return None
    average = np.convolve(satisfied.astype(float), np.ones(window) / window, mode="valid")
    hits = np.flatnonzero(average >= threshold)
    return int(hits[0]) + window if hits.size else None


def one_run(
    algo: str, overrides: list[str], seed: int, episodes: int, out: str, seconds: float
) -> tuple[np.ndarray, int]:
    """Each finished episode's bolt satisfaction, in order; the frames it took (PPO: stopped after
    ``seconds`` of wall-clock time too)."""
    if algo == "sarsa":
        from rbplatform.train import sarsa

        cfg = resolve(compose(["algo=sarsa", *overrides, f"seed={seed}", f"algo.total_episodes={episodes}"]))
        result = sarsa.train(cfg, out, setup=build_setup(cfg), progress=False)
        return np.concatenate([e.bolt_satisfied[:, 0].numpy() for e in result.episode_log]), result.frames
    from rbplatform.train.ppo import train

    cfg = resolve(compose([*overrides, f"seed={seed}", "eval.episodes=0"]))
    setup = build_setup(cfg)
    parts: list[np.ndarray] = []
    deadline = time.perf_counter() + seconds

    def on_batch(ended, _metrics) -> bool:
        parts.append(ended.bolt_satisfied[:, 0].numpy())
        return sum(map(len, parts)) >= episodes or time.perf_counter() > deadline

    result = train(cfg, out, setup=setup, agent=build_trainee(cfg, setup), on_batch=on_batch, progress=False)
    return np.concatenate(parts), result.frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--algo", choices=("sarsa", "ppo"), default="sarsa")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--window", type=int, default=100)
    parser.add_argument("--threshold", type=float, default=0.9)
    parser.add_argument("--out", default="outputs/anchors")
    parser.add_argument("--json", default=None)
    parser.add_argument("--max-seconds", type=float, default=float("inf"), help="PPO: wall-clock cap a run")
    parser.add_argument("overrides", nargs="*")
    args = parser.parse_args()
    reached = []
    for seed in args.seeds:
        start = time.perf_counter()
        satisfied, frames = one_run(
            args.algo, args.overrides, seed, args.episodes, f"{args.out}/{seed}", args.max_seconds
        )
        seconds = time.perf_counter() - start
        at = first_reaching(satisfied, args.window, args.threshold)
        final = float(satisfied[-args.window :].mean())
        reached.append(at)
        print(f"seed {seed}: reached at {at if at else '-'}; final average {final:.2f}; "
              f"{len(satisfied)} episodes, {frames} frames, {seconds:.0f} s", flush=True)  # fmt: skip
        if args.json:
            with open(args.json, "a") as f:
                record = {"algo": args.algo, "overrides": args.overrides, "seed": seed, "reached": at,
                          "final": final, "episodes": len(satisfied), "frames": frames,
                          "seconds": seconds}  # fmt: skip
                f.write(json.dumps(record) + "\n")
    known = [r for r in reached if r is not None]
    median = statistics.median(r if r is not None else float("inf") for r in reached)
    print(f"median episodes to {args.threshold}: {median} ({len(known)}/{len(reached)} seeds reached it)")


if __name__ == "__main__":
    main()
