"""Spatial relations between noun phrases ("the key to the left of the red door"), for domains whose
vocabulary has comparators (composable referent descriptors, ``at[key::isleftof(red_door)]``).

Small parsers attach such phrases anywhere — to the noun, to the verb, as a relative clause parsed as an
adverbial clause — so the relation is found in the words instead, the way a reader finds it: a marker
("to the left of", "in front of", "behind", "between", "above", "under", ...; optionally after "that is",
"which is", "located"), its **subject** the nearest noun before it, its **landmark** the noun phrase after
it (two for "between": "the red ball and the box", or "the two balls"). Right after a verb ("never go
between the two doors") the subject is the agent: the verb's place is a spatial atom,
``agent::isbetween(door,door)``. :func:`attach` then rewires the
parse so that the landmark hangs off the subject with the relation ``spatial:<comparator>`` and the marker
words off the landmark; whatever else had hung off those words goes back to the clause's verb. Relations
chain by themselves: in "the ball to the left of the box behind the red key" the subject of "behind" is
"box", so the descriptor is ``ball::isleftof(box::isbehind(red_key))``.

"on your left", "in front of you", "behind you" stay BabyAI locations (the landmark "you" is the agent's
own frame, read by the clause segmenter).
"""

from __future__ import annotations

from dataclasses import dataclass

from rbp_nlp.syntax import Parse
from rbplatform.spatial import INTRODUCERS as SPATIAL_INTRODUCERS
from rbplatform.spatial import PHRASES

# marker word sequences -> comparator (rbplatform.spatial.PHRASES); the longest match at a position wins
MARKERS: dict[tuple[str, ...], str] = {
    tuple(phrase.split()): comparator for comparator, phrases in PHRASES.items() for phrase in phrases
}
# words between a subject and its marker that only introduce it ("the box that is behind the ball")
INTRODUCERS = frozenset(
    {w for phrase in SPATIAL_INTRODUCERS for w in phrase.split()}
    | {"are", "lying", "sitting", "standing", "'s"}
)
NOUNS = frozenset({"NOUN", "PROPN"})
PREMODIFIERS = frozenset({"DET", "ADJ", "NUM", "PRON"})  # PRON: "your"; a landmark pronoun is its head
AGENT_WORDS = frozenset({"you", "yourself", "me", "agent", "robot"})


@dataclass
class SpatialPhrase:
    """A marker found in the words: the subject's and landmarks' word ids, the words it consumes."""

    comparator: str
    subject: int
    landmarks: list[int]
    consumed: list[int]  # marker, introducer and connective words
    spans: list[list[int]]  # each landmark's words before its head


def find_relations(parse: Parse) -> list[SpatialPhrase]:
    """The spatial relations of ``parse``, in text order."""
    words = parse.words
    n = len(parse)
    out: list[SpatialPhrase] = []
    i = 1
    while i <= n:
        match = _marker_at(parse, i)
        if match is None:
            i += 1
            continue
        comparator, length = match
        j = i - 1
        intro = []
        while j >= 1 and words[j].low in INTRODUCERS:
            intro.append(j)
            j -= 1
        subject = _noun_before(parse, j)
        if subject is None and not intro and j >= 1 and words[j].upos in ("VERB", "AUX"):
            subject = j  # "never go between the two doors": where the agent goes (a spatial atom)
        first = _landmark_after(parse, i + length)
        if subject is None or first is None or words[first[0]].low in AGENT_WORDS:
            i += length
            continue
        head, span = first
        landmarks, spans, consumed = [head], [span], [*intro, *range(i, i + length)]
        if comparator == "isbetween" and head + 1 <= n and words[head + 1].low == "and":
            second = _landmark_after(parse, head + 2)
            if second is not None:
                landmarks.append(second[0])
                spans.append(second[1])
                consumed.append(head + 1)
        out.append(SpatialPhrase(comparator, subject, landmarks, consumed, spans))
        i = landmarks[-1] + 1
    return out


def _marker_at(parse: Parse, i: int) -> tuple[str, int] | None:
    lows = [w.low for w in parse.words[i : i + 6]]
    best = None
    for marker, comparator in MARKERS.items():
        if tuple(lows[: len(marker)]) == marker and (best is None or len(marker) > best[1]):
            best = (comparator, len(marker))
    if best and best[0] in ("isleftof", "isrightof") and lows[0] in ("left", "right"):
        # bare "left of": only right after a noun ("the ball left of the box"), not "turn left of ..."
        prev = parse.words[i - 1] if i > 1 else None
        if prev is None or (prev.upos not in NOUNS and prev.low not in INTRODUCERS):
            return None
    return best


def _noun_before(parse: Parse, j: int) -> int | None:
    if j >= 1 and (parse.words[j].upos in NOUNS or parse.words[j].low in ("one",)):
        return j
    return None


def _landmark_after(parse: Parse, k: int) -> tuple[int, list[int]] | None:
    """The head of the noun phrase starting at ``k`` and the words before it (``the two``, ``red``)."""
    span = []
    n = len(parse)
    while k <= n:
        w = parse.words[k]
        if w.upos in NOUNS or (w.upos == "PRON" and w.low in ("it", "them", "you", "yourself", "me")):
            return k, span
        if w.upos not in PREMODIFIERS:
            return None
        span.append(k)
        k += 1
    return None


def attach(parse: Parse, relations: list[SpatialPhrase], predicates: set[int]) -> None:
    """Rewire ``parse`` for ``relations`` (see the module doc); ``predicates`` are the clauses' verbs.

    A relation whose rewiring would make the tree cyclic is left out (its words keep the parser's heads).
    """
    if not relations:
        return
    words = parse.words
    taken: set[int] = set()
    for rel in relations:
        saved = [(w.head, w.deprel) for w in words]
        mine = {*rel.landmarks, *(s for span in rel.spans for s in span), *rel.consumed}
        _lift(parse, rel.subject, mine)
        for landmark, span in zip(rel.landmarks, rel.spans, strict=True):
            words[landmark].head, words[landmark].deprel = rel.subject, f"spatial:{rel.comparator}"
            for s in span:
                words[s].head = landmark
        for c in rel.consumed:
            words[c].head, words[c].deprel = rel.landmarks[0], "case"
        if _cyclic(parse):
            for w, (head, deprel) in zip(words, saved, strict=True):
                w.head, w.deprel = head, deprel
            continue
        taken |= mine
    # what hung off the rewired words and lies after them belongs to the verb again
    for w in parse:
        if w.id in taken or w.head not in taken or w.id < w.head:
            continue
        head = w.head
        w.head = _verb_above(parse, w.head, predicates)
        if _cyclic(parse):
            w.head = head
    for w in words:
        w.children = []
    for w in parse:
        if w.head > 0:
            words[w.head].children.append(w.id)


def _lift(parse: Parse, subject: int, words: set[int]) -> None:
    """If the parser hung ``subject`` below the relation's own words, hang it where the top one hung."""
    i, top = parse.words[subject].head, None
    while i in words:
        top = i
        i = parse.words[i].head
    if top is not None:
        parse.words[subject].head, parse.words[subject].deprel = (
            parse.words[top].head,
            parse.words[top].deprel,
        )


def _cyclic(parse: Parse) -> bool:
    for w in parse:
        i, steps = w.id, 0
        while i:
            i = parse.words[i].head
            steps += 1
            if steps > len(parse):
                return True
    return False


def _verb_above(parse: Parse, i: int, predicates: set[int]) -> int:
    seen = set()
    while i and i not in predicates and i not in seen:
        seen.add(i)
        i = parse.words[i].head
    return i
