"""The ``cfg`` translator: Baby Language sentence -> parse tree -> LTLf over the domain's fluents."""

from __future__ import annotations

from lark.exceptions import VisitError

from rbp_cfg.derivation import derivation
from rbp_cfg.grounding import Grounder
from rbp_cfg.parsing import parse
from rbp_cfg.semantics import BabyLanguageSemantics, Sentence
from rbplatform.translate import Reading, Translation
from rbplatform.vocabulary import Vocabulary


class CfgTranslator:
    """The Baby Language of BabyAI (its grammar, as a lark CFG), with the meaning of minigrid's verifier."""

    name = "cfg"

    def __init__(self, **options: object):
        if options:
            raise TypeError(f"the cfg translator takes no options (got {', '.join(sorted(options))})")

    def analyse(self, text: str, vocabulary: Vocabulary) -> Sentence:
        """The sentence's semantic tree (raises TranslationError at the first word outside the grammar)."""
        tree = parse(text)
        try:
            return BabyLanguageSemantics(Grounder(vocabulary, text), text).transform(tree)
        except VisitError as exc:  # lark wraps what a rule raised (a clause the domain cannot ground)
            raise exc.orig_exc from None

    def translate(self, text: str, vocabulary: Vocabulary) -> Translation:
        sentence = self.analyse(text, vocabulary)
        reading = Reading(sentence.meaning, 1.0, derivation(sentence))
        return Translation(text, (reading,), self.name)
