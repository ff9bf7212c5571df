"""Domain vocabularies: the propositions a translator may ground English into.

A plain domain is a mapping from each proposition to its English names (``red_room: ["red room"]``).
An object domain (BabyAI) is parametric: a proposition is a predicate applied to object descriptions
(``at_red_ball``, ``put_red_ball_next_to_blue_key``), so it is described by its colours, types,
locations and predicate templates rather than by a list.
"""

from __future__ import annotations

import difflib
import json
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import permutations
from pathlib import Path

from rbplatform.errors import RbpError

ATOM_RE = re.compile(r"[a-z][a-z0-9_]*")


class UnknownAtomError(RbpError):
    """A proposition that the domain cannot ground."""

    def __init__(self, atom: str, suggestions: Iterable[str] = (), domain: str = "the domain"):
        self.atom = atom
        self.suggestions = tuple(suggestions)
        hint = f"; did you mean {', '.join(self.suggestions)}?" if self.suggestions else ""
        super().__init__(f"unknown fluent {atom!r} in {domain}{hint}")


def words_of(atom: str) -> str:
    """The English words of a proposition name: ``red_room`` -> ``red room``."""
    return atom.replace("_", " ")


@dataclass(frozen=True)
class Vocabulary:
    """A plain domain: every proposition with its English names, best name first."""

    propositions: Mapping[str, tuple[str, ...]]
    name: str = "domain"

    def __post_init__(self) -> None:
        for atom in self.propositions:
            if not ATOM_RE.fullmatch(atom):
                raise RbpError(f"proposition {atom!r} in {self.name} is not a valid atom ([a-z][a-z0-9_]*)")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, str | Iterable[str]], name: str = "domain") -> Vocabulary:
        """``{"red_room": "red room", "landmark_1": ["landmark 1", "first landmark"]}``."""
        props = {a: (n,) if isinstance(n, str) else tuple(n) for a, n in mapping.items()}
        return cls(props, name)

    @classmethod
    def from_atoms(cls, atoms: Iterable[str], name: str = "domain") -> Vocabulary:
        """Each atom named by its own words (``red_room`` -> "red room")."""
        return cls({a: (words_of(a),) for a in sorted(set(atoms))}, name)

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

    def check(self, atoms: Iterable[str]) -> None:
        """Raise :class:`UnknownAtomError` for the first atom not in the domain."""
        for atom in atoms:
            if atom not in self:
                raise UnknownAtomError(atom, self.suggest(atom), self.name)


@dataclass(frozen=True)
class ObjectDescription:
    """``[<color>_]<type>[_<loc>]``, as in BabyAI's ObjDesc."""

    type: str
    color: str | None = None
    loc: str | None = None

    @property
    def token(self) -> str:
        return "_".join(p for p in (self.color, self.type, self.loc) if p)

    def __str__(self) -> str:
        return self.token


@dataclass(frozen=True)
class ObjectVocabulary(Vocabulary):
    """A parametric object domain: predicates over object descriptions.

    ``templates`` maps a predicate to its atom pattern (``{"at": "at_{0}", "next_to": "{0}_next_to_{1}"}``);
    ``phrases`` maps a predicate to the English verbs that denote it (for translators).
    """

    propositions: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    name: str = "objects"
    colors: tuple[str, ...] = ()
    types: tuple[str, ...] = ()
    locations: tuple[str, ...] = ()
    templates: Mapping[str, str] = field(default_factory=dict)
    phrases: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    def atom(self, predicate: str, *objects: ObjectDescription) -> str:
        """The proposition of ``predicate`` applied to ``objects``."""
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

    def __contains__(self, atom: object) -> bool:
        if not isinstance(atom, str):
            return False
        if atom in self.propositions:
            return True
        for template in self.templates.values():
            pattern = re.escape(template).replace(r"\{0\}", "(?P<a>[a-z_]+?)")
            pattern = pattern.replace(r"\{1\}", "(?P<b>[a-z_]+?)")
            m = re.fullmatch(pattern, atom)
            if m and all(self.parse_description(v) for v in m.groupdict().values()):
                return True
        return False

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
