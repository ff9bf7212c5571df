r"""The text form of λ-terms and types used in the lexicon.

Types: ``e``, ``t``, ``c`` (= ``t -> t``), ``a -> b`` (right-associative), parentheses.
Terms: ``\x:e. at(x)``, ``\A:c. \B:c. \k:t. A(B(k))``; ``f(a, b)`` applies ``f`` to ``a`` then ``b``.
A name bound by an enclosing ``\`` is a variable; any other name is a constant of the signature.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

from rbp_lambda.terms import TASK, App, Arrow, Const, E, Lam, T, Term, Type, Var

_TOKEN = re.compile(r"\s*(->|[\\().,:]|[A-Za-z_][A-Za-z0-9_]*)")


class TermSyntaxError(ValueError):
    """A malformed term or type in the lexicon."""


def _tokens(text: str) -> list[str]:
    tokens, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m:
            raise TermSyntaxError(f"unexpected {text[pos:]!r} in {text!r}")
        tokens.append(m.group(1))
        pos = m.end()
    return tokens


class _Parser:
    def __init__(self, text: str, signature: Mapping[str, Type]):
        self.text, self.signature = text, signature
        self.toks, self.i = _tokens(text), 0

    def peek(self) -> str | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def take(self, expected: str | None = None) -> str:
        tok = self.peek()
        if tok is None or (expected is not None and tok != expected):
            raise TermSyntaxError(f"expected {expected or 'more'} at token {self.i} of {self.text!r}")
        self.i += 1
        return tok

    def done(self) -> None:
        if self.peek() is not None:
            raise TermSyntaxError(f"unexpected {self.peek()!r} in {self.text!r}")

    def type(self) -> Type:
        tok = self.take()
        if tok == "(":
            left = self.type()
            self.take(")")
        elif tok in _BASE:
            left = _BASE[tok]
        else:
            raise TermSyntaxError(f"unknown type {tok!r} in {self.text!r}")
        if self.peek() == "->":
            self.take()
            return Arrow(left, self.type())
        return left

    def term(self, scope: frozenset[str]) -> Term:
        if self.peek() == "\\":
            self.take()
            var = self.take()
            self.take(":")
            ty = self.type()
            self.take(".")
            return Lam(var, ty, self.term(scope | {var}))
        head = self.atom(scope)
        while self.peek() == "(":
            self.take()
            args = [self.term(scope)]
            while self.peek() == ",":
                self.take()
                args.append(self.term(scope))
            self.take(")")
            for arg in args:
                head = App(head, arg)
        return head

    def atom(self, scope: frozenset[str]) -> Term:
        tok = self.take()
        if tok == "(":
            inner = self.term(scope)
            self.take(")")
            return inner
        if tok in scope:
            return Var(tok)
        if tok in self.signature:
            return Const(tok, self.signature[tok])
        raise TermSyntaxError(f"{tok!r} is neither a bound variable nor a constant, in {self.text!r}")


_BASE: dict[str, Type] = {"e": E, "t": T, "c": TASK}


def parse_type(text: str) -> Type:
    p = _Parser(text, {})
    ty = p.type()
    p.done()
    return ty


def parse_term(text: str, signature: Mapping[str, Type]) -> Term:
    p = _Parser(text, signature)
    term = p.term(frozenset())
    p.done()
    return term
