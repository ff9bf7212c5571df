"""A BabyAI level as a world model for :mod:`rbplatform.planning`; its episodes for ``rbp plan``.

:class:`LevelModel` simulates a minigrid level with full state (not the agent's 7×7 view): it applies an
action as minigrid's step would (:mod:`rbp_babyai.lookahead`), reads the BabyAI fluents of any atoms after it
(:class:`~rbp_babyai.fluents.BabyAIFluents`), and saves and restores the level — agent pose, carried object,
every object's cell and door state, the grid's cells, the extractor's memory — so that a search can branch.
The ``done`` action (a no-op) is not offered. Its ``estimate`` guides the best-first strategies: per atom, a
lower bound on the actions until it holds, from turns and moves that ignore everything but walls.

:class:`BabyAIEpisode` is the env plugin's ``planning_episode`` hook (``rbp_babyai.env.make`` has it): a
level reset with a seed, stepped through gymnasium's own ``step``, its mission as a formula
(:func:`~rbp_babyai.semantics.instr_to_formula`), and a world model kept at its current state.

``python -m rbp_babyai.planner`` plans a bolt (a formula) on many seeded levels, together with the level's own
mission when ``--with-mission`` (the mission ends the episode, so the bolt must hold when it succeeds),
executes each plan on the level through gymnasium's ``step``, and reports how many levels allow it within the
episode's step limit, how many executed plans really satisfied the bolt (and the mission), plan lengths and
planning times (``rbp plan`` does the same for any env plugin with the hook):

    python -m rbp_babyai.planner --level BabyAI-GoToRedBall-v0 --formula "F(at_box & X opened_box)" \\
        --seeds 200 --with-mission
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import statistics
import sys
from collections import deque
from collections.abc import Hashable, Sequence
from typing import Any

import numpy as np

from rbp_babyai.env import _make_one
from rbp_babyai.fluents import DIR_TO_VEC, BabyAIFluents, matching_objects
from rbp_babyai.lookahead import DROP, PICKUP, TOGGLE, _Level
from rbp_babyai.semantics import instr_to_formula
from rbp_babyai.vocabulary import parse_atom
from rbplatform.errors import RbpError
from rbplatform.logic import compile_dfa
from rbplatform.planning import STRATEGIES, Outcome, follow

FRAME_WIDTH = 384  # about this many pixels across in the GIFs of planned episodes (12 to 32 a cell)
N_ACTIONS = 6  # left, right, forward, pickup, drop, toggle (done changes nothing)
FAR = 1 << 30  # the distance to a cell that cannot be reached
NEVER = math.inf  # the estimate of an atom that can never hold again (no matching object left)
MOVABLE = frozenset({"key", "ball", "box"})


class LevelModel:
    """A minigrid level (``env.unwrapped``) with BabyAI fluents over ``atoms``, as a planner's world model.

    ``extractor`` (default: a new one, reset on the level) and ``targets`` (per atom, the objects its
    descriptions match, default: matched now) let a model continue an episode already under way.
    """

    n_actions = N_ACTIONS

    def __init__(self, level: Any, atoms: Sequence[str], extractor: Any = None, targets: Any = None):
        self.u = level.unwrapped
        if extractor is None:
            extractor = BabyAIFluents(atoms)
            extractor.reset(self.u)
        self.extractor = extractor
        self.atoms = self.extractor.atoms
        objects = [o for o in self.u.grid.grid if o is not None and o.type != "wall"]
        objects += [self.u.carrying] if self.u.carrying is not None else []
        objects += [o.contains for o in objects if getattr(o, "contains", None) is not None]
        self.objects = objects
        self.doors = [o for o in objects if o.type == "door"]
        self.movables = [o for o in objects if o.type in MOVABLE]
        self.container = {id(o.contains): o for o in objects if getattr(o, "contains", None) is not None}
        self.targets = targets if targets is not None else atom_targets(self.u, self.atoms)
        self._objects_state: tuple | None = None
        self._walls = self._wall_mask()
        self._maps: dict[tuple, list[int]] = {}
        self._faces: dict[tuple, list[int]] = {}
        self._doors_of: Any = None
        self._doors_carried: str | None = None

    def snapshot(self) -> tuple:
        u = self.u
        return (u.agent_pos, u.agent_dir, u.carrying, self._objects(), dict(vars(self.extractor)))

    def restore(self, snapshot: tuple) -> None:
        u = self.u
        u.agent_pos, u.agent_dir, u.carrying, objects, extractor = snapshot
        if objects is not self._objects_state:  # only pick-ups, drops and toggles change these
            grid, states, _ = objects
            u.grid.grid[:] = grid
            for o, (pos, is_open, is_locked) in zip(self.objects, states, strict=True):
                o.cur_pos = pos
                if is_open is not None:
                    o.is_open, o.is_locked = is_open, is_locked
            self._objects_state = objects
        vars(self.extractor).clear()
        vars(self.extractor).update(extractor)

    def step(self, action: int) -> np.ndarray:
        _Level(self.u).apply(action)
        if action in (PICKUP, DROP, TOGGLE):
            self._objects_state = None
        return self.extractor.step(self.u, action)

    def key(self) -> Hashable:
        """Pose, carried object, the movable objects' cells and the doors' states (walls and doors never
        move, so this is what lies in every cell), the extractor's object cells."""
        u = self.u
        return (
            int(u.agent_pos[0]),
            int(u.agent_pos[1]),
            int(u.agent_dir),
            id(u.carrying),
            self._objects()[2],
            tuple(self.extractor._poss),
        )

    def _objects(self) -> tuple:
        """The grid's cells, every object's (cell, open, locked), and their key: shared by all the states
        between two pick-ups, drops or toggles, so that turning and moving copy none of it."""
        if self._objects_state is None:
            u = self.u
            cells, width = u.grid.grid, u.grid.width
            where = []
            for o in self.movables:
                pos = o.cur_pos
                if pos is None or pos[0] < 0:
                    where.append(None)
                    continue
                x, y = int(pos[0]), int(pos[1])
                where.append(x + width * y if cells[x + width * y] is o else None)
            doors = tuple((d.is_open, d.is_locked) for d in self.doors)
            states = [
                (o.cur_pos, getattr(o, "is_open", None), getattr(o, "is_locked", None)) for o in self.objects
            ]
            self._objects_state = (list(cells), states, (tuple(where), doors))
        return self._objects_state

    # -- guidance ------------------------------------------------------------------------------------
    def _wall_mask(self) -> list[bool]:
        return [c is not None and c.type == "wall" for c in self.u.grid.grid]

    def _facing(self, cell: tuple[int, int], blocked: tuple[int, ...] = ()) -> list[int]:
        """Per agent pose (index ``4 * (x + width * y) + direction``), the fewest turns and moves through
        anything but walls and the ``blocked`` cells (locked doors) until the agent faces ``cell`` — a lower
        bound (objects and other doors cost nothing)."""
        found = self._maps.get((cell, blocked))
        if found is not None:
            return found
        width, height, walls = self.u.grid.width, self.u.grid.height, self._walls
        if blocked:
            walls = list(walls)
            for i in blocked:
                walls[i] = True
        dist = [FAR] * (4 * width * height)
        todo: deque[int] = deque()
        tx, ty = cell
        for d, (dx, dy) in enumerate(DIR_TO_VEC):  # standing next to the cell, facing it
            x, y = tx - dx, ty - dy
            if 0 <= x < width and 0 <= y < height and not walls[x + width * y]:
                dist[4 * (x + width * y) + d] = 0
                todo.append(4 * (x + width * y) + d)
        while todo:
            i = todo.popleft()
            n, d = divmod(i, 4)
            step = dist[i] + 1
            for j in (4 * n + (d + 1) % 4, 4 * n + (d - 1) % 4):  # turned left or right into this pose
                if dist[j] == FAR:
                    dist[j] = step
                    todo.append(j)
            dx, dy = DIR_TO_VEC[d]
            x, y = n % width - dx, n // width - dy  # moved forward into this pose
            if 0 <= x < width and 0 <= y < height and not walls[x + width * y]:
                j = 4 * (x + width * y) + d
                if dist[j] == FAR:
                    dist[j] = step
                    todo.append(j)
        self._maps[(cell, blocked)] = dist
        return dist

    def _doors(
        self,
    ) -> tuple[tuple[int, ...], list[tuple[tuple[int, int], tuple[int, ...]]], tuple[int, ...]]:
        """The cells of the locked doors the agent cannot open with what it carries; per key that opens
        some of them, its cell and the locked doors' cells without those; the cells of the locked doors no
        reachable key opens (:meth:`_sealed`). Kept until objects change."""
        objects, u = self._objects(), self.u
        carried = u.carrying.color if u.carrying is not None and u.carrying.type == "key" else None
        if self._doors_of is not objects or self._doors_carried != carried:
            width = u.grid.width
            locked = [d for d in self.doors if d.is_locked and d.color != carried]
            cells = blocked_of(locked, width)
            colours = {d.color for d in locked}
            keys = [
                (at, tuple(sorted(i for d, i in zip(locked, cells, strict=True) if d.color != k.color)))
                for k in self.movables
                if k.type == "key" and k.color in colours and (at := self._cell(k)) is not None
            ]
            self._doors_state = (tuple(sorted(cells)), keys, self._sealed(locked, cells))
            self._doors_of, self._doors_carried = objects, carried
        return self._doors_state

    def _sealed(self, locked: list[Any], cells: list[int]) -> tuple[int, ...]:
        """The cells of the locked doors that no key the agent can ever reach opens: from the cells it can
        walk to, every key there (or in a box there) opens its doors, which lets it reach more, until none
        opens another. Objects only move when carried, so nothing behind these doors can ever be reached."""
        u = self.u
        width, height, walls = u.grid.width, u.grid.height, self._walls
        shut = dict(zip(cells, locked, strict=True))
        keys = [(k.color, at) for k in self.objects if k.type == "key" and (at := self._where(k)) is not None]
        start = int(u.agent_pos[0]) + width * int(u.agent_pos[1])
        while shut:
            seen, todo = {start}, [start]
            while todo:
                i = todo.pop()
                x, y = i % width, i // width
                for j, ok in (
                    (i + 1, x + 1 < width),
                    (i - 1, x > 0),
                    (i + width, y + 1 < height),
                    (i - width, y > 0),
                ):
                    if ok and j not in seen and not walls[j] and j not in shut:
                        seen.add(j)
                        todo.append(j)
            colours = {c for c, (x, y) in keys if x + width * y in seen}
            opened = [i for i, d in shut.items() if d.color in colours]
            if not opened:
                break
            for i in opened:
                del shut[i]
        return tuple(sorted(shut))

    def _face(self, cell: tuple[int, int], at: tuple[int, int] | None = None) -> float:
        """Fewest actions (a lower bound) until the agent faces ``cell``: around the doors it cannot unlock
        with what it carries, or by fetching a key for one of them first. From cell ``at`` (any direction)
        instead of the agent's pose, through every door (keys not counted)."""
        blocked, keys, sealed = self._doors()
        width = self.u.grid.width
        if at is not None:  # through every door a key can open: whatever keys it takes are not counted
            n = 4 * (at[0] + width * at[1])
            best = min(self._facing(cell, sealed)[n : n + 4])
            return NEVER if best >= FAR else best
        carrying = self.u.carrying is not None
        index = (cell, blocked, tuple(keys), carrying)
        faces = self._faces.get(index)
        if faces is None:  # per pose: straight there, or through the doors of a key fetched first
            faces = self._facing(cell, blocked)
            for key_at, unlocked in keys:
                n = 4 * (key_at[0] + width * key_at[1])
                extra = 1 + max(min(self._facing(cell, unlocked)[n : n + 4]) - 1, 1) + carrying
                faces = [min(a, b + extra) for a, b in zip(faces, self._facing(key_at, blocked), strict=True)]
            self._faces[index] = faces
        best = faces[self._pose()]
        if best >= FAR and blocked != sealed:  # behind doors whose keys lie in a box or behind other locks
            best = self._facing(cell, sealed)[self._pose()]
        return NEVER if best >= FAR else best

    def _pose(self) -> int:
        u = self.u
        return 4 * (int(u.agent_pos[0]) + u.grid.width * int(u.agent_pos[1])) + int(u.agent_dir)

    def _where(self, o: Any) -> tuple[int, int] | None:
        """The cell of ``o`` on the grid, let out of its box, or of the box it is still in; None: carried."""
        cell = self._cell(o)
        box = self.container.get(id(o)) if cell is None else None
        if box is None or box.cur_pos is None or box.cur_pos[0] < 0:
            return cell
        at = (int(box.cur_pos[0]), int(box.cur_pos[1]))
        return at if self.u.grid.get(*at) in (box, o) else None

    def _cell(self, o: Any) -> tuple[int, int] | None:
        pos, grid = o.cur_pos, self.u.grid
        if pos is None or pos[0] < 0:
            return None
        x, y = int(pos[0]), int(pos[1])
        return (x, y) if grid.grid[x + grid.width * y] is o else None

    def _reach(self, o: Any) -> float:
        """Fewest actions (a lower bound) until the agent faces ``o``; NEVER if it cannot."""
        u = self.u
        if u.carrying is o:
            return 1  # dropped in front of it
        cell = self._cell(o)
        if cell is None:
            box = self.container.get(id(o))
            if box is None:
                return NEVER
            at = box.cur_pos
            here = u.grid.get(int(at[0]), int(at[1])) if at is not None and at[0] >= 0 else None
            if here is box:
                return self._reach(box) + 1  # toggled open
            if here is not o:
                return NEVER
            cell = (int(at[0]), int(at[1]))  # let out of its box (minigrid leaves its cur_pos unset)
        return self._face(cell)

    def _open(self, o: Any) -> float:
        """Fewest actions (a lower bound) until a toggle opens ``o``: a locked door needs its key first."""
        u = self.u
        if (
            o.type != "door"
            or not o.is_locked
            or (u.carrying is not None and u.carrying.color == o.color and u.carrying.type == "key")
        ):
            return self._reach(o) + 1
        cell, best = self._cell(o), NEVER
        drop = 1 if u.carrying is not None else 0
        for k in self.movables:
            if (
                k.type == "key"
                and k.color == o.color
                and (at := self._cell(k)) is not None
                and cell is not None
            ):
                best = min(best, drop + self._reach(k) + 1 + max(self._face(cell, at) - 1, 1) + 1)
        return best if best < NEVER else self._reach(o) + 1  # its key elsewhere (in a box): not counted

    def _put(self, moved: Sequence[Any], fixed: Sequence[Any]) -> float:
        """Fewest actions (a lower bound) until a ``moved`` object is dropped next to a ``fixed`` one."""
        u = self.u
        if any(u.carrying is m for m in moved):
            # facing a cell next to f, the agent is at most a move and two turns from facing f
            cells = [c for f in fixed if (c := self._cell(f)) is not None]
            return min((max(self._face(c) - 3, 0) + 1 for c in cells), default=NEVER)
        cells = [c for f in fixed if (c := self._cell(f)) is not None]
        best = NEVER
        for m in moved:
            reach, at = self._reach(m), self._cell(m)
            # picked up from next to its cell, carried to face a cell next to f's (see above), dropped
            carry = (
                min((max(self._face(c, at) - 4, 0) for c in cells), default=NEVER) if at is not None else 0
            )
            best = min(best, reach + 1 + carry + 1)
        return best

    def estimate(self) -> list[float]:
        """Per atom, a lower bound on the actions until it holds (0: it holds now; 0 for an atom it cannot
        read; NEVER when no matching object is left to reach)."""
        u = self.u
        out = []
        for kind, first, second in self.targets:
            if kind in ("at",):
                out.append(min((self._reach(o) for o in first), default=NEVER))
            elif kind in ("carrying", "picked_up"):
                held = any(u.carrying is o for o in first)
                if held:
                    out.append(0 if kind == "carrying" else 2)
                else:
                    out.append(min((self._reach(o) + 1 for o in first), default=NEVER))
            elif kind in ("open", "opened"):
                if kind == "open" and any(getattr(o, "is_open", False) for o in first if o.type == "door"):
                    out.append(0)
                else:
                    out.append(min((self._open(o) for o in first), default=NEVER))
            elif kind in ("next_to", "put_next_to"):
                out.append(self._put(first, second))
            else:
                out.append(0)
        return out


def blocked_of(doors: Sequence[Any], width: int) -> list[int]:
    """The grid indices of ``doors``."""
    return [int(d.cur_pos[0]) + width * int(d.cur_pos[1]) for d in doors]


def atom_targets(u: Any, atoms: Sequence[str]) -> list[tuple[str, list[Any], list[Any]]]:
    """Per atom: its predicate and the objects its first and last descriptions match in level ``u`` now
    (what :meth:`LevelModel.estimate` measures distances to); an atom it cannot read gets no objects."""
    out = []
    for atom in atoms:
        try:
            parsed = parse_atom(atom)
            descs = list(parsed.objects)
            first = [o for o, _ in matching_objects(u, descs[0])] if descs else []
            second = [o for o, _ in matching_objects(u, descs[-1])] if descs else []
            out.append((str(parsed.predicate), first, second))
        except (RbpError, AttributeError, IndexError, TypeError):
            out.append(("", [], []))
    return out


def _quiet():
    return contextlib.redirect_stdout(io.StringIO())  # minigrid prints every rejected level sample


class BabyAIEpisode:
    """A BabyAI or MiniGrid level reset with ``seed``, stepped through gymnasium's own ``step``, its
    fluents over ``atoms`` and its mission's atoms (the ``planning_episode`` hook, rbplatform.planning).

    Its world model is a second copy of the level, made the same way on first use and kept in step with
    the real one action by action (:class:`LevelModel` applies each action as minigrid would), so that a
    replan starts from the current state without copying the level.
    """

    def __init__(self, env_id: str, *, seed: int, atoms: Sequence[str] = (), **options: Any):
        self.env_id, self.seed, self.options = env_id, seed, options
        self.level = self._fresh()
        instrs = getattr(self.level, "instrs", None)
        self.mission = instr_to_formula(instrs) if instrs is not None else None
        self.mission_text = str(self.level.mission)
        own = sorted(compile_dfa(self.mission).atoms) if self.mission is not None else []
        self.atoms = tuple(dict.fromkeys([*atoms, *own]))
        self.reader = BabyAIFluents(self.atoms)
        self.reader.reset(self.level)
        unresolved = getattr(
            self.reader, "unresolved", None
        )  # descriptions with relations that match nothing
        self.unresolved = tuple(unresolved()) if unresolved is not None else ()
        self._model: LevelModel | None = None
        self._taken: list[int] = []

    def _fresh(self) -> Any:
        with _quiet():
            level = _make_one(self.env_id, self.options)
            level.reset(seed=self.seed)
        return level

    @property
    def steps_left(self) -> int:
        return int(self.level.max_steps - self.level.step_count)

    def model(self) -> LevelModel:
        if self._model is None:
            self._model = LevelModel(self._fresh(), self.atoms)
            for action in self._taken:
                self._model.step(action)
        return self._model

    def frame(self) -> np.ndarray:
        """The whole level as the planner sees it, drawn from above (``rbp plan --gif``)."""
        width = self.level.unwrapped.grid.width
        return self.level.unwrapped.get_frame(
            highlight=False, tile_size=max(12, min(32, FRAME_WIDTH // width))
        )

    def step(self, action: int) -> Outcome:
        _, reward, terminated, truncated, _ = self.level.step(action)
        fluents = self.reader.step(self.level, action)
        self._taken.append(action)
        if self._model is not None:
            self._model.step(action)
        return Outcome(fluents, bool(terminated), bool(truncated), bool(terminated and reward > 0))


def solve_level(
    level_id: str, seed: int, formula: str, with_mission: bool, max_nodes: int, strategy: str = "bfs"
) -> dict[str, Any]:
    """Plan ``formula`` on level ``level_id`` reset with ``seed`` (with the mission ending the episode when
    ``with_mission``) and execute it there (:func:`rbplatform.planning.follow`)."""
    goal = compile_dfa(formula)
    episode = BabyAIEpisode(level_id, seed=seed, atoms=goal.atoms)
    ends = compile_dfa(episode.mission) if with_mission and episode.mission else None
    done = follow(episode, [goal], ends=ends, max_nodes=max_nodes, strategy=strategy)
    feasible = done.status == "done"
    row: dict[str, Any] = {"seed": seed, "mission": episode.mission_text, "feasible": feasible}
    row.update(
        plan_seconds=done.plan_seconds,
        expanded=done.expanded,
        proved_infeasible=done.status == "unsatisfiable",
    )
    if feasible:
        row.update(length=len(done.actions), satisfied=done.satisfied, mission_success=done.success)
    return row


def execute(level_id: str, seed: int, actions: Sequence[int], goal: Any) -> dict[str, Any]:
    """Run ``actions`` on a fresh level through gymnasium's own step: did the goal and the mission hold?"""
    episode = BabyAIEpisode(level_id, seed=seed, atoms=goal.atoms)
    index = [episode.atoms.index(a) for a in goal.atoms]
    q = goal.initial
    success = ended_early = False
    for t, action in enumerate(actions):
        out = episode.step(action)
        q = goal.next_state(q, {a for a, i in zip(goal.atoms, index, strict=True) if out.fluents[i]})
        if out.terminated or out.truncated:
            success, ended_early = out.success, t < len(actions) - 1
            break
    return {"satisfied": q in goal.accepting and not ended_early, "mission_success": success}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rbp_babyai.planner", description=__doc__.split("\n")[0])
    parser.add_argument("--level", default="BabyAI-GoToRedBall-v0")
    parser.add_argument("--formula", required=True, help="the bolt, an LTLf formula over BabyAI fluents")
    parser.add_argument("--seeds", type=int, default=50, help="levels reset with seeds 0..N-1")
    parser.add_argument("--with-mission", action="store_true", help="the level's mission ends the episode")
    parser.add_argument("--max-nodes", type=int, default=200_000, help="product states a search may expand")
    parser.add_argument("--strategy", choices=STRATEGIES, default="bfs", help="rbplatform.planning's search")
    parser.add_argument("--json", action="store_true", help="one JSON line per level, then the summary")
    args = parser.parse_args(argv)
    try:
        rows = [
            solve_level(args.level, s, args.formula, args.with_mission, args.max_nodes, args.strategy)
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
