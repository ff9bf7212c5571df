"""rbp-nlp: an offline NLP translator (stanza parses, VerbNet frames, WordNet synonyms -> LTLf).

>>> from rbp_nlp import NLPTranslator                        # doctest: +SKIP
>>> NLPTranslator().translate("go to the red ball, then pick it up", vocabulary).formula   # doctest: +SKIP
"""

__version__ = "0.1.0"

__all__ = ["NLPTranslator", "__version__"]


def __getattr__(name: str):
    if name == "NLPTranslator":  # imported lazily: importing the package must not import stanza
        from rbp_nlp.translator import NLPTranslator

        return NLPTranslator
    raise AttributeError(name)
