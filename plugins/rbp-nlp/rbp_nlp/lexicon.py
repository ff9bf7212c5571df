"""The shipped lexicon (derived from VerbNet 3.4 and WordNet 3.0 by scripts/build_lexicon.py)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from importlib import resources

# Prepositions by the thematic role of their object (VerbNet's spatial prepositions: src, path, dest_dir,
# dest_conf, loc), plus the relational "next to" family that BabyAI's "put X next to Y" uses.
PREPOSITION_ROLES: dict[str, str] = {
    **dict.fromkeys(
        [
            "to",
            "into",
            "toward",
            "towards",
            "onto",
            "in",
            "inside",
            "at",
            "until",
            "till",
            "up_to",
            "in_to",
            "on_to",
            "unto",
        ],
        "Destination",
    ),
    **dict.fromkeys(
        [
            "through",
            "throught",
            "thru",
            "via",
            "across",
            "past",
            "along",
            "over",
            "around",
            "by_way_of",
            "by",
            "using",
            "under",
        ],
        "Trajectory",
    ),
    **dict.fromkeys(["from", "out_of", "off", "out"], "Initial_Location"),
    **dict.fromkeys(
        ["next_to", "beside", "near", "besides", "adjacent_to", "close_to", "nearby", "by_side"], "Next_To"
    ),
    **dict.fromkeys(["with"], "Co-Theme"),
    **dict.fromkeys(["on"], "Location"),
}
NUMBER_WORDS = {
    "one": 1,
    "two": 2,
    "three": 3,
    "four": 4,
    "five": 5,
    "six": 6,
    "seven": 7,
    "eight": 8,
    "nine": 9,
    "ten": 10,
    "once": 1,
    "twice": 2,
    "thrice": 3,
}
ORDINALS = {"first": 1, "second": 2, "third": 3, "fourth": 4, "fifth": 5}


@dataclass(frozen=True)
class VerbSense:
    """One meaning a verb lemma can have: a concept, where it comes from, and its object's role."""

    concept: str
    source: str
    object_role: str | None


class Lexicon:
    """Verb senses, noun synonymy/hypernymy and colour synonyms."""

    def __init__(self, data: dict):
        self.provenance = data["provenance"]
        self._verbs = {v: tuple(VerbSense(**e) for e in entries) for v, entries in data["verbs"].items()}
        self._nouns: dict[str, list[str]] = data["nouns"]
        self._hyper: dict[str, list[str]] = data["hypernyms"]
        self._colours: dict[str, set[str]] = {c: {c, *syn} for c, syn in data["adjectives"].items()}
        self._shades: dict[str, list[str]] = data.get("shades", {})

    def verb_senses(self, lemma: str) -> tuple[VerbSense, ...]:
        return self._verbs.get(lemma, ())

    def is_verb(self, lemma: str) -> bool:
        return lemma in self._verbs

    def is_noun(self, word: str) -> bool:
        return word in self._nouns

    def is_colour(self, word: str) -> bool:
        return any(word in syns for syns in self._colours.values())

    def same_colour(self, a: str, b: str) -> bool:
        return a == b or any(a in s and b in s for s in self._colours.values())

    def shade_of(self, a: str, b: str) -> bool:
        """WordNet: colour ``a`` is a shade of colour ``b`` ("pink" of "red")."""
        return b in self._shades.get(a, ())

    def noun_similarity(self, a: str, b: str) -> float:
        """1 for the same lemma, 0.9 for WordNet synonyms, 0.7 when one is a near hypernym of the other."""
        if a == b:
            return 1.0
        sa, sb = self._nouns.get(a, []), self._nouns.get(b, [])
        if not sa or not sb:
            return 0.0
        if set(sa) & set(sb):
            return 0.9
        up_a = {h for s in sa for h in self._hyper.get(s, ())}
        up_b = {h for s in sb for h in self._hyper.get(s, ())}
        if set(sa) & up_b or set(sb) & up_a:
            return 0.7
        return 0.0


@cache
def lexicon() -> Lexicon:
    """The lexicon shipped in ``rbp_nlp/data/lexicon.json``, read once per process."""
    text = resources.files("rbp_nlp").joinpath("data/lexicon.json").read_text()
    return Lexicon(json.loads(text))
