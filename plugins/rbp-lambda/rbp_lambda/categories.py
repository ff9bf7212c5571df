r"""CCG categories: atoms with an optional feature, and slashes.

``X/Y`` wants a Y on its right, ``X\Y`` on its left.

Atoms and their semantic types:

=======  ======  ===========================================================
``S``    ``c``   a task (``t -> t``: takes what must follow, gives the formula)
``P``    ``t``   a condition at one moment; ``P[a]`` an achievement (an event the imperative
                 can ask for), ``P[s]`` a state to maintain or test, ``P[e]`` an event that is
                 only a condition (the imperative does not ask for it)
``NP``   ``e``   a referring expression
``N``    ``e``   a noun (phrase) before its determiner
``NT``   ``e``   the "next to Y" complement of "put"
``UP``   ``e``   a verb particle ("pick it *up*")
=======  ======  ===========================================================

An argument atom without a feature accepts either feature (``P`` matches ``P[a]`` and ``P[s]``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from rbp_lambda.terms import TASK, Arrow, E, T, Type

SEMANTIC_TYPES: dict[str, Type] = {"S": TASK, "P": T, "NP": E, "N": E, "NT": E, "UP": E}


@dataclass(frozen=True)
class Atom:
    name: str
    feature: str | None = None

    def __str__(self) -> str:
        return f"{self.name}[{self.feature}]" if self.feature else self.name


@dataclass(frozen=True)
class Slash:
    result: Category
    direction: str  # "/" (argument on the right) or "\\" (on the left)
    arg: Category

    def __str__(self) -> str:
        res = f"({self.result})" if isinstance(self.result, Slash) else str(self.result)
        arg = f"({self.arg})" if isinstance(self.arg, Slash) else str(self.arg)
        return f"{res}{self.direction}{arg}"


Category = Atom | Slash

_TOKEN = re.compile(r"\s*([A-Z]+(?:\[[a-z]+\])?|[()/\\])")


def parse_category(text: str) -> Category:
    """``(S\\P)/P`` -> Slash(Slash(S, '\\', P), '/', P); slashes associate to the left."""
    tokens = _TOKEN.findall(text)
    if "".join(tokens) != re.sub(r"\s+", "", text):
        raise ValueError(f"malformed category {text!r}")
    pos = 0

    def primary() -> Category:
        nonlocal pos
        tok = tokens[pos]
        pos += 1
        if tok == "(":
            inner = expr()
            if pos >= len(tokens) or tokens[pos] != ")":
                raise ValueError(f"unbalanced parentheses in category {text!r}")
            pos += 1
            return inner
        m = re.fullmatch(r"([A-Z]+)(?:\[([a-z]+)\])?", tok)
        if not m or m.group(1) not in SEMANTIC_TYPES:
            raise ValueError(
                f"unknown category atom {tok!r} in {text!r} (known: {', '.join(SEMANTIC_TYPES)})"
            )
        return Atom(m.group(1), m.group(2))

    def expr() -> Category:
        nonlocal pos
        left = primary()
        while pos < len(tokens) and tokens[pos] in "/\\":
            direction = tokens[pos]
            pos += 1
            left = Slash(left, direction, primary())
        return left

    cat = expr()
    if pos != len(tokens):
        raise ValueError(f"trailing {tokens[pos:]} in category {text!r}")
    return cat


def accepts(wanted: Category, given: Category) -> bool:
    """Whether an argument slot ``wanted`` takes a constituent of category ``given``."""
    if isinstance(wanted, Atom):
        return (
            isinstance(given, Atom)
            and wanted.name == given.name
            and (wanted.feature is None or wanted.feature == given.feature)
        )
    return (
        isinstance(given, Slash)
        and wanted.direction == given.direction
        and accepts(wanted.result, given.result)
        and accepts(wanted.arg, given.arg)
    )


def semantic_type(cat: Category) -> Type:
    if isinstance(cat, Atom):
        return SEMANTIC_TYPES[cat.name]
    return Arrow(semantic_type(cat.arg), semantic_type(cat.result))
