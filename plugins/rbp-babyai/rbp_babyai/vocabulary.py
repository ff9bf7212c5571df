"""The BabyAI domain: object descriptions, fluent templates, and parsing an atom into its parts.

An atom is a predicate applied to one or two object descriptions ``[<color>_]<type>[_<loc>]``
(``at_red_ball``, ``put_key_left_next_to_blue_door``). See ``docs/fluents.md`` for what each one means.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache

from rbplatform.vocabulary import ObjectDescription, ObjectVocabulary, UnknownAtomError

COLORS = ("red", "green", "blue", "purple", "yellow", "grey")
TYPES = ("ball", "box", "key", "door", "object")
LOCATIONS = ("left", "right", "front", "behind")

# predicate -> atom template; state fluents first, then event fluents
TEMPLATES = {
    "at": "at_{0}",
    "carrying": "carrying_{0}",
    "open": "open_{0}",
    "next_to": "{0}_next_to_{1}",
    "picked_up": "picked_up_{0}",
    "opened": "opened_{0}",
    "put_next_to": "put_{0}_next_to_{1}",
}
EVENT_PREDICATES = frozenset({"picked_up", "opened", "put_next_to"})

PHRASES = {
    "at": ("go to", "reach", "get to", "be at", "face"),
    "carrying": ("carry", "hold", "have", "keep"),
    "open": ("be open", "is open", "stay open", "keep open"),
    "next_to": ("be next to", "is next to", "beside"),
    "picked_up": ("pick up", "grab", "take", "collect"),
    "opened": ("open", "unlock"),
    "put_next_to": ("put", "place", "drop", "move", "bring"),
}

VOCABULARY = ObjectVocabulary(
    name="babyai",
    colors=COLORS,
    types=TYPES,
    locations=LOCATIONS,
    templates=TEMPLATES,
    phrases=PHRASES,
)


@dataclass(frozen=True)
class Atom:
    """A parsed atom: its predicate and the descriptions it applies to."""

    name: str
    predicate: str
    objects: tuple[ObjectDescription, ...]


def _template_regex(template: str) -> re.Pattern[str]:
    pattern = re.escape(template).replace(r"\{0\}", "(?P<a>[a-z_]+)").replace(r"\{1\}", "(?P<b>[a-z_]+)")
    return re.compile(pattern)


_PATTERNS = {pred: _template_regex(t) for pred, t in TEMPLATES.items()}


def _split_pair(text: str) -> list[tuple[str, str]]:
    """Every way to read ``text`` as ``<d1>_next_to_<d2>``."""
    parts = text.split("_next_to_")
    return [("_next_to_".join(parts[:i]), "_next_to_".join(parts[i:])) for i in range(1, len(parts))]


@cache
def parse_atom(atom: str) -> Atom:
    """Parse ``atom``; raise :class:`UnknownAtomError` (with the nearest valid atoms) if it is not one."""
    describe = VOCABULARY.parse_description
    readings: list[Atom] = []
    for predicate, pattern in _PATTERNS.items():
        if predicate in ("next_to", "put_next_to"):
            body = atom.removeprefix("put_") if predicate == "put_next_to" else atom
            if predicate == "put_next_to" and not atom.startswith("put_"):
                continue
            for left, right in _split_pair(body):
                a, b = describe(left), describe(right)
                if a and b:
                    readings.append(Atom(atom, predicate, (a, b)))
        else:
            m = pattern.fullmatch(atom)
            if m and (d := describe(m.group("a"))):
                readings.append(Atom(atom, predicate, (d,)))
    if not readings:
        raise UnknownAtomError(atom, suggestions(atom), VOCABULARY.name)
    # "put_x_next_to_y" could also read as "<put_x>_next_to_<y>" only if "put_x" were a description.
    return readings[0]


def suggestions(atom: str, n: int = 3) -> list[str]:
    """The valid atoms nearest to ``atom`` (see :meth:`ObjectVocabulary.suggest`)."""
    return VOCABULARY.suggest(atom, n)


def atom_name(predicate: str, *objects: ObjectDescription) -> str:
    """The atom of ``predicate`` applied to ``objects`` (``atom_name("at", ObjectDescription("ball"))``)."""
    return VOCABULARY.atom(predicate, *objects)
