"""Loading the lexicon data file: the signature, the entries (type-checked against their categories), the
unary type-changing rules, and the selectional restrictions pronouns are resolved with."""

from __future__ import annotations

import re
from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from rbp_lambda.categories import Category, parse_category, semantic_type
from rbp_lambda.terms import Arrow, Term, Type, TypeMismatch, type_of
from rbp_lambda.termsyntax import parse_term, parse_type

TOKEN_RE = re.compile(r"[a-z0-9]+(?:'[a-z]+)?|n't|[,;.!?]")
BOUNDARIES = frozenset(",;")


class LexiconError(ValueError):
    """A lexicon file that is malformed or whose terms do not have their categories' types."""


def tokenize(text: str) -> list[tuple[str, int, int]]:
    """Lower-cased words and punctuation with their character spans."""
    return [(m.group(0), m.start(), m.end()) for m in TOKEN_RE.finditer(text.lower())]


@dataclass(frozen=True)
class Entry:
    """One phrasing of one lexical entry."""

    words: tuple[str, ...]
    category: Category
    sem: Term
    weight: float = 1.0
    kind: str | None = None
    penalize_args: Mapping[str, float] = field(default_factory=dict)
    anaphora_bonus: float = 1.0
    pronoun: bool = False

    @property
    def phrase(self) -> str:
        return " ".join(self.words)


@dataclass(frozen=True)
class Unary:
    """A type-changing rule ``from => to`` with its semantics (e.g. an achievement becomes a task)."""

    name: str
    source: Category
    target: Category
    sem: Term
    weight: float = 1.0
    kind: str | None = None


@dataclass
class Lexicon:
    signature: dict[str, Type]
    entries: list[Entry]
    unary: list[Unary]
    selection: dict[str, list[str]]
    classes: dict[str, frozenset[str]]  # object types, or the predicates a referent was an argument of
    plain_names: dict[str, list[str]]
    ignore: frozenset[str]
    nouns: frozenset[str] = frozenset()
    modifiers: dict[str, str] = field(default_factory=dict)
    pronouns: dict[str, str] = field(default_factory=dict)
    definitions: dict[str, Term] = field(default_factory=dict)
    role_classes: frozenset[str] = frozenset()
    by_first_word: dict[str, list[Entry]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        index: dict[str, list[Entry]] = defaultdict(list)
        for entry in self.entries:
            index[entry.words[0]].append(entry)
        self.by_first_word = dict(index)

    @property
    def words(self) -> frozenset[str]:
        return frozenset(w for e in self.entries for w in e.words)

    def compatible(self, predicate: str, position: int, noun: str, roles: frozenset[str]) -> bool:
        """Whether an object of type ``noun``, so far an argument of ``roles``, fits ``predicate``'s slot."""
        wanted = self.selection.get(predicate, ["any"])
        cls = wanted[position] if position < len(wanted) else "any"
        if cls == "any":
            return True
        members = self.classes.get(cls, frozenset())
        return bool(members & roles) if cls in self.role_classes else noun in members


def _typed(text: str, cat_text: str, signature: Mapping[str, Type], where: str) -> tuple[Category, Term]:
    try:
        cat = parse_category(cat_text)
        term = parse_term(text, signature)
        actual = type_of(term)
    except (ValueError, TypeMismatch) as exc:
        raise LexiconError(f"{where}: {exc}") from None
    if actual != semantic_type(cat):
        raise LexiconError(
            f"{where}: {text} has type {actual}, but category {cat} needs {semantic_type(cat)}"
        )
    return cat, term


def load_lexicon(data: Mapping[str, Any], name: str = "lexicon") -> Lexicon:
    """Build a :class:`Lexicon` from the parsed data file, checking every term's type."""
    try:
        signature = {str(k): parse_type(str(v)) for k, v in data["constants"].items()}
    except (KeyError, AttributeError, ValueError) as exc:
        raise LexiconError(f"{name}: bad constants section: {exc}") from None
    entries = []
    for i, raw in enumerate(data.get("entries", [])):
        where = f"{name} entry {i + 1} ({raw.get('words')!r})"
        cat, term = _typed(str(raw["sem"]), str(raw["cat"]), signature, where)
        for phrasing in str(raw["words"]).split("|"):
            words = tuple(tok for tok, _, _ in tokenize(phrasing))
            if not words:
                raise LexiconError(f"{where}: empty phrasing")
            entries.append(
                Entry(
                    words,
                    cat,
                    term,
                    float(raw.get("weight", 1.0)),
                    raw.get("kind"),
                    dict(raw.get("penalize_args", {})),
                    float(raw.get("anaphora_bonus", 1.0)),
                    bool(raw.get("pronoun", False)),
                )
            )
    unary = []
    for raw in data.get("unary", []):
        where = f"{name} unary rule {raw.get('name')!r}"
        try:
            source, target = parse_category(str(raw["from"])), parse_category(str(raw["to"]))
            term = parse_term(str(raw["sem"]), signature)
            actual = type_of(term)
        except (ValueError, TypeMismatch) as exc:
            raise LexiconError(f"{where}: {exc}") from None
        if actual != Arrow(semantic_type(source), semantic_type(target)):
            raise LexiconError(f"{where}: {raw['sem']} has type {actual}, not {source} -> {target}")
        unary.append(Unary(raw["name"], source, target, term, float(raw.get("weight", 1.0)), raw.get("kind")))
    classes, role_classes = {}, set()
    for cls, spec in data.get("classes", {}).items():
        if isinstance(spec, dict):
            classes[cls] = frozenset(spec["argument_of"])
            role_classes.add(cls)
        else:
            classes[cls] = frozenset(spec)
    definitions = {}
    for pred, text in data.get("definitions", {}).items():
        term = parse_term(str(text), signature)
        if pred not in signature or type_of(term) != signature[pred]:
            raise LexiconError(f"{name}: definition of {pred!r} does not have the constant's type")
        definitions[pred] = term
    return Lexicon(
        signature,
        entries,
        unary,
        {k: list(v) for k, v in data.get("selection", {}).items()},
        classes,
        {k: list(v) for k, v in data.get("plain_names", {}).items()},
        frozenset(data.get("ignore", [])),
        frozenset(data.get("nouns", [])),
        {const: role for role, consts in data.get("modifiers", {}).items() for const in consts},
        dict(data.get("pronouns", {})),
        definitions,
        frozenset(role_classes),
    )


@cache
def default_lexicon() -> Lexicon:
    """The lexicon shipped with the plugin (``rbp_lambda/lexicon.yaml``)."""
    text = resources.files("rbp_lambda").joinpath("lexicon.yaml").read_text()
    return load_lexicon(yaml.safe_load(text), "lexicon.yaml")


def lexicon_from_file(path: str | Path) -> Lexicon:
    path = Path(path)
    return load_lexicon(yaml.safe_load(path.read_text()), str(path))
