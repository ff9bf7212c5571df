"""Ground a clause in a domain's propositions.

The Baby Language speaks of object descriptions, so a clause names a fluent template applied to
descriptions (``picked_up_{0}`` of ``red_ball``). In an object domain (the BabyAI fluents' vocabulary) that
atom is checked against the domain's templates; in a plain domain (a list of propositions with English
names, such as the one ``rbp eval`` derives from a data set) the proposition is found by its id or by its
English name (``picked_up_red_ball`` is named "picked up red ball").
"""

from __future__ import annotations

from collections.abc import Sequence

from rbplatform.translate import TranslationError
from rbplatform.vocabulary import ObjectDescription, ObjectVocabulary, Vocabulary, words_of

Span = tuple[int, int]


class Grounder:
    """``grounder(template, objects, span) -> atom`` for one vocabulary; raises TranslationError if none."""

    def __init__(self, vocabulary: Vocabulary, text: str):
        self.vocabulary = vocabulary
        self.text = text

    def __call__(self, template: str, objects: Sequence[ObjectDescription], span: Span) -> str:
        atom = template.format(*(o.token for o in objects))
        if atom in self.vocabulary:
            return atom
        if not isinstance(self.vocabulary, ObjectVocabulary):
            named = names_index(self.vocabulary).get(words_of(atom))
            if named is not None:
                return named
        raise self._missing(atom, span)

    def _missing(self, atom: str, span: Span) -> TranslationError:
        vocab = self.vocabulary
        close = vocab.suggest(atom)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        words = self.text[span[0] : span[1]]
        return TranslationError(
            f"{vocab.name} has no proposition {atom!r} for {words!r}{hint}", self.text, span
        )


_INDEX: dict[int, tuple[Vocabulary, dict[str, str]]] = {}


def names_index(vocabulary: Vocabulary) -> dict[str, str]:
    """English name -> proposition of a plain vocabulary (cached for the last few vocabularies)."""
    hit = _INDEX.get(id(vocabulary))
    if hit is not None and hit[0] is vocabulary:
        return hit[1]
    index: dict[str, str] = {}
    for atom, names in vocabulary.propositions.items():
        for name in names:
            index.setdefault(" ".join(name.lower().split()), atom)
    if len(_INDEX) >= 8:
        _INDEX.clear()
    _INDEX[id(vocabulary)] = (vocabulary, index)
    return index
