"""The contract of a ``rbplatform.translators`` plugin, as tests that a translator's test module subclasses.

>>> class TestSequence(TranslatorContract):
...     plugin, fluents = "sequence", "corridor"
...     sentences = [("visit the red cell, then the blue cell", "F(at_red & F at_blue)")]
...     untranslatable = ["visit the moon"]

Example-based on purpose: the property-based fuzzing of the built-in translators lives in ``tests/fuzz``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import pytest

from rbplatform.logic import Formula, equivalent, shortest_difference
from rbplatform.testing.common import Contract, attempt, expect, fail, load_plugin, qualified
from rbplatform.translate import Translation, TranslationError, Translator
from rbplatform.vocabulary import Vocabulary

#: strings that are no instruction: a translator answers each with a Translation or a TranslationError
JUNK: tuple[str, ...] = (
    "",
    " ",
    "\n\t",
    ".",
    ",,, ;",
    "?!",
    "then",
    "and and and",
    "the the the",
    "go to",
    "not",
    "1234",
    "ünïcödé ☃ →",
    "GO TO THE",
    "x" * 300,
    "(((",
    "F(a & X b)",
)


def _ids(texts: Sequence[str]) -> list[str]:
    return [repr(t[:40]) + ("..." if len(t) > 40 else "") for t in texts]


class TranslatorContract(Contract):
    """Tests of the translator contract (``rbplatform/translate.py``); subclass it as ``Test…`` and set:

    ``plugin`` (the ``rbplatform.translators`` name), optionally ``options`` (the factory's keyword options,
    or override :meth:`translator_options`), the domain — ``fluents`` (a fluents plugin whose vocabulary is
    used) or ``vocabulary`` — ``sentences`` (``(sentence, gold formula or None)`` pairs it must translate),
    ``untranslatable`` (sentences it must refuse with ``TranslationError``) and optionally ``junk``.
    """

    plugin: ClassVar[str]
    options: ClassVar[Mapping[str, Any]] = {}
    fluents: ClassVar[str | None] = None
    vocabulary: ClassVar[Vocabulary | None] = None
    sentences: ClassVar[Sequence[tuple[str, str | None]]] = ()
    untranslatable: ClassVar[Sequence[str]] = ()
    junk: ClassVar[Sequence[str]] = JUNK

    def pytest_generate_tests(self, metafunc: pytest.Metafunc) -> None:
        cls = metafunc.cls
        if "sentence_and_gold" in metafunc.fixturenames:
            pairs = list(cls.sentences)
            metafunc.parametrize("sentence_and_gold", pairs, ids=_ids([s for s, _ in pairs]))
        if "refused" in metafunc.fixturenames:
            metafunc.parametrize("refused", list(cls.untranslatable), ids=_ids(cls.untranslatable))
        if "junk_text" in metafunc.fixturenames:
            metafunc.parametrize("junk_text", list(cls.junk), ids=_ids(cls.junk))

    @classmethod
    def translator_options(cls) -> dict[str, Any]:
        """The factory's keyword options (``options``); override to compute them (or to skip the tests)."""
        return dict(cls.options)

    @pytest.fixture(scope="class")
    @classmethod
    def translator(cls) -> Translator:
        """The translator, made once per test class through the registry."""
        return load_plugin("translators", cls.plugin)(**cls.translator_options())

    @pytest.fixture(scope="class")
    @classmethod
    def domain(cls) -> Vocabulary:
        """The vocabulary the sentences are translated into: ``fluents``' or ``vocabulary``."""
        if cls.fluents is not None:
            vocabulary = load_plugin("fluents", cls.fluents).vocabulary()
        elif cls.vocabulary is not None:
            vocabulary = cls.vocabulary
        else:
            fail("the contract names a domain", f"{cls.__name__} sets neither fluents nor vocabulary")
        expect(
            isinstance(vocabulary, Vocabulary),
            "the domain is a rbplatform.vocabulary.Vocabulary",
            f"{type(vocabulary).__name__}",
        )
        return vocabulary

    # -- checks ----------------------------------------------------------------------------------------
    def _check_translation(self, translator: Translator, result: Any, text: str, domain: Vocabulary) -> None:
        where = f"{self.plugin} on {text!r}"
        expect(
            isinstance(result, Translation),
            "translate() returns a rbplatform.translate.Translation",
            f"{where}: {type(result).__name__}",
        )
        expect(
            len(result.readings) > 0 and all(isinstance(r.formula, Formula) for r in result.readings),
            "a translation has readings, each with a Formula",
            f"{where}: {result.readings!r}",
        )
        expect(result.text == text, "Translation.text is the sentence", f"{where}: {result.text!r}")
        expect(
            result.translator == translator.name,
            "Translation.translator is the translator's name",
            f"{where}: {result.translator!r}, the translator's name is {translator.name!r}",
        )
        for reading in result.readings:
            outside = sorted(a for a in reading.formula.atoms if a not in domain)
            expect(
                not outside,
                "every reading's atoms are in the vocabulary",
                f"{where}: reading {reading.formula} has {outside}, not in {domain.name}",
            )

    def _check_error(self, exc: TranslationError, text: str) -> None:
        where = f"{self.plugin} on {text!r}"
        expect(
            isinstance(exc.reason, str) and bool(exc.reason.strip()),
            "a TranslationError gives a reason",
            f"{where}: {exc.reason!r}",
        )
        if exc.span is not None:
            start, end = exc.span
            expect(
                0 <= start <= end <= len(text),
                "a TranslationError's span lies inside the text",
                f"{where} (length {len(text)}): span {exc.span}; {exc.reason}",
            )

    # -- the contract --------------------------------------------------------------------------------
    def test_factory_returns_a_translator(self, translator: Translator) -> None:
        expect(
            isinstance(translator, Translator) and isinstance(translator.name, str) and bool(translator.name),
            "the factory returns an object with a name and translate(text, vocabulary)",
            f"{self.plugin}: {translator!r}",
        )

    def test_translates_the_sentences(
        self, translator: Translator, domain: Vocabulary, sentence_and_gold: tuple[str, str | None]
    ) -> None:
        sentence, gold = sentence_and_gold
        result, error = attempt(lambda: translator.translate(sentence, domain))
        if error is not None:
            fail("it translates the sentences it must", f"{self.plugin} on {sentence!r}: {qualified(error)}")
        self._check_translation(translator, result, sentence, domain)
        if gold is not None:
            trace = shortest_difference(result.formula, gold)
            expect(
                trace is None,
                "the translation is language-equivalent to the gold formula",
                f"{self.plugin}: {sentence!r} -> {result.formula}, gold {gold}; they differ on the trace "
                f"{trace}\n" + "\n".join(result.derivation),
            )
        again = translator.translate(sentence, domain)
        expect(
            equivalent(again.formula, result.formula),
            "translating a sentence twice gives the same formula",
            f"{self.plugin}: {sentence!r} -> {result.formula}, then {again.formula}",
        )

    def test_refuses_the_untranslatable(
        self, translator: Translator, domain: Vocabulary, refused: str
    ) -> None:
        result, error = attempt(lambda: translator.translate(refused, domain))
        if error is None:
            formula = getattr(result, "formula", result)
            fail("it refuses the untranslatable sentences", f"{self.plugin}: {refused!r} -> {formula}")
        expect(
            isinstance(error, TranslationError),
            "it refuses with TranslationError",
            f"{self.plugin} on {refused!r}: {qualified(error)}",
        )
        self._check_error(error, refused)

    def test_junk_gives_a_translation_or_a_translation_error(
        self, translator: Translator, domain: Vocabulary, junk_text: str
    ) -> None:
        result, error = attempt(lambda: translator.translate(junk_text, domain))
        if error is None:
            self._check_translation(translator, result, junk_text, domain)
            return
        expect(
            isinstance(error, TranslationError),
            "junk gives a Translation or a TranslationError, nothing else",
            f"{self.plugin} on {junk_text!r}: {qualified(error)}",
        )
        self._check_error(error, junk_text)
