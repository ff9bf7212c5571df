"""Domain vocabularies: the propositions a translator may ground English into.

A plain domain is a mapping from each proposition to its English names (``red_room: ["red room"]``).
An object domain is parametric: a proposition is a predicate applied to object descriptions
(``at_red_ball``, ``put_red_ball_next_to_blue_key``), so it is described by its colours, types,
locations and predicate templates rather than by a list.

Both say how a proposition reads in English (:meth:`Vocabulary.describe`), which is how a DFA's subgoals
are explained to a person (:func:`rbplatform.logic.render.explain`):

>>> rooms = Vocabulary.from_mapping({"red_room": "red room"}, english={"red_room": "be in the red room"})
>>> rooms.describe("red_room"), rooms.describe("blue_room")
('be in the red room', 'make blue room true')
"""

from __future__ import annotations

import difflib
import json
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import permutations
from pathlib import Path

from rbplatform.errors import RbpError
from rbplatform.logic.descriptors import Descriptor
from rbplatform.logic.descriptors import read as read_descriptor_atom

ATOM_RE = re.compile(r"[a-z][a-z0-9_]*")
SPATIAL = "spatial"
"""The predicate of a spatial atom (``agent::isbetween(door,door)``): its subject stands where it says."""


class UnknownAtomError(RbpError):
    """A proposition that the domain cannot ground."""

    def __init__(
        self,
        atom: str,
        suggestions: Iterable[str] = (),
        domain: str = "the domain",
        reason: str | None = None,
    ):
        self.atom = atom
        self.suggestions = tuple(suggestions)
        hint = f"; did you mean {', '.join(self.suggestions)}?" if self.suggestions else ""
        super().__init__(f"unknown fluent {atom!r} in {domain}" + (f": {reason}" if reason else hint))


def words_of(atom: str) -> str:
    """The English words of a proposition name: ``red_room`` -> ``red room``."""
    return atom.replace("_", " ")


@dataclass(frozen=True)
class Vocabulary:
    """A plain domain: every proposition with its English names, best name first."""

    propositions: Mapping[str, tuple[str, ...]]
    name: str = "domain"
    english: Mapping[str, str] = field(default_factory=dict)  # atom -> predicate ("be in the red room")

    def __post_init__(self) -> None:
        for atom in self.propositions:
            if not ATOM_RE.fullmatch(atom):
                raise RbpError(f"proposition {atom!r} in {self.name} is not a valid atom ([a-z][a-z0-9_]*)")

    @classmethod
    def from_mapping(
        cls,
        mapping: Mapping[str, str | Iterable[str]],
        name: str = "domain",
        english: Mapping[str, str] | None = None,
    ) -> Vocabulary:
        """``{"red_room": "red room", "landmark_1": ["landmark 1", "first landmark"]}``."""
        props = {a: (n,) if isinstance(n, str) else tuple(n) for a, n in mapping.items()}
        return cls(props, name, dict(english or {}))

    @classmethod
    def from_atoms(
        cls, atoms: Iterable[str], name: str = "domain", english: Mapping[str, str] | None = None
    ) -> Vocabulary:
        """Each atom named by its own words (``red_room`` -> "red room")."""
        return cls({a: (words_of(a),) for a in sorted(set(atoms))}, name, dict(english or {}))

    @classmethod
    def from_file(cls, path: str | Path) -> Vocabulary:
        """A JSON object mapping each proposition to its English name or list of names."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise RbpError(f"cannot read vocabulary {path}: {exc}") from exc
        if not isinstance(data, dict):
            raise RbpError(f"vocabulary {path} must be a JSON object mapping propositions to names")
        return cls.from_mapping(data, name=str(path))

    def __contains__(self, atom: object) -> bool:
        return atom in self.propositions

    def suggest(self, atom: str, n: int = 3) -> list[str]:
        """The domain's propositions nearest to ``atom`` (for "did you mean" messages)."""
        return difflib.get_close_matches(atom, list(self.propositions), n=n, cutoff=0.5)

    def describe(self, atom: str) -> str:
        """``atom`` as an English predicate ("be in the red room"), to follow "I should" or "not"."""
        if atom in self.english:
            return self.english[atom]
        names = self.propositions.get(atom)
        return f"make {names[0] if names else words_of(atom)} true"

    def check(self, atoms: Iterable[str]) -> None:
        """Raise :class:`UnknownAtomError` for the first atom not in the domain."""
        for atom in atoms:
            if atom not in self:
                reason = self.unreadable(atom)
                raise UnknownAtomError(atom, () if reason else self.suggest(atom), self.name, reason)

    def unreadable(self, atom: str) -> str | None:
        """Why ``atom`` names nothing here, when more can be said than "unknown" (object domains)."""
        return None


@dataclass(frozen=True)
class Relation:
    """A spatial comparator and its referents, narrowing an object description (``::isleftof(red_door)``)."""

    comparator: str
    referents: tuple[ObjectDescription, ...]

    @property
    def token(self) -> str:
        return f"::{self.comparator}({','.join(r.token for r in self.referents)})"


@dataclass(frozen=True)
class ObjectDescription:
    """``[<color>_]<type>[_<loc>]``, as in BabyAI's ObjDesc, narrowed by spatial relations (``where``).

    ``ObjectDescription("key", where=(Relation("isleftof", (ObjectDescription("door", "red"),)),))`` is
    ``key::isleftof(red_door)``, "the key to the left of the red door" (:mod:`rbplatform.logic.descriptors`).
    """

    type: str
    color: str | None = None
    loc: str | None = None
    where: tuple[Relation, ...] = ()

    @property
    def token(self) -> str:
        base = "_".join(p for p in (self.color, self.type, self.loc) if p)
        return base + "".join(r.token for r in self.where)

    @property
    def plain(self) -> ObjectDescription:
        """The description without its relations."""
        return ObjectDescription(self.type, self.color, self.loc) if self.where else self

    def __str__(self) -> str:
        return self.token

    def english(self, locations: Mapping[str, str] | None = None) -> str:
        """``the red ball on the left`` (``locations`` phrases each location word), ``the key to the left of
        the red door``."""
        where = (locations or {}).get(self.loc, self.loc) if self.loc else None
        base = " ".join(p for p in ("the", self.color, self.type, where) if p)
        relations = [_relation_english(r, locations) for r in self.where]
        return " ".join([base, " and ".join(relations)]) if relations else base


def _relation_english(relation: Relation, locations: Mapping[str, str] | None) -> str:
    """``between the two doors`` (one description twice), ``to the left of the red door``."""
    from rbplatform.spatial import ENGLISH

    first, *rest = relation.referents
    if relation.comparator == "isbetween" and rest == [first] and not first.where and not first.loc:
        plural = first.type + ("es" if first.type.endswith(("s", "x")) else "s")
        return " ".join(p for p in ("between the two", first.color, plural) if p)
    return ENGLISH[relation.comparator].format(*(x.english(locations) for x in relation.referents))


@dataclass(frozen=True)
class ObjectVocabulary(Vocabulary):
    """A parametric object domain: predicates over object descriptions.

    ``templates`` maps a predicate to its atom pattern (``{"at": "at_{0}", "next_to": "{0}_next_to_{1}"}``);
    ``phrases`` maps a predicate to the English verbs that denote it (for translators);
    ``predicate_english`` to the predicate it states (``{"at": "be at {0}"}``, for explanations) and
    ``location_english`` a location word to its phrase (``{"left": "on the left"}``).

    >>> v = ObjectVocabulary(colors=("red",), types=("ball", "box"), locations=("left",),
    ...                      templates={"at": "at_{0}", "next_to": "{0}_next_to_{1}"},
    ...                      predicate_english={"next_to": "have {0} next to {1}"},
    ...                      location_english={"left": "on the left"})
    >>> predicate, (first, second) = v.parse("red_ball_left_next_to_box")
    >>> predicate, first.token, second.token
    ('next_to', 'red_ball_left', 'box')
    >>> v.describe("red_ball_left_next_to_box"), v.describe("at_box")
    ('have the red ball on the left next to the box', 'make at box true')
    """

    propositions: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    name: str = "objects"
    colors: tuple[str, ...] = ()
    types: tuple[str, ...] = ()
    locations: tuple[str, ...] = ()
    templates: Mapping[str, str] = field(default_factory=dict)
    phrases: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    predicate_english: Mapping[str, str] = field(default_factory=dict)
    location_english: Mapping[str, str] = field(default_factory=dict)
    comparators: tuple[str, ...] = ()  # the spatial comparators the domain grounds (descriptor atoms)
    agent: str | None = None  # the word naming the agent in descriptors (``agent::isnextto(door)``)

    def atom(self, predicate: str, *objects: ObjectDescription) -> str:
        """The proposition of ``predicate`` applied to ``objects``: ``at_red_ball``; a description with
        relations makes a skill atom (``at[key::isnextto(box)]``), :data:`SPATIAL` a spatial atom."""
        if predicate == SPATIAL:
            return objects[0].token
        if any(o.where for o in objects):
            if predicate not in self.templates:
                self.atom(predicate)  # the unknown-predicate error
            return f"{predicate}[{','.join(o.token for o in objects)}]"
        try:
            template = self.templates[predicate]
        except KeyError:
            raise RbpError(
                f"unknown predicate {predicate!r} in {self.name} (known: {', '.join(sorted(self.templates))})"
            ) from None
        return template.format(*(o.token for o in objects))

    def parse_description(self, token: str) -> ObjectDescription | None:
        """``red_ball_left`` -> ObjectDescription('ball', 'red', 'left'); None if it is not one."""
        parts = token.split("_")
        color = parts.pop(0) if parts and parts[0] in self.colors else None
        loc = parts.pop() if len(parts) > 1 and parts[-1] in self.locations else None
        if len(parts) == 1 and parts[0] in self.types:
            return ObjectDescription(parts[0], color, loc)
        return None

    def description(self, token: str) -> ObjectDescription | None:
        """The description a token spells, relations included (``key::isleftof(red_door)``), or None."""
        if "::" not in token:
            return self.parse_description(token)
        parsed = self._parse_descriptor_atom(token)
        return parsed[1][0] if parsed is not None else None

    def parse(self, atom: str) -> tuple[str, tuple[ObjectDescription, ...]] | None:
        """``atom`` as (predicate, object descriptions) by the first template that reads it, else None.

        A descriptor atom (``at[key::isleftof(red_door)]``, ``agent::isbetween(door,door)``) reads as its
        skill, or :data:`SPATIAL`, applied to descriptions with relations, in a domain with ``comparators``.
        """
        if "[" in atom or "::" in atom:
            return self._parse_descriptor_atom(atom)
        for predicate, template in self.templates.items():
            objects = _fill(template, atom, self.parse_description)
            if objects is not None:
                return predicate, objects
        return None

    def unreadable(self, atom: str) -> str | None:
        """Why the descriptor atom ``atom`` names nothing in this domain (the first part it cannot read), or
        None for an atom it reads or one that is no descriptor atom."""
        from rbplatform.logic.parser import FormulaSyntaxError

        try:
            parsed = read_descriptor_atom(atom)
        except FormulaSyntaxError as exc:
            return exc.problem
        if parsed is None or self.parse(atom) is not None:
            return None
        if not self.comparators:
            return f"{self.name} has no spatial comparators, so no descriptor atoms"
        if parsed.skill is not None:
            template = self.templates.get(parsed.skill)
            if template is None:
                known = ", ".join(self.templates)
                return f"{parsed.skill!r} is not a predicate of {self.name} (predicates: {known})"
            slots = len(_SLOT.findall(template))
            if slots != len(parsed.args):
                return f"{parsed.skill} takes {slots} description(s), not {len(parsed.args)}"
        for descriptor in parsed.args:
            for word in descriptor.words:
                if word == self.agent:
                    continue
                if self.parse_description(word) is None:
                    return (
                        f"{word!r} is not an object of {self.name} "
                        f"([colour_]type[_location]; types: {', '.join(self.types)})"
                    )
        if any(d.head == self.agent for d in parsed.args) and parsed.skill is not None:
            return f"{self.agent!r} is the agent: a spatial atom's subject or a referent, no skill's argument"
        unknown = {c.comparator for d in parsed.args for c in _constraints(d)} - set(self.comparators)
        return f"{self.name} has no comparator {', '.join(sorted(unknown))}" if unknown else None

    def _parse_descriptor_atom(self, atom: str) -> tuple[str, tuple[ObjectDescription, ...]] | None:
        from rbplatform.logic.parser import FormulaSyntaxError

        if not self.comparators:
            return None
        try:
            parsed = read_descriptor_atom(atom)
        except FormulaSyntaxError:
            return None
        if parsed is None:
            return None
        if parsed.skill is None:
            subject = self.read_descriptor(parsed.args[0], agent=True)
            return None if subject is None else (SPATIAL, (subject,))
        template = self.templates.get(parsed.skill)
        if template is None or len(_SLOT.findall(template)) != len(parsed.args):
            return None
        objects = tuple(self.read_descriptor(d) for d in parsed.args)
        return None if None in objects else (parsed.skill, objects)

    def read_descriptor(self, descriptor: Descriptor, agent: bool = False) -> ObjectDescription | None:
        """The description a descriptor names in this domain, or None (an unknown word or comparator;
        the agent's word only where ``agent``: a spatial atom's subject, or a referent)."""
        if descriptor.head == self.agent and agent:
            base: ObjectDescription | None = ObjectDescription(descriptor.head)
        else:
            base = self.parse_description(descriptor.head)
        if base is None:
            return None
        relations = []
        for c in descriptor.constraints:
            referents = tuple(self.read_descriptor(r, agent=True) for r in c.args)
            if c.comparator not in self.comparators or None in referents:
                return None
            relations.append(Relation(c.comparator, referents))
        return ObjectDescription(base.type, base.color, base.loc, tuple(relations))

    def __contains__(self, atom: object) -> bool:
        if not isinstance(atom, str):
            return False
        return atom in self.propositions or self.parse(atom) is not None

    def describe(self, atom: str) -> str:
        """``at_red_ball`` -> "be at the red ball", through ``predicate_english``."""
        parsed = None if atom in self.english else self.parse(atom)
        if parsed is not None and parsed[0] == SPATIAL:
            (subject,) = parsed[1]
            if subject.type == self.agent:
                return "be " + subject.english(self.location_english).removeprefix(f"the {self.agent} ")
            return "have " + subject.english(self.location_english)
        if parsed is None or parsed[0] not in self.predicate_english:
            return super().describe(atom)
        predicate, objects = parsed
        return self.predicate_english[predicate].format(*(o.english(self.location_english) for o in objects))

    def descriptions_in(self, words: Sequence[str]) -> list[str]:
        """The object descriptions a run of words (nearly) spells: ``red bal`` -> ``red_ball``."""
        known = (*self.colors, *self.types, *self.locations)
        fixed = [
            w if w in known else next(iter(difflib.get_close_matches(w, known, 1, 0.75)), w) for w in words
        ]
        found = []
        for i, w in enumerate(fixed):
            if w in self.types:
                color = fixed[i - 1] if i > 0 and fixed[i - 1] in self.colors else None
                loc = fixed[i + 1] if i + 1 < len(fixed) and fixed[i + 1] in self.locations else None
                found.append(ObjectDescription(w, color, loc).token)
        return found

    def suggest(self, atom: str, n: int = 3) -> list[str]:
        """The valid atoms nearest to ``atom``: the templates filled with the descriptions it mentions."""
        descs = self.descriptions_in(atom.split("_")) or list(self.types)
        candidates = set(self.propositions)
        for template in self.templates.values():
            if "{1}" in template:
                candidates.update(template.format(a, b) for a, b in permutations(descs, 2))
            else:
                candidates.update(template.format(d) for d in descs)
        return difflib.get_close_matches(atom, sorted(candidates), n, cutoff=0.0)


_SLOT = re.compile(r"\{(\d)\}")


def _constraints(descriptor: Descriptor):
    for c in descriptor.constraints:
        yield c
        for arg in c.args:
            yield from _constraints(arg)


def _fill(template: str, atom: str, read: Callable[[str], ObjectDescription | None]):
    """The objects that fill ``template``'s slots to spell ``atom`` (every split is tried), or None."""
    pieces = _SLOT.split(template)  # literal, slot, literal, slot, ..., literal
    literals, slots = pieces[0::2], [int(i) for i in pieces[1::2]]

    def match(pos: int, k: int, found: tuple[ObjectDescription, ...]):
        if k == len(slots):
            return found if pos == len(atom) else None
        after = literals[k + 1]
        if k + 1 == len(slots):  # the last slot runs up to the template's trailing literal
            ends = [len(atom) - len(after)] if atom.endswith(after) else []
        else:
            ends = [i for i in range(pos + 1, len(atom)) if atom.startswith(after, i)]
        for end in ends:
            obj = read(atom[pos:end]) if end > pos else None
            if obj is not None and (rest := match(end + len(after), k + 1, (*found, obj))) is not None:
                return rest
        return None

    if not atom.startswith(literals[0]) or not slots:
        return None
    objects = match(len(literals[0]), 0, ())
    if objects is None:
        return None
    return tuple(objects[slots.index(i)] for i in range(len(slots)))
