"""``games``: a translator for the restraining-bolt papers' bolts in English, over the games' vocabularies.

It reads three kinds of sentence, each into the papers' formula:

- Breakout: "clear the 3 columns from left to right" (also right to left; rows from bottom to top or top
  to bottom) -> the papers' LDLf formula ``<(!c0&!c1&!c2)*; (c0&!c1&!c2); (c0&!c1&!c2)*; ...; (c0&c1&c2)>tt``
  over ``col_i`` / ``row_j`` (``tt`` written ``true``);
- Sapientino: "bip on red, green and blue in this order" (relaxed: ``<true*; red & bip; true*; ...>true``),
  with "and nowhere else" (strict: ``(!bip)*`` between the bips), "twice on each of" / "three times on each
  of" (each colour bipped that many times in a row) and "never twice on the same cell" (``& !repeat_bip``);
- CocktailParty: "serve exactly one drink and one snack to every person, and never serve alcohol to a
  minor" -> per person p, ``F drink_p & G(drink_p -> WX G !drink_p)`` (and so for snacks) and
  ``G !(minor_p & alcohol_p)``, over the people the vocabulary has.

Anything else is a :class:`~rbplatform.translate.TranslationError` pointing at the words it could not read.

>>> from rbp_games.fluents import SapientinoFluents
>>> sentence = "bip on red, then green, and nowhere else"
>>> str(GamesTranslator().translate(sentence, SapientinoFluents.vocabulary()).formula)
'<(!bip)* ; (red & bip) ; (!bip)* ; (green & bip)>true'
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from rbplatform.logic import parse
from rbplatform.translate import Reading, Translation, TranslationError
from rbplatform.vocabulary import Vocabulary

NUMBERS = {
    w: i for i, w in enumerate(("zero", "one", "two", "three", "four", "five", "six", "seven", "eight"))
}
TIMES = {"once": 1, "twice": 2, "two times": 2, "thrice": 3, "three times": 3}
BREAKOUT = re.compile(
    r"(?:clear|remove|break|destroy)\s+(?:all\s+)?(?:the\s+)?(?:(?P<n>\d+|[a-z]+)\s+)?(?P<what>columns|rows)"
    r"(?:\s+of\s+bricks)?(?:,)?\s+(?:one\s+by\s+one\s+)?from\s+(?:the\s+)?(?P<a>left|right|bottom|top)"
    r"\s+to\s+(?:the\s+)?(?P<b>left|right|bottom|top)",
    re.IGNORECASE,
)
SAPIENTINO = re.compile(
    r"(?:bip|beep)\s+(?:(?P<times>once|twice|thrice|two\s+times|three\s+times)\s+)?(?:on|at)\s+"
    r"(?:each\s+of\s+)?(?P<list>.+?)(?:,?\s+in\s+(?:this|that|the\s+given)\s+order)?"
    r"(?P<strict>,?\s+and\s+nowhere\s+else)?(?P<distinct>,?\s+(?:and\s+)?never\s+twice\s+on\s+the\s+same\s+cell)?",
    re.IGNORECASE,
)
SERVE = re.compile(
    r"(?:serve|give|bring)\s+(?:exactly\s+)?one\s+(?P<k1>drink|snack)(?:\s+and\s+(?:exactly\s+)?one\s+"
    r"(?P<k2>drink|snack))?\s+to\s+(?:every|each)\s+(?:person|guest)",
    re.IGNORECASE,
)
NO_ALCOHOL = re.compile(
    r"(?:and\s+)?(?:never|do\s+not\s+ever|don't\s+ever)\s+(?:serve|give|bring)\s+(?:alcohol|an\s+alcoholic\s+"
    r"drink|alcoholic\s+drinks|beer)\s+to\s+(?:a\s+)?minors?",
    re.IGNORECASE,
)


def progression(order: Sequence[str], everything: Sequence[str]) -> str:
    """``<S0*; S1; S1*; ...; Sn>true``: in stage k the first k atoms of ``order`` are true, the rest false."""
    stages = []
    for k in range(len(order) + 1):
        done = set(order[:k])
        stages.append("(" + " & ".join(a if a in done else f"!{a}" for a in everything) + ")")
    steps = [f"{stages[0]}*"]
    for stage in stages[1:-1]:
        steps += [stage, f"{stage}*"]
    steps.append(stages[-1])
    return f"<{'; '.join(steps)}>true"


class GamesTranslator:
    """The papers' bolts for Breakout, Sapientino and CocktailParty, read from English."""

    name = "games"

    def translate(self, text: str, vocabulary: Vocabulary) -> Translation:
        sentence = text.strip().rstrip(".!").strip()
        start = text.find(sentence) if sentence else len(text)
        for read in (self._breakout, self._sapientino, self._cocktail):
            found = read(sentence, start, text, vocabulary)
            if found is not None:
                formula, steps = found
                return Translation(text, (Reading(parse(formula), 1.0, steps),), self.name)
        end = start + len(sentence.split(" ", 1)[0]) if sentence else start
        raise TranslationError(
            "expected a Breakout ('clear the 3 columns from left to right'), Sapientino ('bip on red, then "
            "green') or CocktailParty ('serve exactly one drink and one snack to every person') bolt",
            text,
            (start, end),
        )

    @staticmethod
    def _need(atoms: Sequence[str], vocabulary: Vocabulary, text: str, span: tuple[int, int]) -> None:
        missing = [a for a in atoms if a not in vocabulary]
        if missing:
            raise TranslationError(f"{vocabulary.name} has no {', '.join(missing)}", text, span)

    def _breakout(
        self, sentence: str, at: int, text: str, vocabulary: Vocabulary
    ) -> tuple[str, tuple] | None:
        m = BREAKOUT.fullmatch(sentence)
        if m is None:
            return None
        what, a, b = m["what"].lower(), m["a"].lower(), m["b"].lower()
        ends = {"left", "right"} if what == "columns" else {"top", "bottom"}

        def span(group: str) -> tuple[int, int]:
            return at + m.start(group), at + m.end(group)

        if {a, b} != ends:
            where = (span("a")[0], span("b")[1])
            raise TranslationError(f"{what} are cleared from {' or '.join(sorted(ends))}", text, where)
        if m["n"] is None:
            raise TranslationError(f"say how many {what} (e.g. 'the 3 {what}')", text, span("what"))
        word = m["n"].lower()
        n = int(word) if word.isascii() and word.isdigit() else NUMBERS.get(word)
        if n is None or not 1 <= n <= 8:
            raise TranslationError(f"expected a number of {what} from 1 to 8", text, span("n"))
        atoms = [f"{'col' if what == 'columns' else 'row'}_{i}" for i in range(n)]
        self._need(atoms, vocabulary, text, (at, at + len(sentence)))
        order = atoms[::-1] if a in ("right", "bottom") else atoms  # row 0 is the top one
        return progression(order, atoms), (f"{what} {a} to {b}: {order}",)

    def _sapientino(
        self, sentence: str, at: int, text: str, vocabulary: Vocabulary
    ) -> tuple[str, tuple] | None:
        m = SAPIENTINO.fullmatch(sentence)
        if m is None:
            return None
        times = TIMES[" ".join(m["times"].lower().split())] if m["times"] else 1
        colours, offset = [], at + m.start("list")
        for piece in re.finditer(r"[^,\s]+", m["list"]):
            word = piece.group().lower()
            if word in ("and", "then"):
                continue
            span = (offset + piece.start(), offset + piece.end())
            if word not in vocabulary or word in ("bip", "repeat_bip"):
                raise TranslationError(f"{piece.group()!r} is no colour of {vocabulary.name}", text, span)
            colours.append(word)
        if not colours:
            return None
        self._need(["bip"], vocabulary, text, (at, at + len(sentence)))
        between = "(!bip)*" if m["strict"] else "true*"
        guard = " & !repeat_bip" if m["distinct"] else ""
        if guard:
            self._need(["repeat_bip"], vocabulary, text, (at + m.start("distinct"), at + m.end("distinct")))
        steps = [f"{between}; ({c} & bip{guard})" for c in colours for _ in range(times)]
        how = f"{'strict' if m['strict'] else 'relaxed'}, {times} bip(s) per colour"
        return f"<{'; '.join(steps)}>true", (f"colours in order: {colours}", how)

    def _cocktail(
        self, sentence: str, at: int, text: str, vocabulary: Vocabulary
    ) -> tuple[str, tuple] | None:
        people = sorted(a.removeprefix("drink_") for a in vocabulary.propositions if a.startswith("drink_"))
        parts, rest, kinds, no_alcohol = [], sentence, [], False
        m = SERVE.match(rest)
        if m is not None:
            kinds = [k.lower() for k in (m["k1"], m["k2"]) if k]
            rest = rest[m.end() :].lstrip(" ,;")
        n = NO_ALCOHOL.match(rest)
        if n is not None:
            no_alcohol, rest = True, rest[n.end() :]
        if m is None and n is None:
            return None
        if rest.strip(" ,;"):
            where = at + len(sentence) - len(rest.lstrip(" ,;"))
            raise TranslationError("expected the end of the sentence", text, (where, at + len(sentence)))
        if not people:
            raise TranslationError(
                f"{vocabulary.name} has no people to serve", text, (at, at + len(sentence))
            )
        for p in people:
            for kind in dict.fromkeys(kinds):
                parts.append(f"F {kind}_{p} & G({kind}_{p} -> WX G !{kind}_{p})")
            if no_alcohol:
                parts.append(f"G !(minor_{p} & alcohol_{p})")
        atoms = {t for p in parts for t in re.findall(r"[a-z]+_[a-z]+", p)}
        self._need(sorted(atoms), vocabulary, text, (at, at + len(sentence)))
        return " & ".join(f"({p})" for p in parts), (
            f"people: {people}",
            f"exactly one: {kinds}",
            f"no alcohol to minors: {no_alcohol}",
        )
