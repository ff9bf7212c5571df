"""A BabyAI level as a world model for :func:`rbplatform.planning.plan`; plans executed on real levels.

:class:`LevelModel` simulates a minigrid level with full state (not the agent's 7×7 view): it applies an
action as minigrid's step would (:mod:`rbp_babyai.lookahead`), reads the BabyAI fluents of any atoms after it
(:class:`~rbp_babyai.fluents.BabyAIFluents`), and saves and restores the level — agent pose, carried object,
every object's cell and door state, the grid's cells, the extractor's memory — so that a breadth-first search
can branch. The ``done`` action (a no-op) is not offered.

``python -m rbp_babyai.planner`` plans a bolt (a formula, or English with ``--translator``) on many seeded
levels, together with the level's own mission when ``--with-mission`` (the mission ends the episode, so the
bolt must hold when it succeeds), executes each plan on a fresh copy of the level through gymnasium's
``step``, and reports how many levels allow it within the episode's step limit, how many executed plans
really satisfied the bolt (and the mission), plan lengths and planning times:

    python -m rbp_babyai.planner --level BabyAI-GoToRedBall-v0 --formula "F(at_box & X opened_box)" \\
        --seeds 200 --with-mission
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import statistics
import sys
import time
from collections.abc import Hashable, Sequence
from typing import Any

import numpy as np

from rbp_babyai.env import _make_one
from rbp_babyai.fluents import BabyAIFluents
from rbp_babyai.lookahead import _Level
from rbp_babyai.semantics import instr_to_formula
from rbplatform.errors import RbpError
from rbplatform.logic import compile_dfa
from rbplatform.planning import search

N_ACTIONS = 6  # left, right, forward, pickup, drop, toggle (done changes nothing)


class LevelModel:
    """A minigrid level (``env.unwrapped``) with BabyAI fluents over ``atoms``, as a planner's world model."""

    n_actions = N_ACTIONS

    def __init__(self, level: Any, atoms: Sequence[str]):
        self.u = level.unwrapped
        self.extractor = BabyAIFluents(atoms)
        self.extractor.reset(self.u)
        self.atoms = self.extractor.atoms
        objects = [o for o in self.u.grid.grid if o is not None and o.type != "wall"]
        objects += [self.u.carrying] if self.u.carrying is not None else []
        objects += [o.contains for o in objects if getattr(o, "contains", None) is not None]
        self.objects = objects
        self.doors = [o for o in objects if o.type == "door"]

    def snapshot(self) -> tuple:
        u = self.u
        return (
            u.agent_pos,
            u.agent_dir,
            u.carrying,
            list(u.grid.grid),
            [(o.cur_pos, getattr(o, "is_open", None), getattr(o, "is_locked", None)) for o in self.objects],
            dict(vars(self.extractor)),
        )

    def restore(self, snapshot: tuple) -> None:
        u = self.u
        u.agent_pos, u.agent_dir, u.carrying, grid, objects, extractor = snapshot
        u.grid.grid[:] = grid
        for o, (pos, is_open, is_locked) in zip(self.objects, objects, strict=True):
            o.cur_pos = pos
            if is_open is not None:
                o.is_open, o.is_locked = is_open, is_locked
        vars(self.extractor).clear()
        vars(self.extractor).update(extractor)

    def step(self, action: int) -> np.ndarray:
        _Level(self.u).apply(action)
        return self.extractor.step(self.u, action)

    def key(self) -> Hashable:
        """Pose, carried object, what lies in every cell, the doors' states, the extractor's object cells."""
        u = self.u
        doors = tuple((d.is_open, d.is_locked) for d in self.doors)
        cells = tuple(map(id, u.grid.grid))
        return (
            tuple(u.agent_pos),
            int(u.agent_dir),
            id(u.carrying),
            cells,
            doors,
            tuple(self.extractor._poss),
        )


def _quiet():
    return contextlib.redirect_stdout(io.StringIO())  # minigrid prints every rejected level sample


def solve_level(level_id: str, seed: int, formula: str, with_mission: bool, max_nodes: int) -> dict[str, Any]:
    """Plan ``formula`` on level ``level_id`` reset with ``seed``; execute the plan on a fresh copy."""
    with _quiet():
        level = _make_one(level_id, {})
        level.reset(seed=seed)
    mission = instr_to_formula(level.instrs) if hasattr(level, "instrs") else None
    goal = compile_dfa(formula)
    ends = compile_dfa(mission) if with_mission and mission else None
    atoms = sorted(set(goal.atoms) | (set(ends.atoms) if ends is not None else set()))
    model = LevelModel(level, atoms)
    budget = level.max_steps - level.step_count
    start = time.perf_counter()
    searched = search(model, goal, ends=ends, max_depth=budget, max_nodes=max_nodes)
    seconds = time.perf_counter() - start
    found = searched.plan
    row: dict[str, Any] = {"seed": seed, "mission": level.mission, "feasible": found is not None}
    row.update(
        plan_seconds=seconds,
        expanded=searched.expanded,
        proved_infeasible=found is None and searched.complete,
    )
    if found is None:
        return row
    row["length"] = len(found.actions)
    row.update(execute(level_id, seed, found.actions, goal))
    return row


def execute(level_id: str, seed: int, actions: Sequence[int], goal: Any) -> dict[str, Any]:
    """Run ``actions`` on a fresh level through gymnasium's own step: did the goal and the mission hold?"""
    with _quiet():
        level = _make_one(level_id, {})
        level.reset(seed=seed)
    reader = BabyAIFluents(goal.atoms)
    reader.reset(level)
    q = goal.initial
    success = ended_early = False
    for t, action in enumerate(actions):
        _, reward, terminated, truncated, _ = level.step(action)
        q = goal.next_state(q, {a for a, v in zip(goal.atoms, reader.step(level, action), strict=True) if v})
        if terminated or truncated:
            success = bool(terminated and reward > 0)
            ended_early = t < len(actions) - 1
            break
    return {"satisfied": q in goal.accepting and not ended_early, "mission_success": success}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rbp_babyai.planner", description=__doc__.split("\n")[0])
    parser.add_argument("--level", default="BabyAI-GoToRedBall-v0")
    parser.add_argument("--formula", required=True, help="the bolt, an LTLf formula over BabyAI fluents")
    parser.add_argument("--seeds", type=int, default=50, help="levels reset with seeds 0..N-1")
    parser.add_argument("--with-mission", action="store_true", help="the level's mission ends the episode")
    parser.add_argument("--max-nodes", type=int, default=200_000, help="product states a search may expand")
    parser.add_argument("--json", action="store_true", help="one JSON line per level, then the summary")
    args = parser.parse_args(argv)
    try:
        rows = [
            solve_level(args.level, s, args.formula, args.with_mission, args.max_nodes)
            for s in range(args.seeds)
        ]
    except RbpError as exc:
        print(f"rbp_babyai.planner: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        for row in rows:
            print(json.dumps(row))
    print(summary(rows, args))
    return 0


def summary(rows: list[dict[str, Any]], args: argparse.Namespace) -> str:
    n = len(rows)
    feasible = [r for r in rows if r["feasible"]]
    good = [r for r in feasible if r["satisfied"] and (r["mission_success"] or not args.with_mission)]
    lengths = [r["length"] for r in feasible]
    times = [r["plan_seconds"] * 1e3 for r in rows]
    mission = " with the mission" if args.with_mission else ""
    proved = sum(r["proved_infeasible"] for r in rows)
    lines = [
        f"{args.level}, {args.formula}{mission}: feasible on {len(feasible)}/{n} levels "
        f"({100 * len(feasible) / max(n, 1):.1f}%) within the step limit; infeasible on {proved} (every "
        f"state searched), unknown on {n - len(feasible) - proved} (--max-nodes reached)",
        f"executed plans that satisfied it{' and the mission' if args.with_mission else ''}: "
        f"{len(good)}/{len(feasible)}",
    ]
    if lengths:
        lines.append(f"plan length median {statistics.median(lengths):.0f}, max {max(lengths)}")
    lines.append(f"planning time median {statistics.median(times):.1f} ms, max {max(times):.0f} ms")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
