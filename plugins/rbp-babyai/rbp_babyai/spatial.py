"""Spatial comparators on a BabyAI grid: the frame of reference, descriptors narrowed by relations, and
spatial fluents (``agent::isbetween(door,door)``).

**Frame of reference** (``docs/fluents.md``): the agent's pose when the episode starts — the speaker of an
instruction is taken to look from where the agent stands, the way it faces. ``forward`` is the distance along
the agent's initial direction, ``left`` across it, in cells; so "the key to the left of the red door" keeps
meaning the same key while the agent moves, like BabyAI's own ``left``/``right`` locations. Relative to the
agent itself the frame is the agent's own: "the ball in front of you" lies ahead of the agent
(``ball::isinfrontof(agent)``), where "the ball in front of the box" lies between the agent and the box.
BabyAI is flat: ``isabove``/``isbelow`` compare rows of the map as it is drawn (north is up). Thresholds are
:data:`rbplatform.spatial.DEFAULT_THRESHOLDS` in cells unless the extractor is given others.

A descriptor's objects are resolved once, at reset, from the objects' cells then (BabyAI's ``ObjDesc`` does
the same for locations); a spatial atom resolves its subject and referents at reset too and compares their
*current* cells after every step (a carried object is where the agent is).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from itertools import product
from typing import Any

from rbplatform.spatial import Point, holds
from rbplatform.vocabulary import ObjectDescription

AGENT = "agent"
# minigrid.core.constants.DIR_TO_VEC
DIR_TO_VEC = ((1, 0), (0, 1), (-1, 0), (0, -1))

Cell = tuple[int, int]
Match = tuple[Any, Cell]  # an object (or AGENT) and its cell


@dataclass(frozen=True)
class Frame:
    """The agent's pose at reset: its cell and direction vector."""

    x: int
    y: int
    dx: int
    dy: int

    @classmethod
    def of(cls, u: Any) -> Frame:
        dx, dy = DIR_TO_VEC[u.agent_dir]
        return cls(int(u.agent_pos[0]), int(u.agent_pos[1]), dx, dy)

    def point(self, cell: Cell, comparator: str) -> Point:
        """``cell`` in this frame, for ``comparator`` (rows of the map for above/below)."""
        vx, vy = cell[0] - self.x, cell[1] - self.y
        if comparator in ("isabove", "isbelow"):
            return Point(0.0, 0.0, float(-vy))
        # minigrid's y axis points south, so (-dy, dx) is the agent's right
        return Point(float(vx * self.dx + vy * self.dy), float(vx * self.dy - vy * self.dx))


# in front of / behind the viewer itself: its own front, not nearer / farther than it
_INTRINSIC = {"isinfrontof": "isbehind", "isbehind": "isinfrontof"}


def _related(
    comparator: str, subject: Any, cell: Cell, groups: Sequence[Sequence[Match]], frame: Frame, limits
):
    """Whether some choice of distinct referents, one from each group, makes ``comparator`` hold."""
    for combo in product(*groups):
        objs = [o for o, _ in combo]
        if any(o is subject for o in objs) or len({id(o) for o in objs}) < len(objs):
            continue
        name = _INTRINSIC.get(comparator, comparator) if objs[0] is AGENT and len(objs) == 1 else comparator
        if holds(name, frame.point(cell, name), [frame.point(c, name) for _, c in combo], limits):
            return True
    return False


def narrow(
    desc: ObjectDescription,
    plain: Callable[[ObjectDescription], list[Match]],
    frame: Frame,
    limits: Mapping[str, float],
) -> list[Match]:
    """The objects matching ``desc``: ``plain`` matches of its description, kept where each relation holds
    with some distinct referents (themselves resolved the same way)."""
    found = plain(desc.plain)
    for rel in desc.where:
        groups = [narrow(r, plain, frame, limits) for r in rel.referents]
        found = [(o, c) for o, c in found if _related(rel.comparator, o, c, groups, frame, limits)]
    return found


class SpatialFluent:
    """A spatial atom in one episode: its subject and referents, resolved at reset; called after each step
    with where every object is now."""

    def __init__(
        self,
        desc: ObjectDescription,
        plain: Callable[[ObjectDescription], list[Match]],
        frame: Frame,
        limits: Mapping[str, float],
    ):
        self.frame, self.limits = frame, limits
        self.subjects = [o for o, _ in plain(desc.plain)]
        self.relations = [
            (rel.comparator, [[o for o, _ in narrow(r, plain, frame, limits)] for r in rel.referents])
            for rel in desc.where
        ]

    def __call__(self, where: Callable[[Any], Cell | None]) -> bool:
        for subject in self.subjects:
            cell = where(subject)
            if cell is None:
                continue
            if all(
                _related(
                    comparator, subject, cell, [_placed(g, where) for g in groups], self.frame, self.limits
                )
                for comparator, groups in self.relations
            ):
                return True
        return False


def _placed(objects: Sequence[Any], where: Callable[[Any], Cell | None]) -> list[Match]:
    return [(o, c) for o in objects if (c := where(o)) is not None]
