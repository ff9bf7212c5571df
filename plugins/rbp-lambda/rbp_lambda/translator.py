"""The ``lambda`` translator: lexicon lookup, CCG chart parsing, β-reduction, grounding, reading merging.

>>> from rbp_babyai.vocabulary import VOCABULARY
>>> t = LambdaTranslator().translate("go to a box and immediately open it", VOCABULARY)
>>> str(t.formula)
'F(at_box & X opened_box)'
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, replace
from pathlib import Path

from rbp_lambda import formula as fm
from rbp_lambda.categories import Atom
from rbp_lambda.chart import MAX_TERM_SIZE, Chart, ChartOverflow, Item
from rbp_lambda.ground import PLACE_PREFIX, Grounder, GroundingError
from rbp_lambda.lexicon import Entry, Lexicon, default_lexicon, lexicon_from_file, tokenize
from rbp_lambda.readings import merge
from rbp_lambda.terms import App, Const, E, T, normalize
from rbplatform.logic import Formula
from rbplatform.translate import Reading, Translation, TranslationError
from rbplatform.vocabulary import Vocabulary

TRUE = Const("true", T)

TRAILING = frozenset(".!?")
SENTENCE = Atom("S")
MAX_WORDS = 100  # chart parsing is cubic in the words, and the terms recurse as deep as the sentence nests


@dataclass
class _Sentence:
    text: str
    words: list[str]
    spans: list[tuple[int, int]]  # character span of each word

    def chars(self, span: tuple[int, int] | None) -> tuple[int, int] | None:
        if span is None or not self.words:
            return None
        start, end = span
        if start >= len(self.words):
            return (len(self.text), len(self.text))
        return (self.spans[start][0], self.spans[max(start, end - 1)][1])


class LambdaTranslator:
    """English -> LTLf through a typed λ-calculus lexicon (``lexicon.yaml``) and a CCG chart parser.

    Every analysis of the sentence is reduced and grounded; readings with the same language are merged and
    scored (the scores of a sentence's readings sum to 1), best first. ``max_readings`` caps how many are kept
    and readings scoring under ``min_ratio`` times the best one are dropped before merging. The best reading
    carries the full derivation (lexical entries, each combination with its β-steps, pronouns, grounding);
    the others carry their bracketing and grounding.
    """

    name = "lambda"

    def __init__(self, lexicon: str | Path | None = None, max_readings: int = 8, min_ratio: float = 0.01):
        self.lexicon = default_lexicon() if lexicon is None else lexicon_from_file(lexicon)
        self.max_readings = int(max_readings)
        self.min_ratio = float(min_ratio)
        self._domain_lexicons: dict[int, tuple[Vocabulary, Lexicon]] = {}

    # --- the domain's own words ---
    def domain_lexicon(self, vocabulary: Vocabulary) -> Lexicon:
        """The lexicon plus one noun per proposition name the static lexicon cannot already read."""
        cached = self._domain_lexicons.get(id(vocabulary))
        if cached is not None and cached[0] is vocabulary:
            return cached[1]
        known = self.lexicon.words
        patterns = [
            re.compile(re.escape(t).replace(r"\{0\}", "(.+)").replace(r"\{1\}", "(.+)"))
            for ts in self.lexicon.plain_names.values()
            for t in ts
        ]
        extra = []
        for prop, names in vocabulary.propositions.items():
            for name in names:
                words = tuple(tok for tok, _, _ in tokenize(name))
                text = " ".join(words)
                readable = any(
                    (m := p.fullmatch(text)) and all(w in known for g in m.groups() for w in g.split())
                    for p in patterns
                )
                if words and not readable:
                    extra.append(Entry(words, Atom("N"), Const(PLACE_PREFIX + prop, E), 1.0))
        lexicon = replace(self.lexicon, entries=self.lexicon.entries + extra) if extra else self.lexicon
        if len(self._domain_lexicons) > 32:
            self._domain_lexicons.clear()
        self._domain_lexicons[id(vocabulary)] = (vocabulary, lexicon)
        return lexicon

    # --- pipeline ---
    def _sentence(self, text: str, lexicon: Lexicon) -> _Sentence:
        tokens = [t for t in tokenize(text) if t[0] not in lexicon.ignore]
        while tokens and tokens[-1][0] in TRAILING:
            tokens.pop()
        return _Sentence(text, [t[0] for t in tokens], [(t[1], t[2]) for t in tokens])

    def _parse_failure(self, sent: _Sentence, chart: Chart, lexicon: Lexicon) -> TranslationError:
        if chart.uncovered:
            i = chart.uncovered[0]
            close = difflib.get_close_matches(sent.words[i], sorted(lexicon.words), n=3, cutoff=0.75)
            hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
            return TranslationError(
                f"unknown word {sent.words[i]!r}{hint}", sent.text, sent.chars((i, i + 1))
            )
        reach = chart.reach()
        if reach >= chart.n:
            cats = sorted({str(it.category) for it in chart.spanning()})
            return TranslationError(
                f"not a complete instruction: the sentence reads only as {', '.join(cats)}, not as a task",
                sent.text,
                sent.chars((0, chart.n)),
            )
        return TranslationError(
            f"cannot fit {sent.words[reach]!r} into an instruction with what comes before it",
            sent.text,
            sent.chars((reach, reach + 1)),
        )

    def translate(self, text: str, vocabulary: Vocabulary) -> Translation:
        lexicon = self.domain_lexicon(vocabulary)
        sent = self._sentence(text, lexicon)
        if not sent.words:
            raise TranslationError("empty sentence", text, None)
        if len(sent.words) > MAX_WORDS:
            raise TranslationError(
                f"the sentence is too long: {len(sent.words)} words, the lambda translator reads at most "
                f"{MAX_WORDS}; split it into shorter sentences",
                text,
                sent.chars((MAX_WORDS, MAX_WORDS + 1)),
            )
        try:
            chart = Chart(sent.words, lexicon).parse()
        except ChartOverflow as exc:
            raise TranslationError(
                "too long or too ambiguous to analyse: the readings of this phrase pass the chart's budget "
                f"of {MAX_TERM_SIZE:,} λ-term symbols; split it into shorter sentences",
                text,
                sent.chars((exc.start, exc.end)),
            ) from None
        analyses = chart.complete(SENTENCE)
        if not analyses:
            raise self._parse_failure(sent, chart, lexicon)
        grounded: dict[Formula, tuple[float, Item, list[str]]] = {}
        errors: list[GroundingError] = []
        for item in analyses:  # best first: stop once the rest cannot make the cut
            if grounded and item.score < self.min_ratio * max(v[0] for v in grounded.values()):
                break
            grounder = Grounder(lexicon, vocabulary, sent.words)
            try:
                formula = grounder.ground(normalize(App(item.term, TRUE)))
            except GroundingError as exc:
                errors.append(exc)
                continue
            key = fm.to_logic(formula)
            if key not in grounded or grounded[key][0] < item.score:  # a meaning scores as its best analysis
                grounded[key] = (item.score, item, grounder.steps)
        if not grounded:
            err = errors[0]
            raise TranslationError(err.reason, text, sent.chars(err.span))
        ranked = sorted(grounded.items(), key=lambda kv: -kv[1][0])
        floor = self.min_ratio * ranked[0][1][0]
        kept = [(k, v[0]) for k, v in ranked if v[0] >= floor][: self.max_readings]
        classes = merge(kept)
        total = sum(score for _, score, _ in classes)
        readings = []
        for rank, (key, score, merged) in enumerate(classes):
            _, item, steps = grounded[key]
            derivation = (
                derive(item, sent.words) if rank == 0 else [f"analysis: {bracketing(item, sent.words)}"]
            )
            derivation += [f"ground: {s}" for s in steps] + [f"formula: {key}"]
            derivation += [f"merged (same language): {m}" for m in merged]
            readings.append(Reading(key, score / total, tuple(derivation)))
        return Translation(text, tuple(readings), self.name, {"analyses": len(analyses)})


def bracketing(item: Item, words: list[str]) -> str:
    """``[[go to [a box]] [and [immediately [open it]]]]``: the analysis as nested brackets."""
    if not item.children:
        return " ".join(words[item.start : item.end])
    if len(item.children) == 1:
        return bracketing(item.children[0], words)
    return "[" + " ".join(bracketing(c, words) for c in item.children) + "]"


def derive(item: Item, words: list[str]) -> list[str]:
    """The derivation of ``item`` for people: lexical entries, rule applications with their β-steps."""
    lines: list[str] = []

    def phrase(it: Item) -> str:
        return " ".join(words[it.start : it.end])

    def walk(it: Item) -> None:
        for child in it.children:
            walk(child)
        if it.rule == "lex":
            lines.append(f"lexicon: {phrase(it)!r} ⊢ {it.category} : {it.term}")
            return
        steps: list[str] = []
        if it.rule in (">", "<"):
            left, right = it.children
            functor, arg = (left, right) if it.rule == ">" else (right, left)
            normalize(App(functor.term, arg.term), steps.append)
            lines.append(f"{it.rule} {phrase(it)!r} ⊢ {it.category}")
        else:
            child = it.children[0]
            normalize(App(it.entry.sem, child.term), steps.append)  # type: ignore[union-attr]
            lines.append(f"{it.rule}: {phrase(it)!r} {child.category} ⇒ {it.category}")
        lines.extend(f"    {s}" for s in steps)

    walk(item)
    final: list[str] = []
    normalize(App(item.term, TRUE), final.append)
    lines.append("sentence: apply to true")
    lines.extend(f"    {s}" for s in final)
    return lines
