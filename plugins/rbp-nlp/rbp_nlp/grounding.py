"""Grounding noun phrases to the domain's propositions (plain domains) or object descriptions (BabyAI).

A noun phrase is matched by its content words (lemmas), with WordNet synonyms and near hypernyms for nouns
("area" ~ "room", "crate" ~ "box") and colour synonyms ("gray" ~ "grey"). A phrase that matches nothing, or
two propositions equally well, raises :class:`GroundingError` — the translator never guesses silently.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field

from rbp_nlp.lexicon import NUMBER_WORDS, Lexicon
from rbplatform.vocabulary import ObjectDescription, ObjectVocabulary, Relation, Vocabulary

STOP = {
    "the",
    "a",
    "an",
    "of",
    "with",
    "to",
    "in",
    "on",
    "at",
    "and",
    "any",
    "some",
    "that",
    "this",
    "its",
    "your",
    "my",
    "all",
    "each",
    "every",
    "other",
    "another",
    "same",
    "just",
    "only",
    "'s",
}
# Heads that refer to "the thing at hand" rather than naming a kind.
GENERIC_HEADS = {
    "one",
    "thing",
    "item",
    "object",
    "place",
    "spot",
    "location",
    "position",
    "way",
    "path",
    "route",
    "area",
    "colour",
    "color",
}
LOCATIONS = {"left": "left", "right": "right", "front": "front", "behind": "behind", "back": "behind"}


class GroundingError(Exception):
    """A reason and the words (ids) that failed; the translator makes it a TranslationError."""

    def __init__(self, reason: str, word_ids: list[int]):
        super().__init__(reason)
        self.reason = reason
        self.word_ids = word_ids


@dataclass
class NounPhrase:
    """What grounding needs from a noun phrase of the parse."""

    head: str  # lemma of the head noun ("" for adjective-only phrases: "go to blue")
    modifiers: list[str]  # lemmas of adjectives, compounds, numbers, in text order
    word_ids: list[int]
    text: str
    location: str | None = None  # BabyAI: left/right/front/behind
    negated: bool = False  # "the room that is not yellow", "non-red cubes"
    pronoun: bool = False
    anaphoric: bool = False  # "that room", "this room": a phrase mentioned before, if there is one
    quantifier: str | None = None  # "any room": no particular one
    next_to: NounPhrase | None = None  # "the box next to the key"
    # spatial relations to landmarks, a composable referent descriptor: [("isleftof", [the red door])]
    relations: list[tuple[str, list[NounPhrase]]] = field(default_factory=list)
    extra: list[str] = field(default_factory=list)  # words kept for plain-domain matching ("with chair")

    def words(self) -> list[str]:
        return [*self.modifiers, *([self.head] if self.head else []), *self.extra]


def _norm(word: str) -> str:
    word = word.lower()
    return str(NUMBER_WORDS[word]) if word in NUMBER_WORDS and word not in ("once",) else word


class PlainGrounder:
    """Ground phrases to the propositions of a plain :class:`Vocabulary` by their English names."""

    def __init__(self, vocabulary: Vocabulary, lexicon: Lexicon):
        self.vocabulary = vocabulary
        self.lexicon = lexicon
        self.names: list[tuple[str, list[str]]] = []
        self._movable: set[str] = set()
        for atom, names in vocabulary.propositions.items():
            for name in names or (atom.replace("_", " "),):
                raw = re.findall(r"[a-z0-9]+", name.lower())
                if "with" in raw:
                    self._movable.update(raw[raw.index("with") + 1 :])
                words = [_norm(w) for w in raw if w not in STOP]
                self.names.append((atom, words))
        self.distinguishing = {w for _, ws in self.names for w in ws}

    def _match(self, word: str, name_word: str, is_head: bool) -> float:
        if word == name_word:
            return 1.0
        if self.lexicon.same_colour(word, name_word):
            return 0.95
        if self.lexicon.shade_of(word, name_word):
            return 0.8
        if is_head:
            return self.lexicon.noun_similarity(word, name_word)
        return 0.0

    def score(self, words: list[str], head: str, name: list[str]) -> tuple[float, list[str]] | None:
        """F1 of matched content words against the name's words, or None when a word rules the name out."""
        if not name:
            return None
        used: set[int] = set()
        total, unmatched = 0.0, []
        for w in words:
            best, best_j = 0.0, None
            for j, n in enumerate(name):
                if j in used:
                    continue
                s = self._match(w, n, w == head)
                if s > best:
                    best, best_j = s, j
            if best_j is None:
                # a word that names something else in the domain, or any colour, rules this name out
                if w in self.distinguishing or self.lexicon.is_colour(w):
                    return None
                unmatched.append(w)
                continue
            used.add(best_j)
            total += best
        if not used:
            return None
        precision = total / max(1, len(words))
        recall = total / len(name)
        return 2 * precision * recall / (precision + recall), unmatched

    def mentions_domain(self, np: NounPhrase) -> bool:
        """Whether any word of the phrase is (like) a word of the domain's names."""
        for w in map(_norm, np.words()):
            if w in STOP or w in GENERIC_HEADS:
                continue
            if w in self.distinguishing or self.lexicon.is_colour(w):
                return True
            if any(self.lexicon.noun_similarity(w, d) >= 0.7 for d in self.distinguishing):
                return True
        return False

    def movable_objects(self) -> list[str]:
        """Nouns that follow "with" in the domain's names ("blue room with chair" -> chair)."""
        return sorted(self._movable - STOP)

    def ground(self, np: NounPhrase, extra_words: list[str] = ()) -> str:
        words = [_norm(w) for w in [*np.words(), *extra_words] if w not in STOP]
        head = _norm(np.head) if np.head and np.head not in GENERIC_HEADS else ""
        if np.head in GENERIC_HEADS:
            words = [w for w in words if w != _norm(np.head)]
        if not words:
            raise GroundingError(
                f"{np.text!r} does not say which proposition of {self.vocabulary.name} it means", np.word_ids
            )
        best: dict[str, float] = {}
        for atom, name in self.names:
            scored = self.score(words, head, name)
            if scored and scored[0] > best.get(atom, 0.0):
                best[atom] = scored[0]
        ranked = sorted(best.items(), key=lambda kv: -kv[1])
        if not ranked or ranked[0][1] < 0.5:
            close = ", ".join(a for a, _ in ranked[:3]) or "none"
            raise GroundingError(
                f"{np.text!r} names nothing in {self.vocabulary.name} (closest: {close})", np.word_ids
            )
        if len(ranked) > 1 and abs(ranked[0][1] - ranked[1][1]) < 1e-9:
            tied = [a for a, s in ranked if abs(s - ranked[0][1]) < 1e-9]
            raise GroundingError(
                f"{np.text!r} is ambiguous: it names {' and '.join(tied)} equally well", np.word_ids
            )
        return ranked[0][0]


class ObjectGrounder:
    """Ground phrases to object descriptions of an :class:`ObjectVocabulary` (colour, type, location)."""

    def __init__(self, vocabulary: ObjectVocabulary, lexicon: Lexicon):
        self.vocabulary = vocabulary
        self.lexicon = lexicon

    def _type(self, head: str, np: NounPhrase) -> str:
        types = self.vocabulary.types
        if head in types or (head == self.vocabulary.agent and np.relations):
            return head
        generic = "object" if "object" in types else None
        if head in GENERIC_HEADS and generic:
            return generic
        scored = sorted(((self.lexicon.noun_similarity(head, t), t) for t in types), reverse=True)
        if scored and scored[0][0] >= 0.7 and (len(scored) == 1 or scored[1][0] < scored[0][0]):
            return scored[0][1]
        raise GroundingError(
            f"{np.text!r}: {head!r} is not a kind of object in {self.vocabulary.name} "
            f"(kinds: {', '.join(types)})",
            np.word_ids,
        )

    def describe(self, np: NounPhrase) -> ObjectDescription:
        if not np.head:
            raise GroundingError(f"{np.text!r} does not name a kind of object", np.word_ids)
        kind = self._type(np.head, np)
        colour = None
        for m in np.modifiers:
            hits = [c for c in self.vocabulary.colors if self.lexicon.same_colour(m, c)]
            if hits:
                if colour and colour != hits[0]:
                    raise GroundingError(f"{np.text!r} has two colours", np.word_ids)
                colour = hits[0]
            elif m in STOP or m in LOCATIONS:
                continue
            else:
                raise GroundingError(
                    f"{np.text!r}: {m!r} is not a property objects have in {self.vocabulary.name} "
                    f"(colours: {', '.join(self.vocabulary.colors)})",
                    np.word_ids,
                )
        loc = np.location if np.location in self.vocabulary.locations else None
        if np.location and loc is None:
            raise GroundingError(
                f"{np.text!r}: location {np.location!r} is not in {self.vocabulary.name}", np.word_ids
            )
        where = tuple(self._relation(np, comparator, landmarks) for comparator, landmarks in np.relations)
        return ObjectDescription(kind, colour, loc, where)

    def _relation(self, np: NounPhrase, comparator: str, landmarks: list[NounPhrase]) -> Relation:
        if comparator not in self.vocabulary.comparators:
            raise GroundingError(
                f"{np.text!r}: the domain {self.vocabulary.name} has no spatial relation {comparator!r}",
                np.word_ids,
            )
        if comparator == "isbetween" and len(landmarks) == 1:
            # "between the two balls": one description, twice
            (pair,) = landmarks
            counts = [m for m in pair.modifiers if _norm(m) == "2"]
            if not counts:
                raise GroundingError(f"{np.text!r}: between what and what?", np.word_ids)
            one = self.describe(
                dataclasses.replace(pair, modifiers=[m for m in pair.modifiers if m not in counts])
            )
            return Relation(comparator, (one, one))
        return Relation(comparator, tuple(self.describe(x) for x in landmarks))
