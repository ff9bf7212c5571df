"""End-to-end PPO on BabyAI: rbplatform (torchrl) against torch-ac, and sample efficiency to 99% success.

    .venv/bin/python benchmarks/bench_ppo.py fps                  # frames/s, ours vs torch-ac, same run
    .venv/bin/python benchmarks/bench_ppo.py sample --seeds 0 1 2 --override agent.options.memory=128

``fps``: both train BabyAI-GoToRedBall-v0 with the same PPO budget per update — 16 environments × 128
steps = 2,048 frames, 4 epochs of 256-frame minibatches — for ``--updates`` updates after one warm-up
update, alternating rounds; torch-ac with its ParallelEnv of 16 processes (its default, as its users run
it) and the MiniGrid CNN of rl-starter-files (re-implemented here: conv 16-32-64 with 2×2 kernels, 64-unit
tanh heads, no memory, no text). Ours (``--ours``, each an agent plugin, ``:N`` for N env worker processes
of the batched BabyAI env): ``minigrid``, the same CNN (``rbplatform.agents.minigrid``), so both run the
same network and the same PPO work; ``babyai``, our default BabyAI FiLM agent, which also reads the
instruction (≈ 10× the CNN's multiply-adds per frame).

``sample``: ours on BabyAI-GoToRedBallGrey-v0 until the success rate over the last 1,000 episodes reaches
99% (and 95%), per seed; prints the episode counts and their median.

torch-ac is a benchmark-only dependency: ``.venv/bin/pip install -c constraints.txt torch-ac``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections import deque
from pathlib import Path

import torch

torch.set_num_threads(1)


def compose(overrides: list[str]):
    """The checked config ``rbp-train`` composes for ``overrides`` (a ``TrainConfig``)."""
    from rbplatform.train import configs
    from rbplatform.train.config import resolve

    return resolve(configs.compose(overrides))


# -- ours ---------------------------------------------------------------------------------------------
def ours_fps(env_id: str, updates: int, seed: int, agent: str, workers: int = 1) -> float:
    from rbplatform.train.ppo import train

    cfg = compose(
        [
            f"agent={agent}",
            f"++env.options.workers={workers}",
            f"env.id={env_id}",
            f"seed={seed}",
            f"algo.total_frames={2048 * (updates + 1)}",
            "progress=false",
            "checkpoint.every=1000000",
        ]
    )
    marks: list[float] = []
    out = Path(os.environ.get("TMPDIR", "/tmp")) / f"bench_ppo_{os.getpid()}"
    train(cfg, out, on_batch=lambda *_: marks.append(time.perf_counter()), progress=False)
    return 2048 * (len(marks) - 1) / (marks[-1] - marks[0])


# -- torch-ac -----------------------------------------------------------------------------------------
def torch_ac_algo(env_id: str, seed: int):
    """torch-ac's PPO with its defaults (as rl-starter-files runs it) on 16 processes, the MiniGrid CNN."""
    import gymnasium as gym
    import minigrid  # noqa: F401
    import torch_ac
    from torch import nn
    from torch.distributions import Categorical

    class MiniGridCNN(nn.Module, torch_ac.ACModel):
        def __init__(self, n_actions: int):
            super().__init__()
            self.image_conv = nn.Sequential(
                nn.Conv2d(3, 16, 2),
                nn.ReLU(),
                nn.MaxPool2d(2),
                nn.Conv2d(16, 32, 2),
                nn.ReLU(),
                nn.Conv2d(32, 64, 2),
                nn.ReLU(),
            )
            self.actor = nn.Sequential(nn.Linear(64, 64), nn.Tanh(), nn.Linear(64, n_actions))
            self.critic = nn.Sequential(nn.Linear(64, 64), nn.Tanh(), nn.Linear(64, 1))

        def forward(self, obs):
            x = self.image_conv(obs.image.permute(0, 3, 1, 2)).flatten(1)
            return Categorical(logits=self.actor(x)), self.critic(x).squeeze(1)

    def preprocess(obss, device=None):
        import numpy as np

        images = torch.tensor(np.array([o["image"] for o in obss]), dtype=torch.float)
        return torch_ac.DictList({"image": images})

    torch.manual_seed(seed)
    envs = []
    for i in range(16):
        env = gym.make(env_id)
        env.reset(seed=seed + 10_000 * i)
        envs.append(env)
    model = MiniGridCNN(envs[0].action_space.n)
    return torch_ac.PPOAlgo(
        envs,
        model,
        torch.device("cpu"),
        128,
        0.99,
        0.001,
        0.95,
        0.01,
        0.5,
        0.5,
        1,
        1e-8,
        0.2,
        4,
        256,
        preprocess,
    )


def _close_torch_ac(algo) -> None:
    for local in algo.env.locals:  # its workers are daemons; close the pipes so they exit now
        local.close()


def torch_ac_fps(env_id: str, updates: int, seed: int) -> float:
    algo = torch_ac_algo(env_id, seed)
    marks = []
    for _ in range(updates + 1):
        exps, _ = algo.collect_experiences()
        algo.update_parameters(exps)
        marks.append(time.perf_counter())
    _close_torch_ac(algo)
    return 2048 * (len(marks) - 1) / (marks[-1] - marks[0])


def _worker(side: str, env_id: str, updates: int, seed: int) -> float:
    """One measurement in a fresh process (torch-ac fixes multiprocessing's start method at import)."""
    out = subprocess.run(
        [sys.executable, __file__, "worker", side, env_id, str(updates), str(seed)],
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode:
        raise RuntimeError(f"{side} worker failed:\n{out.stderr[-3000:]}")
    return float(out.stdout.strip().splitlines()[-1])


def run_fps(args) -> None:
    sides = ["torch-ac", *args.ours]
    results: dict[str, list[float]] = {side: [] for side in sides}
    for r in range(args.rounds):
        for side in sides:
            results[side].append(_worker(side, args.env, args.updates, r))
        print(f"round {r}: " + ", ".join(f"{k} {v[-1]:.0f}" for k, v in results.items()), flush=True)
    med = {k: statistics.median(v) for k, v in results.items()}
    ratios = {k: v / med["torch-ac"] for k, v in med.items()}
    print(
        json.dumps(
            {"env": args.env, "rounds": results, "median": med, "ratio_to_torch_ac": ratios},
            indent=2,
        )
    )


# -- sample efficiency --------------------------------------------------------------------------------
class RollingSuccess:
    """Episodes until the success rate over the last 1,000 episodes first reaches 95% and 99%."""

    def __init__(self, label: str):
        self.label = label
        self.window: deque[bool] = deque(maxlen=1000)
        self.seen = {"episodes": 0, "frames": 0, "to_95": None, "to_99": None, "frames_to_99": None}

    def add(self, successes: list[bool], frames: int) -> bool:
        """Record one batch; True once 99% is reached."""
        seen, window = self.seen, self.window
        for s in successes:
            window.append(bool(s))
            seen["episodes"] += 1
            rate = sum(window) / len(window)
            if len(window) == 1000 and seen["to_95"] is None and rate >= 0.95:
                seen["to_95"] = seen["episodes"]
            if len(window) == 1000 and seen["to_99"] is None and rate >= 0.99:
                seen["to_99"] = seen["episodes"]
        seen["frames"] += frames
        if seen["frames"] % (frames * 10) == 0:
            print(
                f"  {self.label}: {seen['frames']} frames, {seen['episodes']} episodes, rolling success "
                f"{self.rate:.3f}",
                file=sys.stderr,
                flush=True,
            )
        if seen["to_99"] and seen["frames_to_99"] is None:
            seen["frames_to_99"] = seen["frames"]
        return seen["to_99"] is not None

    @property
    def rate(self) -> float:
        return sum(self.window) / max(len(self.window), 1)


def torch_ac_episodes_to(env_id: str, seed: int, max_frames: int) -> dict:
    algo = torch_ac_algo(env_id, seed)
    track = RollingSuccess(f"torch-ac seed {seed}")
    start = time.perf_counter()
    while track.seen["frames"] < max_frames:
        exps, logs = algo.collect_experiences()
        algo.update_parameters(exps)
        if track.add([r > 0 for r in logs["return_per_episode"]], logs["num_frames"]):
            break
    _close_torch_ac(algo)
    return {**track.seen, "seconds": round(time.perf_counter() - start), "final_rolling_success": track.rate}


def episodes_to(env_id: str, seed: int, max_frames: int, extra: list[str]) -> dict:
    from rbplatform.train.ppo import train

    cfg = compose(
        [
            f"env.id={env_id}",
            f"seed={seed}",
            f"algo.total_frames={max_frames}",
            "progress=false",
            "checkpoint.every=1000000",
            *extra,
        ]
    )
    fpb = cfg.algo.frames_per_batch
    track = RollingSuccess(f"seed {seed}")
    start = time.perf_counter()
    out = Path(os.environ.get("TMPDIR", "/tmp")) / f"bench_ppo_se_{os.getpid()}_{seed}"
    train(cfg, out, on_batch=lambda episodes, _: track.add(episodes.success.tolist(), fpb), progress=False)
    return {**track.seen, "seconds": round(time.perf_counter() - start), "final_rolling_success": track.rate}


def run_sample(args) -> None:
    rows = []
    for seed in args.seeds:
        if args.torch_ac:
            row = {"seed": seed, "ref": "torch-ac", **torch_ac_episodes_to(args.env, seed, args.max_frames)}
        else:
            row = {"seed": seed, **episodes_to(args.env, seed, args.max_frames, args.override)}
        rows.append(row)
        print(json.dumps(row), flush=True)
    reached = [r["to_99"] for r in rows if r["to_99"] is not None]
    median = statistics.median(reached) if len(reached) == len(rows) else None
    print(json.dumps({"env": args.env, "median_episodes_to_99": median, "runs": rows}, indent=2))


def main() -> int:
    if sys.argv[1:2] == ["worker"]:
        side, env_id, updates, seed = sys.argv[2:6]
        if side == "torch-ac":
            print(torch_ac_fps(env_id, int(updates), int(seed)))
        else:  # "<agent>" or "<agent>:<collector workers>"
            agent, _, workers = side.partition(":")
            print(ours_fps(env_id, int(updates), int(seed), agent, int(workers or 1)))
        return 0
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="mode", required=True)
    f = sub.add_parser("fps")
    f.add_argument("--env", default="BabyAI-GoToRedBall-v0")
    f.add_argument("--updates", type=int, default=5)
    f.add_argument("--rounds", type=int, default=3)
    f.add_argument(
        "--ours",
        nargs="+",
        default=["minigrid", "babyai"],
        help="our configurations: an agent plugin, optionally ':N' collector worker processes",
    )
    s = sub.add_parser("sample")
    s.add_argument("--env", default="BabyAI-GoToRedBallGrey-v0")
    s.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    s.add_argument("--max-frames", type=int, default=1_000_000)
    s.add_argument("--override", nargs="*", default=[], help="extra Hydra overrides for our runs")
    s.add_argument("--torch-ac", action="store_true", help="measure torch-ac (its defaults) instead of ours")
    args = parser.parse_args()
    run_fps(args) if args.mode == "fps" else run_sample(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
