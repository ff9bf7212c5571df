"""Referring expressions: find the words that name a domain's things, ground them, lift them out.

Lang2LTL and LIMP translate in three steps: recognise the referring expressions, ground each in the domain,
translate the *lifted* sentence — the referents replaced by placeholders — and put the atoms back. Lifting
makes sentences about different things the same sentence ("go to the red room" and "go to the blue room"
both read "go to A"), so that a translator, or an example retrieved for an LLM, is about temporal structure
only. Any translator may use this stage; it knows vocabularies, not domains:

- a plain :class:`Vocabulary` names whole propositions: a run of words that a proposition's English names
  contain, with at least one word that tells propositions apart, grounds to the proposition whose name it
  covers best ("blue area" -> ``blue_room``; "landmark one" -> ``landmark_1``);
- an :class:`ObjectVocabulary` names objects: ``[the|a] [colour] type [location]`` ("the red ball on your
  left" -> ``red_ball_left``), which fill its predicate templates.

>>> rooms = Vocabulary.from_mapping({"red_room": "red room", "blue_room": ["blue room", "purple room"]})
>>> lifted = lift("go to the purple room, then red", rooms)
>>> lifted.text, lifted.placeholders
('go to A, then B', {'a': 'blue_room', 'b': 'red_room'})
>>> str(lower(parse("F(a & F b)"), lifted))
'F(blue_room & F red_room)'
"""

from __future__ import annotations

import re
import string
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from rbplatform import spatial
from rbplatform.logic import Formula, parse
from rbplatform.translate import TranslationError
from rbplatform.vocabulary import ObjectDescription, ObjectVocabulary, Relation, Vocabulary

ARTICLES = frozenset({"the", "a", "an"})
NUMBERS = {"one": "1", "two": "2", "three": "3", "four": "4", "five": "5", "six": "6", "seven": "7"}


@dataclass(frozen=True)
class Referent:
    """A span of the sentence grounded in the domain: a proposition (``kind="atom"``) or an object
    description (``kind="object"``), with how well the words matched and the other candidates."""

    start: int
    end: int
    words: str
    value: str | None  # None: the words name something the domain cannot tell (see ``alternatives``)
    kind: str
    score: float = 1.0
    alternatives: tuple[str, ...] = ()


@dataclass(frozen=True)
class Lifted:
    """A sentence with its referents replaced by ``A``, ``B``, ...; ``placeholders`` maps the lower-case
    placeholder (as it appears in lifted formulas) to the grounded proposition or object token."""

    text: str
    referents: tuple[Referent, ...]
    placeholders: Mapping[str, str]
    kind: str
    unresolved: tuple[Referent, ...] = ()

    def as_dict(self) -> dict:
        return {
            "lifted": self.text,
            "referents": [
                {"words": r.words, "span": [r.start, r.end], "grounded": r.value, "score": round(r.score, 3)}
                | ({"alternatives": list(r.alternatives)} if r.alternatives else {})
                for r in self.referents
            ],
        }


def _tokens(text: str) -> list[tuple[str, int, int]]:
    words = re.finditer(r"[a-z0-9]+", text.lower())
    return [(NUMBERS.get(m.group(), m.group()), m.start(), m.end()) for m in words]


def find_referents(text: str, vocabulary: Vocabulary) -> list[Referent]:
    """The referring expressions of ``text`` in ``vocabulary``, left to right, not overlapping; one whose
    words fit several groundings equally ("the chair" with two rooms with chairs) or carry a word the domain
    lacks ("the big ball") has ``value`` None and its candidates as ``alternatives``."""
    if isinstance(vocabulary, ObjectVocabulary) and vocabulary.templates:
        return _objects(text, vocabulary)
    return _propositions(text, vocabulary)


def _propositions(text: str, vocabulary: Vocabulary) -> list[Referent]:
    names = {
        atom: [[w for w, _, _ in _tokens(n)] for n in (*english, atom.replace("_", " "))]
        for atom, english in vocabulary.propositions.items()
    }
    vocab_words = {w for ns in names.values() for n in ns for w in n} - ARTICLES
    shared = set.intersection(*({w for n in ns for w in n} for ns in names.values())) if names else set()
    tokens = _tokens(text)
    found: list[Referent] = []
    i = 0
    while i < len(tokens):
        j = i
        while j < len(tokens) and tokens[j][0] in vocab_words:
            j += 1
        run = [w for w, _, _ in tokens[i:j]]
        if not run or not set(run) - shared:
            i = max(j, i + 1)
            continue
        scored = sorted(
            ((len(set(run) & set(n)) / len(set(n) | set(run)), atom) for atom, ns in names.items() for n in ns
             if set(run) - shared <= set(n)),
            reverse=True,
        )  # fmt: skip
        if scored:
            best: dict[str, float] = {}
            for score, atom in scored:
                best.setdefault(atom, score)
            ranked = sorted(best, key=lambda a: (-best[a], a))
            top, others = ranked[0], tuple(ranked[1:3])
            first = tokens[i - 1][1] if i > 0 and tokens[i - 1][0] in ARTICLES else tokens[i][1]
            words = text[first : tokens[j - 1][2]]
            if others and best[others[0]] == best[top]:  # the words do not tell them apart
                tied = tuple(a for a in ranked if best[a] == best[top])
                found.append(Referent(first, tokens[j - 1][2], words, None, "atom", best[top], tied))
            else:
                found.append(Referent(first, tokens[j - 1][2], words, top, "atom", best[top], others))
        i = j
    return found


def _location_phrases(vocabulary: ObjectVocabulary) -> list[tuple[list[str], str]]:
    """Token sequences that say each location (``on the left``, ``on your left``, ``in front of you``)."""
    phrases = []
    for loc in vocabulary.locations:
        words = vocabulary.location_english.get(loc, loc).split()
        for variant in (words, [("your" if w == "the" else w) for w in words]):
            phrases += [([*variant, "of", "you"], loc), ([*variant, "you"], loc), (variant, loc)]
    return sorted(phrases, key=lambda p: -len(p[0]))


# spatial relations after an object, for domains with comparators: "the key to the left of the red door"
RELATION_MARKERS: tuple[tuple[tuple[str, ...], str], ...] = tuple(
    sorted(
        ((tuple(p.split()), comparator) for comparator, phrases in spatial.PHRASES.items() for p in phrases),
        key=lambda m: -len(m[0]),
    )
)
INTRODUCERS = tuple(tuple(p.split()) for p in spatial.INTRODUCERS)


def _singular(word: str, vocabulary: ObjectVocabulary) -> str:
    for ending in ("es", "s"):
        if word.endswith(ending) and word[: -len(ending)] in vocabulary.types:
            return word[: -len(ending)]
    return word


def _object_at(
    words: list[str], i: int, vocabulary: ObjectVocabulary, locations, landmark: bool = False
) -> tuple | None:
    """The object description whose type word is ``words[i]``: (start, end, description, unknown) with its
    article, colour, location and, in a domain with comparators, its spatial relations (a ``landmark``'s
    article and count were read by the relation)."""
    singular = _singular(words[i], vocabulary)
    if singular not in vocabulary.types:
        return None
    start, color = i, None
    if i > 0 and words[i - 1] in vocabulary.colors:
        start, color = i - 1, words[i - 1]
    unknown = (
        not landmark and start >= 2 and words[start - 2] in ARTICLES and words[start - 1] not in ARTICLES
    )
    if unknown:  # "the big ball": a word between the article and the object the domain cannot place
        start -= 1
    if not landmark and start > 0 and words[start - 1] in ARTICLES:
        start -= 1
    end, loc = i + 1, None
    for phrase, where in locations:
        after = words[i + 1 + len(phrase) : i + 2 + len(phrase)]
        if (
            words[i + 1 : i + 1 + len(phrase)] == phrase
            and not (where == "behind" and len(phrase) == 1)
            and not (after == ["of"] and phrase[-1] != "you")  # "in front of the box": a relation
        ):
            end, loc = i + 1 + len(phrase), where
            break
    desc = ObjectDescription(singular, color, loc)
    while vocabulary.comparators:
        found = _relation_at(words, end, vocabulary, locations)
        if found is None:
            break
        relation, end, inner_unknown = found
        desc = ObjectDescription(desc.type, desc.color, desc.loc, (*desc.where, relation))
        unknown = unknown or inner_unknown
    return start, end, desc, unknown


def _relation_at(words: list[str], k: int, vocabulary: ObjectVocabulary, locations) -> tuple | None:
    """A relation starting at ``words[k]`` ("to the left of the red door"), its end and whether a landmark
    has a word the domain cannot place; None if there is none."""
    for intro in INTRODUCERS:
        if tuple(words[k : k + len(intro)]) == intro:
            k += len(intro)
            break
    marker = next((m for m in RELATION_MARKERS if tuple(words[k : k + len(m[0])]) == m[0]), None)
    if marker is None or marker[1] not in vocabulary.comparators:
        return None
    comparator, k = marker[1], k + len(marker[0])
    count = k + (words[k : k + 1] == ["the"])
    if comparator == "isbetween" and words[count : count + 1] == ["2"]:
        pair = _landmark(words, count + 1, vocabulary, locations)  # "between the two balls", "two balls"
        if pair is None:
            return None
        _, end, desc, unknown = pair
        return Relation(comparator, (desc, desc)), end, unknown
    first = _landmark(words, k, vocabulary, locations)
    if first is None:
        return None
    if comparator != "isbetween":
        return Relation(comparator, (first[2],)), first[1], first[3]
    if words[first[1] : first[1] + 1] != ["and"]:
        return None
    second = _landmark(words, first[1] + 1, vocabulary, locations)
    if second is None:
        return None
    return Relation(comparator, (first[2], second[2])), second[1], first[3] or second[3]


def _landmark(words: list[str], k: int, vocabulary: ObjectVocabulary, locations) -> tuple | None:
    """The object phrase starting at ``words[k]`` (an article, a colour, its type word)."""
    j = k + (k < len(words) and words[k] in ARTICLES)
    j += j < len(words) and words[j] in vocabulary.colors
    return _object_at(words, j, vocabulary, locations, landmark=True) if j < len(words) else None


def _objects(text: str, vocabulary: ObjectVocabulary) -> list[Referent]:
    tokens = _tokens(text)
    words = [w for w, _, _ in tokens]
    locations = _location_phrases(vocabulary)
    found = []
    i = 0
    while i < len(words):
        match = _object_at(words, i, vocabulary, locations)
        if match is None:
            i += 1
            continue
        start, end, desc, unknown = match
        first, last = tokens[start][1], tokens[end - 1][2]
        if unknown:
            found.append(Referent(first, last, text[first:last], None, "object", 0.0, (desc.token,)))
        else:
            found.append(Referent(first, last, text[first:last], desc.token, "object"))
        i = max(end, i + 1)
    return found


def lift(text: str, vocabulary: Vocabulary) -> Lifted:
    """``text`` with each referent replaced by a capital placeholder; the same grounding, the same one."""
    found = find_referents(text, vocabulary)
    referents = [r for r in found if r.value is not None]
    kind = "object" if isinstance(vocabulary, ObjectVocabulary) and vocabulary.templates else "atom"
    letters: dict[str, str] = {}
    pieces, last = [], 0
    for r in referents:
        letter = letters.setdefault(r.value, string.ascii_uppercase[len(letters) % 26])
        pieces += [text[last : r.start], letter]
        last = r.end
    pieces.append(text[last:])
    placeholders = {letter.lower(): value for value, letter in letters.items()}
    unresolved = tuple(r for r in found if r.value is None)
    return Lifted("".join(pieces), tuple(referents), placeholders, kind, unresolved)


def unresolved_error(text: str, referent: Referent, vocabulary: Vocabulary) -> TranslationError:
    """The error for a referent that does not ground: its span, and the closest groundings."""
    closest = " or ".join(referent.alternatives)
    if referent.kind == "atom":
        reason = f"cannot tell which of {vocabulary.name}'s propositions {referent.words!r} means: {closest}"
    else:
        reason = f"{referent.words!r} has a word that is no colour, type or location of {vocabulary.name}"
        reason += f" (the closest object: {closest})"
    return TranslationError(reason, text, (referent.start, referent.end))


def _rename(formula: Formula, rename) -> Formula:
    """``formula`` with each atom renamed (whole atoms only: ``at_box`` is not inside ``at_box_left``, nor
    ``red_door`` inside ``at[key::isleftof(red_door)]``)."""
    if not formula.atoms:
        return formula
    names = "|".join(re.escape(a) for a in sorted(formula.atoms, key=len, reverse=True))
    pattern = re.compile(rf"(?<![a-z0-9_])(?:{names})(?![a-z0-9_])")
    return parse(pattern.sub(lambda m: rename(m.group()), str(formula)))


def lower(formula: Formula, lifted: Lifted, vocabulary: Vocabulary | None = None) -> Formula:
    """A lifted formula's placeholders replaced by what they stand for (objects inside atoms; with the
    object ``vocabulary``, an object with relations makes a descriptor atom: ``at_a`` -> ``at[key::...]``)."""
    if lifted.kind == "atom":
        return _rename(formula, lambda atom: lifted.placeholders.get(atom, atom))
    if isinstance(vocabulary, ObjectVocabulary):
        lifted_domain = placeholder_vocabulary(lifted, vocabulary)

        def back(atom: str) -> str:
            parsed = lifted_domain.parse(atom)
            if parsed is None:
                return atom
            predicate, letters = parsed
            objects = [vocabulary.description(lifted.placeholders.get(o.type, "")) for o in letters]
            return atom if None in objects else vocabulary.atom(predicate, *objects)

        return _rename(formula, back)
    return _rename(
        formula, lambda atom: "_".join(lifted.placeholders.get(part, part) for part in atom.split("_"))
    )


def lift_formula(formula: Formula, lifted: Lifted, vocabulary: Vocabulary) -> Formula | None:
    """``formula`` over placeholders instead of ``lifted``'s referents, or None when one of its atoms (or
    objects) is not among them — an example that does not lift cleanly."""
    back = {value: letter for letter, value in lifted.placeholders.items()}
    missing = False

    def rename(atom: str) -> str:
        nonlocal missing
        if lifted.kind == "atom":
            missing |= atom not in back
            return back.get(atom, atom)
        parsed = vocabulary.parse(atom) if isinstance(vocabulary, ObjectVocabulary) else None
        if parsed is None:
            missing = True
            return atom
        predicate, objects = parsed
        if any(o.token not in back for o in objects):
            missing = True
            return atom
        return vocabulary.templates[predicate].format(*(back[o.token] for o in objects))

    out = _rename(formula, rename)
    return None if missing else out


def placeholder_vocabulary(lifted: Lifted, vocabulary: Vocabulary) -> Vocabulary:
    """The vocabulary of lifted formulas: the placeholders as propositions, or as the only objects."""
    letters: Sequence[str] = sorted(lifted.placeholders)
    if lifted.kind == "atom":
        return Vocabulary.from_atoms(letters, name=f"{vocabulary.name} (lifted)")
    assert isinstance(vocabulary, ObjectVocabulary)
    return ObjectVocabulary(
        name=f"{vocabulary.name} (lifted)", types=tuple(letters), templates=vocabulary.templates,
        predicate_english=vocabulary.predicate_english,
    )  # fmt: skip
