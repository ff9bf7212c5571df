"""An expert with full state on BabyAI, recorded as fluent traces: the demonstrator of the ICAPS 2020 setting.

The expert reads the whole grid (not the learner's 7×7 egocentric view) and plans by breadth-first search
over poses (cell, direction) with three of minigrid's actions (left, right, forward): the shortest way to
face a box, then ``toggle`` to open it — the goal "go to a box and immediately open it". It never faces the
mission's own object on the way (that would end the episode). A monitor records, after each action, which of
``atoms`` hold (the BabyAI fluents, :class:`rbp_babyai.fluents.BabyAIFluents`), and each episode in which the
expert opened a box becomes one line of a trace file (:mod:`rbplatform.learning`), label true: an expert that
stops as soon as it is done, what ``rbp learn-bolt --goal-at-end`` expects. Levels without a reachable box
give no trace.

    python -m rbp_learn.babyai_expert --episodes 300 --seed 0 --out expert.jsonl
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rbplatform.errors import RbpError
from rbplatform.learning import trace_line
from rbplatform.logic.descriptors import split_atoms

LEFT, RIGHT, FORWARD, TOGGLE = 0, 1, 2, 5
DIR_TO_VEC = ((1, 0), (0, 1), (-1, 0), (0, -1))  # minigrid.core.constants.DIR_TO_VEC
ATOMS = ("at_box", "opened_box")

Pose = tuple[int, int, int]


def _front(u: Any, pose: Pose) -> tuple[tuple[int, int], Any]:
    x, y, d = pose
    dx, dy = DIR_TO_VEC[d]
    cell = (x + dx, y + dy)
    return cell, u.grid.get(*cell)


def plan_to_box(u: Any) -> list[int] | None:
    """The shortest action list (at least one action) after which the agent faces a box, never facing the
    mission's objects on the way; ``None`` if no box can be faced."""
    avoid = {id(o) for o in getattr(getattr(u.instrs, "desc", None), "obj_set", ())}
    start: Pose = (int(u.agent_pos[0]), int(u.agent_pos[1]), int(u.agent_dir))
    parent: dict[Pose, tuple[Pose, int] | None] = {start: None}
    queue = deque([start])
    while queue:
        pose = queue.popleft()
        x, y, d = pose
        cell, obj = _front(u, pose)
        moves = [(LEFT, (x, y, (d - 1) % 4)), (RIGHT, (x, y, (d + 1) % 4))]
        if obj is None or obj.can_overlap():
            moves.append((FORWARD, (cell[0], cell[1], d)))
        for action, nxt in moves:
            if nxt in parent:
                continue
            _, ahead = _front(u, nxt)
            if ahead is not None and id(ahead) in avoid:
                continue
            parent[nxt] = (pose, action)
            if ahead is not None and ahead.type == "box":
                return _path(parent, nxt)
            queue.append(nxt)
    return None


def _path(parent: dict[Pose, tuple[Pose, int] | None], pose: Pose) -> list[int]:
    actions = []
    while (step := parent[pose]) is not None:
        pose, action = step
        actions.append(action)
    return actions[::-1]


def expert_episode(env: Any, seed: int, atoms: Sequence[str] = ATOMS) -> list[list[str]] | None:
    """One episode of the expert on the level of ``seed``: the atoms true after each action, or ``None``
    when the level has no box to open or the episode ended before the expert was done."""
    from rbp_babyai.fluents import BabyAIFluents

    with contextlib.redirect_stdout(io.StringIO()):  # minigrid prints the levels it re-samples
        env.reset(seed=seed)
    u = env.unwrapped
    plan = plan_to_box(u)
    if plan is None:
        return None
    monitor = BabyAIFluents(list(atoms))
    monitor.reset(env)
    trace = []
    for action in [*plan, TOGGLE]:
        _, _, terminated, truncated, _ = env.step(action)
        values = monitor.step(env, action)
        trace.append([a for a, v in zip(atoms, values, strict=True) if v])
        if terminated or truncated:
            break
    opened = "opened_box" not in atoms or "opened_box" in trace[-1]
    return trace if opened and len(trace) == len(plan) + 1 else None


def record(level: str, episodes: int, seed: int, atoms: Sequence[str] = ATOMS) -> tuple[list[str], int]:
    """Trace-file lines of the expert on ``episodes`` levels (seeds ``seed``, ``seed + 1``, ...) and the
    number of levels that gave no trace."""
    try:
        from rbp_babyai.env import make
    except ImportError:
        raise RbpError(
            "the BabyAI expert needs the rbp-babyai plugin (pip install -e plugins/rbp-babyai)"
        ) from None
    env = make(level).envs[0]
    lines, skipped = [], 0
    for i in range(episodes):
        trace = expert_episode(env, seed + i, atoms)
        if trace is None:
            skipped += 1
        else:
            lines.append(trace_line(trace, True))
    return lines, skipped


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--level", default="BabyAI-GoToRedBall-v0")
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0, help="the first level seed")
    parser.add_argument("--atoms", default=",".join(ATOMS), help="the fluents the monitor records")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    atoms = split_atoms(args.atoms)
    try:
        lines, skipped = record(args.level, args.episodes, args.seed, atoms)
        args.out.write_text("".join(line + "\n" for line in lines))
    except (RbpError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.out}: {len(lines)} expert traces ({skipped} levels gave none)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
