"""A stanza parse as plain data: words with lemma, POS, head and relation, and their place in the text.

Also the input normalisation that crowd-sourced commands need ("don t" -> "don't", "goto" -> "go to") and
null-subject restoration: an imperative clause (a verb with no subject) gets the implicit agent "you".
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field
from typing import Any

# Apostrophes that crowd-sourced data drops ("don t", "isn t") and tokenised data splits ("do n't").
_CONTRACTIONS = [
    (
        re.compile(r"\b(do|does|did|is|are|was|were|ca|wo|should|could|would|must|have|has)n? t\b", re.I),
        r"\1n't",
    ),
    (re.compile(r"\b(\w+) n't\b", re.I), r"\1n't"),
    (re.compile(r"\bcan ?not\b", re.I), "can not"),
    (re.compile(r"\bgoto\b", re.I), "go to"),
    # a word typed twice ("the pink room room", "the red or or blue rooms")
    (re.compile(r"\b([a-z]+)(?: \1\b)+", re.I), r"\1"),
]


def normalise(text: str) -> str:
    """The text the parser sees: contractions repaired, whitespace collapsed (same length not required)."""
    out = " ".join(text.split())
    for pattern, repl in _CONTRACTIONS:
        out = pattern.sub(repl, out)
    return out


@dataclass
class Word:
    """One syntactic word of the parse (ids are 1-based, head 0 is the root)."""

    id: int
    text: str
    lemma: str
    upos: str
    head: int
    deprel: str
    feats: str
    start: int
    end: int
    children: list[int] = field(default_factory=list)

    @property
    def low(self) -> str:
        return self.text.lower()

    @property
    def lem(self) -> str:
        return (self.lemma or self.text).lower()

    @property
    def rel(self) -> str:
        """The relation without its subtype (``compound:prt`` -> ``compound``)."""
        return self.deprel.split(":")[0]


@dataclass
class Parse:
    """A sentence's words (index 0 unused so that ``words[i].id == i``) and the implicit subjects restored."""

    text: str
    words: list[Word]
    restored_subjects: list[int] = field(default_factory=list)
    run_on_splits: int = 0  # sentences split off a command written without punctuation

    def __iter__(self):
        return iter(self.words[1:])

    def __len__(self) -> int:
        return len(self.words) - 1

    def children(self, i: int, *rels: str) -> list[Word]:
        kids = [self.words[c] for c in self.words[i].children]
        return [k for k in kids if not rels or k.deprel in rels or k.rel in rels]

    def subtree(self, i: int) -> list[int]:
        """The ids of ``i`` and everything below it, in text order."""
        out, todo = [], [i]
        while todo:
            j = todo.pop()
            out.append(j)
            todo.extend(self.words[j].children)
        return sorted(out)

    def tree_string(self) -> str:
        """``pick/VERB root; up/ADP compound:prt<-pick; ...`` for derivations and error messages."""
        return "; ".join(
            f"{w.text}/{w.upos} {w.deprel}" + (f"<-{self.words[w.head].text}" if w.head else "") for w in self
        )


def from_stanza(text: str, doc: Any) -> Parse:
    """Flatten a stanza Document (possibly several sentences) into one Parse with global word ids."""
    words: list[Word] = [Word(0, "<root>", "<root>", "ROOT", -1, "", "", 0, 0)]
    roots: list[int] = []
    for sentence in doc.sentences:
        offset = len(words) - 1
        for w in sentence.words:
            token = w.parent
            start = token.start_char if token.start_char is not None else 0
            end = token.end_char if token.end_char is not None else start + len(w.text)
            head = w.head + offset if w.head else 0
            words.append(
                Word(
                    w.id + offset,
                    w.text,
                    w.lemma or w.text,
                    w.upos,
                    head,
                    w.deprel,
                    w.feats or "",
                    start,
                    end,
                )
            )
        roots.extend(w.id for w in words[offset + 1 :] if w.head == 0)
    # Later sentences of a multi-sentence input hang off the first root as parataxis ("Go. Then stop.").
    for r in roots[1:]:
        words[r].head, words[r].deprel = roots[0], "parataxis"
    for w in words[1:]:
        if w.head > 0:
            words[w.head].children.append(w.id)
    return Parse(text, words)


def domain_nouns(vocabulary: Any, lexicon: Any) -> set[str]:
    """Words the domain uses as nouns: an object domain's types, a plain domain's name words that WordNet
    knows as nouns and that are not colours ("room", "floor", "landmark", "chair")."""
    types = getattr(vocabulary, "types", ())
    if types:
        return set(types)
    generic = {"object", "item", "thing"}
    words: set[str] = set()
    for names in vocabulary.propositions.values():
        for name in names:
            words.update(w for w in re.findall(r"[a-z]+", name.lower()))
    return generic | {
        w for w in words if lexicon.is_noun(w) and not lexicon.is_colour(w) and w not in ("with", "any")
    }


# Closed-class words the small tagger sometimes tags as verbs or nouns in commands.
PREPOSITIONS = {"towards", "toward", "through", "into", "via", "onto", "across", "past", "throught", "thru"}


AGENT_NOUNS = {"robot", "agent", "drone", "you"}


def verb_lemma(word: str, lexicon: Any) -> str:
    """The base form of an inflected verb the lexicon knows ("moves" -> "move", "entered" -> "enter")."""
    if lexicon.is_verb(word):
        return word
    for suffix, repl in (
        ("ies", "y"),
        ("es", ""),
        ("s", ""),
        ("ied", "y"),
        ("ed", ""),
        ("ed", "e"),
        ("d", ""),
        ("ing", ""),
        ("ing", "e"),
    ):
        if word.endswith(suffix) and lexicon.is_verb(word[: -len(suffix)] + repl):
            return word[: -len(suffix)] + repl
    return word


def repair_objects(parse: Parse, is_predicate) -> None:
    """Give an object back to a transitive verb the parser left without one when a noun phrase follows it
    at once ("to reach the green room do not go ...": the parser made "room" the subject of "go")."""
    for v in parse:
        if not is_predicate(v) or any(k.rel in ("obj", "obl", "iobj") for k in parse.children(v.id)):
            continue
        j = v.id + 1
        while (
            j <= len(parse)
            and parse.words[j].upos in ("DET", "PRON")
            and parse.words[j].rel in ("det", "nmod:poss")
        ):
            j += 1
        if j > len(parse):
            continue
        t = parse.words[j]
        while t.rel in ("amod", "compound", "det", "nummod") and t.head > t.id:
            t = parse.words[t.head]
        if t.head == v.id or t.id <= v.id or is_predicate(t):
            continue
        nominal = t.upos in ("NOUN", "PROPN") or (
            t.upos == "ADJ" and t.rel in ("xcomp", "obj", "nsubj", "obl")
        )
        if (
            nominal
            and t.rel in ("nsubj", "xcomp", "obj", "obl", "nmod", "conj")
            and not parse.children(t.id, "case")
        ):
            old = parse.words[t.head] if t.head else None
            if old is not None and t.id in old.children:
                old.children.remove(t.id)
            t.head, t.deprel = v.id, "obj"
            v.children.append(t.id)


def constrain_tags(doc: Any, nouns: set[str], lexicon: Any) -> None:
    """Fix tags the domain and the lexicon are sure of, before parsing: domain nouns are nouns; an
    imperative's first word (sentence-initial, or after "then"), when the lexicon knows it as a verb and it
    is tagged as a noun or adjective, is a verb."""
    for sentence in doc.sentences:
        previous = None
        for i, w in enumerate(sentence.words):
            low = w.text.lower()
            if low in PREPOSITIONS and w.upos != "ADP":
                w.upos, w.xpos, w.feats, w.lemma = "ADP", "IN", None, low
            elif low in nouns and w.upos in ("ADJ", "VERB", "ADV", "PROPN", "X"):
                w.upos, w.xpos, w.feats, w.lemma = "NOUN", "NN", "Number=Sing", low
            elif (
                lexicon.is_colour(low)
                and w.upos in ("VERB", "NOUN", "PROPN")
                and (
                    (i + 1 < len(sentence.words) and sentence.words[i + 1].text.lower() in nouns)
                    or (i > 0 and sentence.words[i - 1].upos in ("ADP", "DET"))
                )
            ):
                w.upos, w.xpos, w.feats, w.lemma = "ADJ", "JJ", "Degree=Pos", low  # "pink room", "to yellow"
            elif (
                (previous in nouns or previous in AGENT_NOUNS or not lexicon.is_noun(low))
                and w.upos in ("NOUN", "ADJ", "PROPN")
                and lexicon.is_verb(verb_lemma(low, lexicon))
                and low not in nouns
                and i + 1 < len(sentence.words)
            ):
                # "go to red room push chair to blue room", "the robot moves ...": a verb after a complete
                # noun phrase; "avoiding blue navigate to green": a word WordNet has no noun for
                w.upos, w.xpos, w.feats = "VERB", "VB", "Mood=Imp|VerbForm=Fin"
                w.lemma = verb_lemma(low, lexicon)
            elif (
                (i == 0 or previous in ("then", ",", "and"))
                and w.upos in ("NOUN", "ADJ", "PROPN")
                and lexicon.is_verb(low)
                and low not in nouns
            ):
                w.upos, w.xpos, w.feats, w.lemma = "VERB", "VB", "Mood=Imp|VerbForm=Fin", low
            previous = low


# Words that can end a phrase before the next imperative of a run-on command ("go back push the chair").
PHRASE_FINAL_ADVERBS = {"there", "here", "back", "again", "away", "around", "left", "right", "forward"}


def run_on_boundaries(words: list[Any], lexicon: Any) -> list[int]:
    """Indices (0-based) where a new imperative starts inside one tagged sentence of a command written
    without punctuation: a base-form verb right after a word that ends a phrase (a noun, an adjective, a
    number, "there", "back"), as in "go to the red room push the chair" or "avoid yellow find green".

    The part before the cut must have a verb of the lexicon (not a vocative: "robot c move ..."). A verb
    after an agent ("let the robot go"), a pronoun, a particle, "to" or an auxiliary does not start a
    sentence, and neither does a participle or a gerund ("go to the blue room avoiding the red room").
    """
    cuts = []
    for i in range(1, len(words) - 1):
        w, prev = words[i], words[i - 1]
        if w.upos != "VERB" or w.xpos != "VB":
            continue
        final = prev.upos in ("NOUN", "PROPN", "ADJ", "NUM") or (
            prev.upos == "ADV" and prev.text.lower() in PHRASE_FINAL_ADVERBS
        )
        start = cuts[-1] if cuts else 0
        has_verb = any(
            v.upos == "VERB" and lexicon.is_verb(v.lemma or "") for v in words[start:i]
        )  # not a vocative ("robot c move ...")
        if final and has_verb and prev.text.lower() not in AGENT_NOUNS and i - start > 1:
            cuts.append(i)
    return cuts


def split_run_ons(doc: Any, lexicon: Any) -> tuple[Any, int]:
    """The tagged document with each run-on command split into sentences (see :func:`run_on_boundaries`),
    and the number of splits; a sentence with multi-word tokens is left as it is."""
    from stanza.models.common.doc import Document

    sentences, splits = [], 0
    for sentence in doc.sentences:
        rows = sentence.to_dict()
        cuts = (
            run_on_boundaries(sentence.words, lexicon) if len(sentence.tokens) == len(sentence.words) else []
        )
        if not cuts:  # as it is: renumbering would turn a multi-word token's row ("don't") into a word
            sentences.append(rows)
            continue
        bounds = [0, *cuts, len(rows)]
        for a, b in itertools.pairwise(bounds):
            sentences.append([dict(row, id=k + 1) for k, row in enumerate(rows[a:b])])
        splits += len(cuts)
    if not splits:
        return doc, 0
    return Document(sentences, text=doc.text), splits


SUBJECT_RELS = ("nsubj", "csubj", "expl")


def restore_null_subjects(parse: Parse, is_predicate) -> Parse:
    """Mark every predicate without a subject (imperatives, coordinated VPs) as having the agent "you".

    A coordinated verb inherits its first conjunct's subject ("the robot goes to A and enters B"); other
    subject-less predicates (imperatives: "go to A") get the implicit addressee, recorded in
    ``restored_subjects``. Subjects of finite clauses are kept as they are.
    """
    for w in parse:
        if not is_predicate(w):
            continue
        if any(c.rel in SUBJECT_RELS for c in parse.children(w.id)):
            continue
        if w.rel == "conj" and any(c.rel in SUBJECT_RELS for c in parse.children(w.head)):
            continue
        parse.restored_subjects.append(w.id)
    return parse
