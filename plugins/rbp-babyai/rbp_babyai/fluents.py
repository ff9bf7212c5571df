"""BabyAI fluent extractors: the truth of ``at_``/``carrying_``/``open_``/``next_to`` and event atoms.

The semantics follow minigrid's Baby Language verifier (``minigrid/envs/babyai/core/verifier.py``) exactly;
``docs/fluents.md`` states them in full. In short, for a description ``d``:

- the objects matching ``d`` are fixed at reset, by type, colour and, for a location, by where they lie
  relative to the agent's initial pose inside its initial room (BabyAI's ``ObjDesc``);
- ``at_d``: the cell in front of the agent holds a matching object (the verifier's "go to" check, except
  that the verifier keeps an object's old cell until the next ``drop``; ``docs/fluents.md`` explains why
  the fluent follows the object instead);
- ``carrying_d``, ``open_d`` (a matching door is open, or a matching box was toggled open at this step) and
  ``m_next_to_f`` (a matching ``m`` on the grid is orthogonally adjacent to a matching ``f``) are states;
- ``picked_up_d`` (a ``pickup`` that took a matching object into empty hands), ``opened_d`` (a ``toggle``
  after which the matching door in front is open, or that opened a matching box) and ``put_m_next_to_f``
  (a ``drop`` that left the matching ``m`` carried before it next to a matching ``f``) are events, true only
  after the action that makes them happen.

>>> from rbp_babyai.env import make
>>> env = make("BabyAI-GoToRedBall-v0").envs[0]       # one minigrid level
>>> _ = env.reset(seed=1)
>>> extractor = BabyAIFluents(["at_red_ball", "picked_up_red_ball"])
>>> extractor.reset(env)
array([False, False])
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rbp_babyai.spatial import AGENT, DIR_TO_VEC, Frame, SpatialFluent, narrow
from rbp_babyai.vocabulary import VOCABULARY, parse_atom
from rbplatform.spatial import DEFAULT_THRESHOLDS
from rbplatform.spatial import thresholds as _thresholds
from rbplatform.vocabulary import SPATIAL, ObjectDescription, ObjectVocabulary

# minigrid.core.actions.Actions
PICKUP, DROP, TOGGLE = 3, 4, 5
# the types the Baby Language describes; "object" is any of them
OBJ_TYPES = frozenset({"ball", "box", "key", "door"})

AT, CARRYING, OPEN, NEXT_TO, PICKED_UP, OPENED, PUT_NEXT_TO, WHERE = range(8)
_KIND = {
    "at": AT,
    "carrying": CARRYING,
    "open": OPEN,
    "next_to": NEXT_TO,
    "picked_up": PICKED_UP,
    "opened": OPENED,
    "put_next_to": PUT_NEXT_TO,
    SPATIAL: WHERE,
}


def matching_objects(
    env: Any, desc: ObjectDescription, limits: Mapping[str, float] = DEFAULT_THRESHOLDS
) -> list[tuple[Any, tuple[int, int]]]:
    """The objects matching ``desc`` now, with their cells, as BabyAI's ``ObjDesc.find_matching_objs``.

    Call it at reset: a location (``left``, ``right``, ``front``, ``behind``) is relative to the agent's
    current pose and only covers objects in the agent's current room; relations (``key::isleftof(door)``)
    are decided in the frame of the agent's current pose (:mod:`rbp_babyai.spatial`). An object the agent
    carries at reset counts at the cell it was generated in (the verifier resolves descriptions before a
    PutNext…Carrying level hands the object to the agent).
    """
    return _match_all(env.unwrapped, [desc], limits)[0]


def _candidates(u: Any) -> list[tuple[Any, int, int]]:
    grid = u.grid
    width = grid.width
    items = [
        (obj, idx % width, idx // width)
        for idx, obj in enumerate(grid.grid)
        if obj is not None and obj.type in OBJ_TYPES
    ]
    held = u.carrying
    if held is not None and getattr(held, "init_pos", None) is not None:
        items.append((held, int(held.init_pos[0]), int(held.init_pos[1])))
    return items


def _match_all(
    u: Any, descs: Sequence[ObjectDescription], limits: Mapping[str, float] = DEFAULT_THRESHOLDS
) -> list[list[tuple[Any, tuple[int, int]]]]:
    plain = _plain_matcher(u)
    frame = Frame.of(u)
    return [narrow(desc, plain, frame, limits) if desc.where else plain(desc) for desc in descs]


def _plain_matcher(u: Any):
    """``ObjDesc.find_matching_objs`` for descriptions without relations (``agent``: the agent's cell)."""
    items = _candidates(u)
    ax, ay = int(u.agent_pos[0]), int(u.agent_pos[1])
    room = u.room_from_pos(ax, ay) if hasattr(u, "room_from_pos") else None
    d1x, d1y = DIR_TO_VEC[u.agent_dir]
    d2x, d2y = -d1y, d1x

    def plain(desc: ObjectDescription) -> list[tuple[Any, tuple[int, int]]]:
        if desc.type == AGENT:
            return [(AGENT, (ax, ay))]
        found = []
        for obj, i, j in items:
            if desc.type != "object" and obj.type != desc.type:
                continue
            if desc.color is not None and obj.color != desc.color:
                continue
            if desc.loc is not None:
                if room is not None and not room.pos_inside(i, j):
                    continue
                vx, vy = i - ax, j - ay
                front, side = vx * d1x + vy * d1y, vx * d2x + vy * d2y
                ok = {"left": side < 0, "right": side > 0, "front": front > 0, "behind": front < 0}
                if not ok[desc.loc]:
                    continue
            found.append((obj, (i, j)))
        return found

    return plain


def _on_grid(u: Any, obj: Any) -> tuple[int, int] | None:
    """The cell of ``obj`` if it lies on the grid (not carried, not vanished like an opened box)."""
    pos = obj.cur_pos
    if pos is None:
        return None
    x, y = int(pos[0]), int(pos[1])
    grid = u.grid
    if 0 <= x < grid.width and 0 <= y < grid.height and grid.grid[y * grid.width + x] is obj:
        return (x, y)
    return None


def _adjacent(pos: tuple[int, int], cells: frozenset | set) -> bool:
    x, y = pos
    return (x + 1, y) in cells or (x - 1, y) in cells or (x, y + 1) in cells or (x, y - 1) in cells


@dataclass(frozen=True)
class LevelHolds:
    """Whether a level just reset holds an object matching each description, on the grid or in the agent's
    hands (type and colour; a location is not checked: it is relative to where the agent stands; a
    description with relations is resolved in full, :func:`matching_objects`)."""

    objects: tuple[ObjectDescription, ...]
    limits: Mapping[str, float] | None = None  # the comparators' thresholds; None: the defaults

    def __call__(self, env: Any) -> bool:
        u = env.unwrapped
        here = [o for o in u.grid.grid if o is not None and o.type in OBJ_TYPES]
        if u.carrying is not None:
            here.append(u.carrying)
        related = [d for d in self.objects if d.where]
        return all(
            any(
                (d.type == "object" or o.type == d.type) and (d.color is None or o.color == d.color)
                for o in here
            )
            for d in self.objects
            if not d.where
        ) and all(_match_all(u, related, self.limits or DEFAULT_THRESHOLDS))


def needed_objects(atoms: Sequence[str]) -> list[ObjectDescription]:
    """The descriptions that must match some object at reset for a bolt over ``atoms`` to be possible: each
    skill's arguments; a spatial atom's subject (without its relations, which are decided as it moves)
    and its referents (the agent always exists)."""
    out: list[ObjectDescription] = []
    for atom in atoms:
        parsed = parse_atom(atom)
        if parsed.predicate != SPATIAL:
            out.extend(parsed.objects)
            continue
        (subject,) = parsed.objects
        out.extend(d for d in (subject.plain, *(r for rel in subject.where for r in rel.referents)))
    return [d for d in dict.fromkeys(out) if d.type != AGENT]


class BabyAIFluents:
    """Fluent extractor for BabyAI and MiniGrid levels; the class is the ``rbplatform.fluents`` factory.

    ``BabyAIFluents(atoms)`` grounds exactly ``atoms`` (an unknown atom raises ``UnknownAtomError`` naming
    the nearest valid ones); one instance serves one sub-environment. ``thresholds`` overrides the spatial
    comparators' (:data:`rbplatform.spatial.DEFAULT_THRESHOLDS`, in cells).
    """

    def __init__(self, atoms: Sequence[str], thresholds: Mapping[str, float] | None = None):
        self.atoms: tuple[str, ...] = tuple(atoms)
        self.limits = _thresholds(thresholds)
        parsed = [parse_atom(a) for a in self.atoms]
        self._descs: list[ObjectDescription] = []
        index: dict[ObjectDescription, int] = {}
        program = []
        self._spatial_descs: dict[int, ObjectDescription] = {}
        for n, atom in enumerate(parsed):
            if atom.predicate == SPATIAL:  # compared as things move, not resolved once at reset
                self._spatial_descs[n] = atom.objects[0]
                program.append((WHERE, -1, -1))
                continue
            slots = []
            for desc in atom.objects:
                if desc not in index:
                    index[desc] = len(self._descs)
                    self._descs.append(desc)
                slots.append(index[desc])
            program.append((_KIND[atom.predicate], slots[0], slots[-1]))
        self._program = tuple(program)
        kinds = {k for k, _, _ in program}
        self._needs_front = bool(kinds & {OPEN, OPENED})
        self._needs_current = bool(kinds & {NEXT_TO})
        self._spatial: dict[int, SpatialFluent] = {}
        self._u: Any = None

    @classmethod
    def vocabulary(cls) -> ObjectVocabulary:
        """The BabyAI domain (colours, types, locations and atom templates)."""
        return VOCABULARY

    @classmethod
    def can_satisfy(cls, atoms: Sequence[str]) -> LevelHolds | None:
        """A check that a reset level holds the objects ``atoms`` name (a bolt over them is possible there).

        >>> [d.token for d in BabyAIFluents.can_satisfy(["at_box", "opened_box", "at_red_ball"]).objects]
        ['box', 'red_ball']
        """
        objects = needed_objects(atoms)
        return LevelHolds(tuple(objects)) if objects else None

    def unresolved(self) -> list[str]:
        """After :meth:`reset`: the descriptions with relations that match no object in this level, and
        the referents of spatial atoms that do not."""
        missing = [d.token for d, objs in zip(self._descs, self._objs, strict=True) if d.where and not objs]
        for n, fluent in self._spatial.items():
            rels = self._spatial_descs[n].where
            missing += [
                r.token
                for rel, (_, groups) in zip(rels, fluent.relations, strict=True)
                for r, g in zip(rel.referents, groups, strict=True)
                if not g
            ]
        return list(dict.fromkeys(missing))

    def __repr__(self) -> str:
        return f"BabyAIFluents({list(self.atoms)!r})"

    # -- episode state -------------------------------------------------------------------------------
    def reset(self, env: Any) -> np.ndarray:
        u = self._u = env.unwrapped
        matches = _match_all(u, self._descs, self.limits)
        if self._spatial_descs:
            plain, frame = _plain_matcher(u), Frame.of(u)
            self._spatial = {
                n: SpatialFluent(desc, plain, frame, self.limits) for n, desc in self._spatial_descs.items()
            }
        self._objs = [tuple(o for o, _ in m) for m in matches]
        self._ids = [frozenset(id(o) for o, _ in m) for m in matches]
        self._doors = [tuple(o for o, _ in m if o.type == "door") for m in matches]
        self._poss = [frozenset(p for _, p in m) for m in matches]  # the verifier's obj_poss
        self._prev_carrying = u.carrying
        self._front = self._front_obj(u) if self._needs_front else None
        return self._evaluate(u, -1, None, None, None)

    def step(self, env: Any, action: Any) -> np.ndarray:
        u = self._u
        action = int(action)
        carrying = u.carrying
        prev = self._prev_carrying
        picked = carrying if action == PICKUP and prev is None else None
        dropped = None
        if action == DROP:
            self._refresh(u)
            if prev is not None and carrying is None:
                dropped = prev
        opened_box = None
        if self._needs_front:
            front = self._front_obj(u)
            before = self._front
            if action == TOGGLE and before is not None and before.type == "box" and front is not before:
                opened_box = before
            self._front = front
        self._prev_carrying = carrying
        return self._evaluate(u, action, picked, dropped, opened_box)

    # -- internals -----------------------------------------------------------------------------------
    @staticmethod
    def _front_obj(u: Any) -> Any:
        dx, dy = DIR_TO_VEC[u.agent_dir]
        x, y = int(u.agent_pos[0]) + dx, int(u.agent_pos[1]) + dy
        grid = u.grid
        if 0 <= x < grid.width and 0 <= y < grid.height:
            return grid.grid[y * grid.width + x]
        return None

    def _where(self, obj: Any) -> tuple[int, int] | None:
        """Where ``obj`` (or the agent) is now: its cell, the agent's if carried, None if it vanished."""
        u = self._u
        if obj is AGENT or obj is u.carrying:
            return (int(u.agent_pos[0]), int(u.agent_pos[1]))
        return _on_grid(u, obj)

    def _refresh(self, u: Any) -> None:
        """BabyAI's ``update_objs_poss``: after a drop, re-read where the matching objects are."""
        self._poss = [frozenset(p for o in objs if (p := _on_grid(u, o)) is not None) for objs in self._objs]

    def _current(self, u: Any, slot: int) -> list[tuple[int, int]]:
        return [p for o in self._objs[slot] if (p := _on_grid(u, o)) is not None]

    def _evaluate(self, u: Any, action: int, picked: Any, dropped: Any, opened_box: Any) -> np.ndarray:
        out = np.zeros(len(self._program), dtype=bool)
        carrying = u.carrying
        ids = self._ids
        front = None
        for n, (kind, a, b) in enumerate(self._program):
            if kind == AT:
                if front is None:
                    front = self._front_obj(u)
                out[n] = front is not None and id(front) in ids[a]
            elif kind == CARRYING:
                out[n] = carrying is not None and id(carrying) in ids[a]
            elif kind == PICKED_UP:
                out[n] = picked is not None and id(picked) in ids[a]
            elif kind == OPEN:
                out[n] = any(d.is_open for d in self._doors[a]) or (
                    opened_box is not None and id(opened_box) in ids[a]
                )
            elif kind == OPENED:
                if action == TOGGLE:
                    fwd = self._front
                    door_open = fwd is not None and fwd.type == "door" and fwd.is_open and id(fwd) in ids[a]
                    out[n] = door_open or (opened_box is not None and id(opened_box) in ids[a])
            elif kind == NEXT_TO:
                fixed = set(self._current(u, b))
                out[n] = bool(fixed) and any(_adjacent(p, fixed) for p in self._current(u, a))
            elif kind == WHERE:
                out[n] = self._spatial[n](self._where)
            elif kind == PUT_NEXT_TO and dropped is not None and id(dropped) in ids[a]:
                pos = _on_grid(u, dropped)
                # the verifier's positions of the fixed objects were refreshed by this very drop
                out[n] = pos is not None and _adjacent(pos, self._poss[b])
        return out
