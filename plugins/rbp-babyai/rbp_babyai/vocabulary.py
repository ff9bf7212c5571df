"""The BabyAI domain: object descriptions, fluent templates, and parsing an atom into its parts.

An atom is a predicate applied to one or two object descriptions ``[<color>_]<type>[_<loc>]``
(``at_red_ball``, ``put_key_left_next_to_blue_door``). See ``docs/fluents.md`` for what each one means.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from rbplatform.logic.descriptors import COMPARATORS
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

# how each predicate reads in English, after "I should" (explanations of a DFA's subgoals)
PREDICATE_ENGLISH = {
    "at": "be at {0}",
    "carrying": "be carrying {0}",
    "open": "have {0} open",
    "next_to": "have {0} next to {1}",
    "picked_up": "have picked up {0}",
    "opened": "have opened {0}",
    "put_next_to": "have put {0} next to {1}",
}
LOCATION_ENGLISH = {"left": "on the left", "right": "on the right", "front": "in front", "behind": "behind"}

VOCABULARY = ObjectVocabulary(
    name="babyai",
    colors=COLORS,
    types=TYPES,
    locations=LOCATIONS,
    templates=TEMPLATES,
    phrases=PHRASES,
    predicate_english=PREDICATE_ENGLISH,
    location_english=LOCATION_ENGLISH,
    comparators=tuple(COMPARATORS),
    agent="agent",
)


@dataclass(frozen=True)
class Atom:
    """A parsed atom: its predicate and the descriptions it applies to."""

    name: str
    predicate: str
    objects: tuple[ObjectDescription, ...]


@cache
def parse_atom(atom: str) -> Atom:
    """Parse ``atom``; raise :class:`UnknownAtomError` (with the nearest valid atoms) if it is not one."""
    parsed = VOCABULARY.parse(atom)
    if parsed is None:
        reason = VOCABULARY.unreadable(atom)
        raise UnknownAtomError(atom, () if reason else suggestions(atom), VOCABULARY.name, reason)
    return Atom(atom, *parsed)


def suggestions(atom: str, n: int = 3) -> list[str]:
    """The valid atoms nearest to ``atom`` (see :meth:`ObjectVocabulary.suggest`)."""
    return VOCABULARY.suggest(atom, n)


def atom_name(predicate: str, *objects: ObjectDescription) -> str:
    """The atom of ``predicate`` applied to ``objects`` (``atom_name("at", ObjectDescription("ball"))``)."""
    return VOCABULARY.atom(predicate, *objects)
