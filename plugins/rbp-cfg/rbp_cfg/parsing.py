"""Parse a Baby Language sentence with the lark grammar in ``baby_language.lark``.

The sentence is lower-cased and split into words and punctuation; each word becomes the grammar terminal it
spells. Parsing is LALR(1), so the first word that cannot continue a grammatical prefix is exactly where the
parser stops; :func:`parse` turns that into a :class:`~rbplatform.translate.TranslationError` with the word's
column, a caret under it and the words that would have fitted.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from functools import cache
from importlib.resources import files

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedToken
from lark.lexer import Lexer

from rbplatform.translate import TranslationError

WORD_RE = re.compile(r"[a-z]+|\S")
UNKNOWN = "UNKNOWN_WORD"

# How an expected terminal reads in an error message (anonymous keywords read as themselves).
TERMINAL_NAMES = {
    "ARTICLE": "an article (the, a)",
    "COLOR": "a colour (red, green, blue, purple, yellow, grey)",
    "DOOR": "door",
    "NOT_DOOR": "ball, box, key, object",
    "SIDE": "left or right",
    "$END": "the end of the sentence",
}
# A keyword that starts a fixed phrase reads as the whole phrase.
PHRASES = {
    ",": "', then'",
    "after": "'after you'",
    "go": "'go to'",
    "pick": "'pick up'",
    "next": "'next to'",
    "in": "'in front of you'",
    "on": "'on your left/right'",
    "behind": "'behind you'",
}


class WordLexer(Lexer):
    """Words of the sentence -> grammar terminals, by a table built once from the grammar's terminals."""

    def __init__(self, lexer_conf):
        self.terminal_of: dict[str, str] = {}
        for terminal in lexer_conf.terminals:
            pattern = terminal.pattern
            if pattern.type == "str":
                self.terminal_of[pattern.value] = terminal.name
            else:  # an alternation of words, e.g. COLOR
                for word in re.findall(r"[a-z]+", pattern.value):
                    if re.fullmatch(pattern.to_regexp(), word):
                        self.terminal_of[word] = terminal.name

    def lex(self, text: str) -> Iterator[Token]:
        for m in WORD_RE.finditer(text):
            word = m.group()
            kind = self.terminal_of.get(word, UNKNOWN)
            yield Token(kind, word, m.start(), 1, m.start() + 1, 1, m.end() + 1, m.end())


@cache
def parser() -> Lark:
    """The LALR(1) parser of the Baby Language (built once per process)."""
    grammar = files("rbp_cfg").joinpath("baby_language.lark").read_text()
    return Lark(
        grammar, parser="lalr", lexer=WordLexer, propagate_positions=True, maybe_placeholders=True, cache=True
    )


def _describe(terminal: str) -> str:
    if terminal in TERMINAL_NAMES:
        return TERMINAL_NAMES[terminal]
    for t in parser().terminals:
        if t.name == terminal and t.pattern.type == "str":
            return PHRASES.get(t.pattern.value, repr(t.pattern.value))
    return terminal


def expected_words(terminals: set[str] | frozenset[str]) -> str:
    """A readable list of what the grammar accepts, in a stable order."""
    names = sorted({_describe(t) for t in terminals}, key=lambda s: (s.startswith("the end"), s))
    return ", ".join(names[:-1]) + (" or " if len(names) > 1 else "") + names[-1] if names else "nothing"


def parse(text: str) -> Tree:
    """The parse tree of ``text``; raises :class:`TranslationError` at the first word that does not fit."""
    lowered = text.lower() if len(text.lower()) == len(text) else text
    if not lowered.strip():
        raise TranslationError("the sentence is empty", text)
    try:
        return parser().parse(lowered)
    except UnexpectedToken as exc:
        raise _error(text, exc) from None


def _error(text: str, exc: UnexpectedToken) -> TranslationError:
    token = exc.token
    # LALR merges look-aheads of similar states; replaying each candidate gives exactly what fits here
    expected = expected_words(exc.interactive_parser.accepts() if exc.interactive_parser else exc.expected)
    if token.type == "$END":
        end = len(text.rstrip())
        return TranslationError(f"the sentence ends too early: expected {expected}", text, (end, end))
    span = (token.start_pos, token.end_pos)
    if token.type == UNKNOWN:
        reason = f"{token.value!r} is not a word of the Baby Language; expected {expected}"
    else:
        reason = f"{token.value!r} does not fit here; expected {expected}"
    return TranslationError(reason, text, span)
