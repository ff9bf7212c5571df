"""Frames per second of rbp-games' batched envs with a bolt against the PyPI originals in a Python loop.

One command: ``.venv/bin/python benchmarks/bench_games.py [--sizes 16 256] [--rounds 5] [--steps 200]``.
For Breakout 3×3 (the papers' bolt: columns left to right) and Sapientino (the strict 7-colour bolt), at
each batch size, alternating round by round so that load from other processes hits both alike:

- ``rbp-games``: ``rbplatform.transform.make_env`` — the batched numpy env, one fluent extractor per
  sub-environment reading its row view, and the ``BoltTransform`` — stepped with ``step_and_maybe_reset``
  and uniformly random actions;
- ``original``: that many gym-breakout-pygame 0.2.0 / gym-sapientino 0.2.0 envs (Breakout through the
  gym package's own skipping wrapper, as ours skips ticks) stepped in a Python loop, each step followed by
  the same fluents read from the original's state and a step of the same DFA (its transition table, in
  Python), reset when done.

Prints the medians and their ratio as a Markdown table and writes ``benchmarks/results/bench_games.json``
with the machine. Needs the originals (``plugins/rbp-games/tests/originals.txt``, installed by make setup).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import numpy as np
import torch

from rbplatform.bolts import Bolt
from rbplatform.logic import compile_dfa, pack_valuations
from rbplatform.transform import make_env

SAPIENTINO = (
    "<(!bip)*; "
    + "; (!bip)*; ".join(f"{c} & bip" for c in ("red", "green", "blue", "pink", "brown", "gray", "purple"))
    + ">true"
)
BREAKOUT = (
    "<(!col_0&!col_1&!col_2)*;(col_0&!col_1&!col_2);(col_0&!col_1&!col_2)*;(col_0&col_1&!col_2);"
    "(col_0&col_1&!col_2)*;(col_0&col_1&col_2)>true"
)
CASES = {
    "breakout-3x3": ("breakout", "breakout", BREAKOUT, 3),
    "sapientino": ("sapientino", "sapientino", SAPIENTINO, 6),
}


def ours(env_id: str, n: int, steps: int, seed: int) -> float:
    plugin, fluents, formula, actions = CASES[env_id]
    env = make_env(plugin, env_id, Bolt([(formula, 1.0)], fluents=fluents), num_envs=n, seed=seed)
    generator = torch.Generator().manual_seed(seed)
    root = env.reset()
    for t in range(steps + 10):  # 10 warm-up steps
        if t == 10:
            start = time.perf_counter()
        root.set("action", torch.randint(0, actions, (n,), generator=generator))
        _, root = env.step_and_maybe_reset(root)
    return n * steps / (time.perf_counter() - start)


def _original_breakout():
    aliased = not hasattr(np, "int")
    if aliased:
        np.int = int  # the original's annotations name np.int (removed in numpy 1.24)
    try:
        from gym_breakout_pygame.breakout_env import BreakoutConfiguration
        from gym_breakout_pygame.wrappers.normal_space import BreakoutNMultiDiscrete
    finally:
        if aliased:
            del np.int
    return lambda: BreakoutNMultiDiscrete(BreakoutConfiguration())


def original(env_id: str, n: int, steps: int, seed: int) -> float:
    _, _, formula, actions = CASES[env_id]
    dfa = compile_dfa(formula)
    table = dfa.transitions
    if env_id == "sapientino":
        from gym_sapientino import SapientinoDictSpace

        envs = [SapientinoDictSpace() for _ in range(n)]
        colour_names = ("blank", "red", "green", "blue", "pink", "brown", "gray", "purple")

        def fluents(env) -> dict[str, bool]:
            (obs,) = env.state.to_dict()
            return {
                "bip": bool(obs["beep"]),
                **{c: colour_names[obs["color"]] == c for c in colour_names[1:]},
            }

        def act(env, a):
            done = env.step([a])[2]
            return done or env_steps[id(env)] >= 100
    else:
        make = _original_breakout()
        envs = [make() for _ in range(n)]

        def fluents(env) -> dict[str, bool]:
            grid = env.state.brick_grid.bricksgrid
            return {f"col_{i}": not grid[i].any() for i in range(grid.shape[0])}

        def act(env, a):
            return env.step(a)[2]

    env_steps = {id(e): 0 for e in envs}
    for env in envs:
        env.reset()
    states = [dfa.initial] * n
    rng = np.random.default_rng(seed)
    atoms = dfa.atoms
    for t in range(steps + 10):
        if t == 10:
            start = time.perf_counter()
        for i, (env, a) in enumerate(zip(envs, rng.integers(0, actions, size=n).tolist(), strict=True)):
            env_steps[id(env)] += 1
            done = act(env, a)
            true = fluents(env)
            valuation = int(pack_valuations(torch.tensor([true.get(a, False) for a in atoms])))
            states[i] = table[states[i]][valuation]
            if done:
                env.reset()
                env_steps[id(env)] = 0
                states[i] = dfa.initial
    return n * steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[16, 256])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "bench_games.json")
    args = parser.parse_args()
    torch.set_num_threads(1)
    rates: dict[tuple[str, int, str], list[float]] = {}
    for r in range(args.rounds):
        for env_id in CASES:
            for n in args.sizes:
                steps = max(20, args.steps * 16 // n)  # about the same number of frames per measurement
                for name, run in (("rbp-games", ours), ("original", original)):
                    rates.setdefault((env_id, n, name), []).append(run(env_id, n, steps, seed=r))
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr)
    rows = []
    print("| env | sub-envs | rbp-games frames/s | original frames/s | ratio |")
    print("|---|---:|---:|---:|---:|")
    for env_id in CASES:
        for n in args.sizes:
            mine = statistics.median(rates[(env_id, n, "rbp-games")])
            theirs = statistics.median(rates[(env_id, n, "original")])
            rounds = {k[2]: v for k, v in rates.items() if k[:2] == (env_id, n)}
            rows.append(
                {"env": env_id, "num_envs": n, "rbp_games_fps": mine, "original_fps": theirs,
                 "ratio": mine / theirs, "rounds": rounds}
            )  # fmt: skip
            print(f"| {env_id} | {n} | {mine:,.0f} | {theirs:,.0f} | {mine / theirs:.1f}× |")
    machine = {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": torch.__version__,
        "torch_threads": 1,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"machine": machine, "rounds": args.rounds, "results": rows}, indent=2))
    print(f"written {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
