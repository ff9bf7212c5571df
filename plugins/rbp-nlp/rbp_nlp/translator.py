"""The ``nlp`` translator: stanza parse -> clauses and verb frames -> LTL tree -> grounded LTLf formula."""

from __future__ import annotations

import difflib
import os
import re
import time
from typing import Any

from rbp_nlp import models, spatial
from rbp_nlp.clauses import Segmenter
from rbp_nlp.grounding import GroundingError
from rbp_nlp.lexicon import lexicon
from rbp_nlp.semantics import Interpreter, SemanticError
from rbp_nlp.syntax import (
    Parse,
    constrain_tags,
    domain_nouns,
    from_stanza,
    normalise,
    repair_objects,
    restore_null_subjects,
    split_run_ons,
)
from rbp_nlp.tree import to_ltlf
from rbplatform.translate import Reading, Translation, TranslationError
from rbplatform.vocabulary import Vocabulary

TAGGING = "tokenize,mwt,pos,lemma"
MAX_WORDS = 100  # longer inputs are refused: a formula can double in size with each "A and B, then"


class NLPTranslator:
    """Free-form English to LTLf with stanza dependency parses, VerbNet frames and WordNet synonyms (offline).

    Options: ``model_dir`` — a directory of stanza models (else ``$RBP_STANZA_DIR``, else stanza's own
    resources). The models load on the first sentence (or :meth:`load`), once per process.
    """

    name = "nlp"

    def __init__(self, model_dir: str | os.PathLike[str] | None = None, **options: Any):
        if options:
            raise TranslationError(
                f"unknown option(s) for the nlp translator: {', '.join(sorted(options))} (known: model_dir)",
                "",
            )
        self.model_dir = model_dir
        self._pipeline: models.LoadedPipeline | None = None
        self.lexicon = lexicon()
        self.segmenter = Segmenter(self.lexicon)

    def load(self) -> models.LoadedPipeline:
        """Load (or reuse) the stanza pipeline; :class:`models.MissingModelsError` says how to get it."""
        if self._pipeline is None:
            self._pipeline = models.load(self.model_dir)
        return self._pipeline

    @property
    def load_seconds(self) -> float:
        return self.load().load_seconds

    def parse(self, text: str, vocabulary: Vocabulary | None = None) -> Parse:
        """The dependency parse of ``text`` (normalised), with imperative subjects restored.

        Tagging and parsing run as two steps so that the domain can constrain the tags in between: a word the
        vocabulary uses as a noun ("key") is tagged as one, and a sentence-initial verb of the lexicon as a
        verb, before the dependency parser sees them (the small tagger often gets both wrong in commands).
        """
        normalised = normalise(text)
        pipeline = self.load().pipeline
        doc = pipeline.process(normalised, processors=TAGGING)
        constrain_tags(
            doc, domain_nouns(vocabulary, self.lexicon) if vocabulary is not None else set(), self.lexicon
        )
        doc, splits = split_run_ons(doc, self.lexicon)
        doc = pipeline.process(doc, processors="depparse")
        parse = from_stanza(normalised, doc)
        parse.run_on_splits = splits
        is_predicate = lambda w: self.segmenter.is_predicate(parse, w)  # noqa: E731
        repair_objects(parse, is_predicate)
        if getattr(vocabulary, "comparators", ()):
            relations = spatial.find_relations(parse)
            consumed = {c for r in relations for c in r.consumed}
            spatial.attach(
                parse, relations, {w.id for w in parse if is_predicate(w) and w.id not in consumed}
            )
        return restore_null_subjects(parse, is_predicate)

    def translate(self, text: str, vocabulary: Vocabulary) -> Translation:
        from rbplatform.logic import FormulaSyntaxError
        from rbplatform.logic import parse as parse_formula
        from rbplatform.logic.parser import MAX_DEPTH, FormulaTooDeepError

        if not text or not text.strip():
            raise TranslationError("empty sentence", text or "")
        words = list(re.finditer(r"\S+", text))
        if len(words) > MAX_WORDS:
            raise TranslationError(
                f"the sentence is too long: {len(words)} words, the nlp translator reads at most "
                f"{MAX_WORDS}; split it into shorter sentences",
                text,
                words[MAX_WORDS].span(),
            )
        start = time.perf_counter()
        parse = self.parse(text, vocabulary)
        readings: list[tuple[str, tuple[str, ...]]] = []
        for force_any_order in (False, True):
            formula, derivation, heuristic = self._interpret(text, parse, vocabulary, force_any_order)
            if formula not in [r[0] for r in readings]:
                readings.append((formula, derivation))
            if not heuristic:
                break
        out = []
        for i, (formula, derivation) in enumerate(readings):
            try:
                f = parse_formula(formula)
            except FormulaTooDeepError:
                raise TranslationError(
                    f"the sentence's meaning nests more than {MAX_DEPTH} operators deep; "
                    "split it into shorter sentences",
                    text,
                ) from None
            except FormulaSyntaxError as exc:  # a bug here, not the user's: say so plainly
                raise TranslationError(
                    f"internal error: built an invalid formula {formula!r}: {exc}", text
                ) from exc
            out.append(Reading(f, 1.0 if len(readings) == 1 else (0.7 if i == 0 else 0.3), derivation))
        extra = {"seconds": time.perf_counter() - start}
        return Translation(text, tuple(out), self.name, extra)

    def _interpret(self, text: str, parse: Parse, vocabulary: Vocabulary, any_order: bool):
        interp = Interpreter(vocabulary, self.lexicon)
        try:
            clauses = self.segmenter.clauses(parse)
            if not clauses:
                raise SemanticError(
                    "found no instruction (no verb) in the sentence", [w.id for w in parse][:1]
                )
            if any_order:
                interp._sequential_and = lambda a, b: False  # type: ignore[method-assign]
            task = interp.combine(clauses)
        except (GroundingError, SemanticError) as exc:
            raise TranslationError(exc.reason, text, self._span(text, parse, exc.word_ids)) from None
        formula = to_ltlf(task)
        derivation = (
            f"parse: {parse.tree_string()}",
            *(
                [f"run-on command split into {parse.run_on_splits + 1} sentences"]
                if parse.run_on_splits
                else []
            ),
            *(
                f"restored subject 'you' of {parse.words[i].text!r} (imperative)"
                for i in parse.restored_subjects
            ),
            *(
                f"clause {c.lemma} [{', '.join(s.source for s in c.senses[:2]) or 'no VerbNet class'}]"
                f"{' negated' if c.negated else ''}{' ' + c.subordinator if c.subordinator else ''}"
                f"{' ' + c.coordinator if c.coordinator else ''}: "
                + "; ".join(f"{a.role}={'/'.join(p.text for p in a.phrases)}" for a in c.arguments)
                for c in clauses
            ),
            *interp.notes,
            f"tree: {task.describe()}",
            f"formula: {formula}",
        )
        return formula, derivation, interp.heuristic_ands > 0

    @staticmethod
    def _span(text: str, parse: Parse, word_ids: list[int]) -> tuple[int, int] | None:
        ids = [i for i in word_ids if 0 < i < len(parse.words)]
        if not ids:
            return None
        start, end = min(parse.words[i].start for i in ids), max(parse.words[i].end for i in ids)
        if parse.text == text:
            return start, end
        matcher = difflib.SequenceMatcher(None, parse.text, text, autojunk=False)

        def project(pos: int) -> int:
            for a, b, size in matcher.get_matching_blocks():
                if a <= pos < a + size:
                    return b + pos - a
            return min(pos, len(text))

        s, e = project(start), project(max(start, end - 1)) + 1
        return s, max(s + 1, e)
