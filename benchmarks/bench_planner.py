"""The automaton-guided planner beside minigrid's BabyAI bot, on the same seeded levels, in one command.

``.venv/bin/python benchmarks/bench_planner.py [--levels GoTo Pickup ... | all] [--seeds 20] [--first-seed 0]
[--max-nodes 50000] [--strategy progressive] [--json FILE]``

For each level and seed, two fresh copies of the level reset with that seed:

- **bot**: ``minigrid.utils.baby_ai_bot.BabyAIBot`` (it sees only the agent's view and explores), asked for an
  action at every step (``replan``) until the episode ends; solved = minigrid's success (reward > 0);
- **planner**: what ``rbp plan --env LEVEL`` does with no ``--sentence`` (``rbplatform.cli.plan.Planner``):
  the level's mission as a formula (``rbp_babyai.semantics.instr_to_formula``) planned on the full grid,
  executed through gymnasium's own ``step``, checked by the DFA and by minigrid's success signal.

Per level: how many levels the bot solves, on how many of those the planner succeeds (minigrid's signal), the
median steps of both on the levels both solve, and the planner's planning time per episode (every search of
the episode, replans included) against the bot's time per episode. Prints a Markdown table and the machine.
"""

from __future__ import annotations

import argparse
import contextlib
import fnmatch
import io
import json
import os
import platform
import signal
import statistics
import sys
import time
from typing import Any

import gymnasium as gym
import minigrid  # noqa: F401  (registers the BabyAI ids)
from minigrid.utils.baby_ai_bot import BabyAIBot

from rbplatform.cli.plan import Planner
from rbplatform.logic import render
from rbplatform.planning import episode_hook

# the levels of issue 15's target, without the size variants (``--levels all`` takes every one)
LEVELS = [
    "GoToRedBallGrey",
    "GoToRedBall",
    "GoToRedBallNoDists",
    "GoToObj",
    "GoToLocal",
    "GoTo",
    "GoToOpen",
    "GoToObjMaze",
    "GoToObjMazeOpen",
    "GoToImpUnlock",
    "GoToSeq",
    "GoToRedBlueBall",
    "GoToDoor",
    "GoToObjDoor",
    "Open",
    "OpenRedDoor",
    "OpenDoor",
    "OpenDoorColor",
    "OpenDoorLoc",
    "OpenTwoDoors",
    "OpenRedBlueDoors",
    "OpenDoorsOrderN2",
    "OpenDoorsOrderN4",
    "Pickup",
    "PickupLoc",
    "PickupDist",
    "PickupAbove",
    "PutNextLocal",
    "PutNextS7N4",
    "PutNextS6N3Carrying",
    "Synth",
    "SynthLoc",
    "SynthSeq",
    "MiniBossLevel",
    "BossLevel",
]
FAMILIES = ("GoTo", "Pickup", "Open", "PutNext", "Synth", "MiniBossLevel", "BossLevel")


def level_ids(patterns: list[str]) -> list[str]:
    if patterns == ["all"]:
        return [k for k in gym.registry if k.startswith("BabyAI-") and k[7:].startswith(FAMILIES)]
    out = []
    for p in patterns:
        name = p if p.startswith("BabyAI-") else f"BabyAI-{p}"
        name = name if name.endswith(("-v0", "-v1")) or "*" in name else f"{name}-v0"
        out += [k for k in gym.registry if fnmatch.fnmatchcase(k, name)] if "*" in name else [name]
    return out


class _TooLong(Exception):
    pass


def _too_long(signum: int, frame: Any) -> None:
    raise _TooLong


def bot_episode(level_id: str, seed: int, limit_s: int = 10) -> dict[str, Any]:
    """The bot on one level; a bot that has not finished after ``limit_s`` seconds (its ``replan`` can loop
    for ever on a level it cannot solve) has not solved it."""
    with contextlib.redirect_stdout(io.StringIO()):
        env = gym.make(level_id).unwrapped
        env.reset(seed=seed)
    start = time.perf_counter()
    bot, steps, success = BabyAIBot(env), 0, False
    signal.signal(signal.SIGALRM, _too_long)
    signal.alarm(limit_s)
    try:
        while True:
            _, reward, terminated, truncated, _ = env.step(bot.replan())
            steps += 1
            if terminated or truncated:
                success = bool(terminated and reward > 0)
                break
    except Exception as exc:  # the bot's own failures (it says it cannot solve some levels), or too long
        error = f"no answer within {limit_s} s" if isinstance(exc, _TooLong) else repr(exc)
        return {"solved": False, "steps": steps, "ms": (time.perf_counter() - start) * 1e3, "error": error}
    finally:
        signal.alarm(0)
    return {"solved": success, "steps": steps, "ms": (time.perf_counter() - start) * 1e3}


def measure(level_id: str, seeds: range, planner: Planner) -> dict[str, Any]:
    rows = []
    for seed in seeds:
        bot = bot_episode(level_id, seed)
        ours = planner.episode(level_id, seed)
        rows.append({"level": level_id, "seed": seed, "bot": bot, "planner": ours})
    return summarise(level_id, rows)


def summarise(level_id: str, rows: list[dict[str, Any]]) -> dict[str, Any]:
    solved = [r for r in rows if r["bot"]["solved"]]
    ours_on_solved = [r for r in solved if r["planner"]["success"]]
    both = [r for r in ours_on_solved]
    plan_ms = [r["planner"]["plan_ms"] for r in rows]
    return {
        "level": level_id,
        "levels": len(rows),
        "bot_solved": len(solved),
        "planner_success": sum(r["planner"]["success"] for r in rows),
        "planner_on_bot_solved": len(ours_on_solved),
        "satisfied": sum(r["planner"]["satisfied"] for r in rows),
        "unsatisfiable": sum(r["planner"]["status"] == "unsatisfiable" for r in rows),
        "undecided": sum(r["planner"]["status"] in ("unknown", "diverged") for r in rows),
        "bot_steps_median": statistics.median([r["bot"]["steps"] for r in both]) if both else None,
        "planner_steps_median": statistics.median([r["planner"]["length"] for r in both]) if both else None,
        "plan_ms_median": statistics.median(plan_ms),
        "plan_ms_p90": sorted(plan_ms)[int(0.9 * (len(plan_ms) - 1))],
        "plan_ms_max": max(plan_ms),
        "bot_ms_median": statistics.median([r["bot"]["ms"] for r in rows]),
        "failures": [
            {"seed": r["seed"], **{k: r["planner"].get(k) for k in ("status", "explanation")}}
            for r in solved
            if not r["planner"]["success"]
        ],
    }


def table(results: list[dict[str, Any]]) -> str:
    lines = [
        "| level | levels | bot solves | planner succeeds on those | planner succeeds, all | "
        "steps, median: planner / bot | "
        "planning ms per episode: median, p90, max | bot ms per episode, median |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in results:
        pct = 100 * r["planner_on_bot_solved"] / max(r["bot_solved"], 1)
        steps = (
            f"{r['planner_steps_median']:g} / {r['bot_steps_median']:g}"
            if r["bot_steps_median"] is not None
            else "-"
        )
        lines.append(
            f"| {r['level'].removeprefix('BabyAI-').removesuffix('-v0')} | {r['levels']} | "
            f"{r['bot_solved']} | "
            f"{r['planner_on_bot_solved']} ({pct:.1f} %) | {r['planner_success']} | {steps} | "
            f"{r['plan_ms_median']:.1f}, "
            f"{r['plan_ms_p90']:.1f}, {r['plan_ms_max']:.0f} | {r['bot_ms_median']:.1f} |"
        )
    solved = sum(r["bot_solved"] for r in results)
    ours = sum(r["planner_on_bot_solved"] for r in results)
    fewer = sum(
        r["planner_steps_median"] <= r["bot_steps_median"]
        for r in results
        if r["bot_steps_median"] is not None
    )
    lines.append(
        f"\nOverall: the planner succeeds on {ours}/{solved} ({100 * ours / max(solved, 1):.1f} %) of the "
        f"levels the bot solves; its median steps are no more than the bot's on {fewer}/{len(results)} "
        "levels."
    )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--levels", nargs="+", default=LEVELS, help="level names or patterns, or 'all'")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--max-nodes", type=int, default=50_000)
    parser.add_argument("--strategy", default="progressive", choices=("bfs", "astar", "progressive"))
    parser.add_argument("--weight", type=float, default=2.0, help="as rbp plan's --weight")
    parser.add_argument("--json", help="write the per-level summaries here")
    parser.add_argument(
        "--translator", help="plan each mission as this translator reads its text (default: the gold formula)"
    )
    args = parser.parse_args()
    _, hook = episode_hook("babyai")
    options = {"max_nodes": args.max_nodes, "strategy": args.strategy, "weight": args.weight}
    if args.translator:
        from rbp_babyai.vocabulary import VOCABULARY
        from rbplatform import plugins

        translator = plugins.build("translators", args.translator, {})
        options["read_mission"] = lambda text: translator.translate(text, VOCABULARY)
    planner = Planner(hook, [], [], render.plain_words, options)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    results = []
    for level_id in level_ids(list(args.levels)):
        start = time.perf_counter()
        results.append(measure(level_id, seeds, planner))
        r = results[-1]
        print(
            f"{level_id}: bot {r['bot_solved']}/{r['levels']}, "
            f"planner {r['planner_on_bot_solved']} of those, "
            f"plan ms median {r['plan_ms_median']:.1f} ({time.perf_counter() - start:.0f} s)",
            file=sys.stderr,
            flush=True,
        )
    print(table(results))
    load = os.getloadavg()
    print(
        f"\nMachine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average "
        f"{load[0]:.1f} at the end; seeds {seeds.start}..{seeds.stop - 1}, --max-nodes {args.max_nodes}, "
        f"--strategy {args.strategy}, --weight {args.weight:g}; missions "
        + (f"as the {args.translator} translator reads them." if args.translator else "as gold formulas.")
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
