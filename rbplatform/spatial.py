"""LIMP's eight spatial comparators, over positions in a viewer's frame of reference.

A descriptor ``key::isleftof(red_door)`` (:mod:`rbplatform.logic.descriptors`) keeps the keys that stand
left of some red door; whether one position is left of another is decided here, the same for every domain.
Positions are :class:`Point` s in a *relative* frame — the one the speaker of the instruction looks from:
``forward`` grows away from the viewer, ``left`` to the viewer's left, ``up`` upwards. A domain maps its own
coordinates into that frame (BabyAI: the agent's pose at the start of the episode, ``docs/fluents.md``).

With ``t`` the comparator's threshold (:data:`DEFAULT_THRESHOLDS`, in the domain's length unit), ``a`` the
subject and ``b``, ``c`` its referents (after LIMP's supplement, Listing 5):

========================  ====================================================================================
``a::isleftof(b)``        ``a.left >= b.left + t``              ``isrightof``: ``a.left <= b.left - t``
``a::isinfrontof(b)``     ``a.forward <= b.forward - t``        ``isbehind``: ``a.forward >= b.forward + t``
                          (nearer the viewer than ``b``)
``a::isabove(b)``         ``a.up >= b.up + t``                  ``isbelow``: ``a.up <= b.up - t``
``a::isnextto(b)``        ``|a - b| < t``
``a::isbetween(b, c)``    ``a`` projects strictly inside the segment ``b``–``c`` and lies within ``t`` of it
========================  ====================================================================================

>>> holds("isleftof", Point(2, 1), [Point(2, -1)])
True
>>> ends = [Point(0, 0), Point(3, 0)]
>>> holds("isbetween", Point(1, 0), ends), holds("isbetween", Point(4, 0), ends)
(True, False)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import NamedTuple

from rbplatform.errors import RbpError
from rbplatform.logic.descriptors import COMPARATORS

DEFAULT_THRESHOLDS: dict[str, float] = {
    "isbetween": 1.0,
    "isabove": 1.0,
    "isbelow": 1.0,
    "isleftof": 1.0,
    "isrightof": 1.0,
    "isnextto": 1.5,
    "isinfrontof": 1.0,
    "isbehind": 1.0,
}

# how each comparator reads in English after its subject ("the key" + "to the left of the red door")
ENGLISH: dict[str, str] = {
    "isbetween": "between {0} and {1}",
    "isabove": "above {0}",
    "isbelow": "below {0}",
    "isleftof": "to the left of {0}",
    "isrightof": "to the right of {0}",
    "isnextto": "next to {0}",
    "isinfrontof": "in front of {0}",
    "isbehind": "behind {0}",
}


# how English says each comparator before its referents, for translators; "next to" is left out: it is as
# often a state of the domain (BabyAI's next_to) as a referent's relation, and each translator reads it so
PHRASES: dict[str, tuple[str, ...]] = {
    "isleftof": ("to the left of", "on the left of", "to the left side of", "on the left side of", "left of"),
    "isrightof": (
        "to the right of",
        "on the right of",
        "to the right side of",
        "on the right side of",
        "right of",
    ),
    "isinfrontof": ("in front of", "just in front of"),
    "isbehind": ("behind", "in back of", "at the back of", "just behind"),
    "isabove": ("above", "over"),
    "isbelow": ("below", "under", "beneath", "underneath"),
    "isbetween": ("between", "in between"),
}
# words that may come between a thing and the relation describing it ("the box that is behind the ball")
INTRODUCERS: tuple[str, ...] = ("that is located", "which is located", "that is", "which is", "located")


class Point(NamedTuple):
    """A position in the viewer's frame: ``forward`` away from the viewer, ``left``, ``up``."""

    forward: float
    left: float
    up: float = 0.0


def thresholds(overrides: Mapping[str, float] | None = None) -> dict[str, float]:
    """:data:`DEFAULT_THRESHOLDS` with ``overrides``; an unknown comparator or a value < 0 is an error."""
    out = dict(DEFAULT_THRESHOLDS)
    for name, value in (overrides or {}).items():
        if name not in COMPARATORS:
            raise RbpError(
                f"threshold for unknown comparator {name!r}; the comparators are {', '.join(COMPARATORS)}"
            )
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
            raise RbpError(f"threshold {name}={value!r}: expected a number >= 0")
        out[name] = float(value)
    return out


def holds(
    comparator: str, subject: Point, referents: Sequence[Point], limits: Mapping[str, float] | None = None
) -> bool:
    """Whether ``subject`` stands where ``comparator`` says relative to ``referents`` (see the module doc)."""
    t = (limits or DEFAULT_THRESHOLDS)[comparator]
    a = subject
    b = referents[0]
    if comparator == "isleftof":
        return a.left >= b.left + t
    if comparator == "isrightof":
        return a.left <= b.left - t
    if comparator == "isinfrontof":
        return a.forward <= b.forward - t
    if comparator == "isbehind":
        return a.forward >= b.forward + t
    if comparator == "isabove":
        return a.up >= b.up + t
    if comparator == "isbelow":
        return a.up <= b.up - t
    if comparator == "isnextto":
        return math.dist(a, b) < t
    if comparator == "isbetween":
        return _between(a, b, referents[1], t)
    raise RbpError(f"unknown comparator {comparator!r}; the comparators are {', '.join(COMPARATORS)}")


def _between(a: Point, b: Point, c: Point, t: float) -> bool:
    seg = [ci - bi for bi, ci in zip(b, c, strict=True)]
    length2 = sum(x * x for x in seg)
    if length2 == 0:
        return False
    s = sum((ai - bi) * x for ai, bi, x in zip(a, b, seg, strict=True)) / length2
    if not 0 < s < 1:
        return False
    foot = [bi + s * x for bi, x in zip(b, seg, strict=True)]
    return math.dist(a, foot) <= t
