"""A small simply typed λ-calculus: types, terms, capture-avoiding substitution and β-reduction.

Base types are ``e`` (entities: objects, places) and ``t`` (truth values, i.e. LTLf formulas); ``c``
abbreviates ``t -> t``, the type of a *task*: a function from what must happen afterwards (the continuation)
to the formula that does the task and then that. Constants carry the token span they came from, so that
grounding can point at words and resolve pronouns by position.

>>> at = Const("at", arrow(E, T))
>>> term = App(Lam("x", E, App(at, Var("x"))), Const("ball", E))
>>> steps = []
>>> str(normalize(term, steps.append))
'at(ball)'
>>> steps
['(λx.at(x))(ball) →β at(ball)']
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field


class TypeMismatch(Exception):
    """A term that is not well typed (a lexicon bug, reported at load time)."""


@dataclass(frozen=True)
class Base:
    name: str

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Arrow:
    arg: Type
    res: Type

    def __str__(self) -> str:
        left = f"({self.arg})" if isinstance(self.arg, Arrow) else str(self.arg)
        return f"{left} -> {self.res}"


Type = Base | Arrow
E, T = Base("e"), Base("t")


def arrow(*types: Type) -> Type:
    """``arrow(e, e, t)`` is ``e -> (e -> t)``."""
    result = types[-1]
    for arg in reversed(types[:-1]):
        result = Arrow(arg, result)
    return result


TASK = arrow(T, T)


@dataclass(frozen=True)
class Var:
    name: str

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Const:
    """A constant of the signature; ``span`` is the (token start, token end) it came from, if any."""

    name: str
    type: Type
    span: tuple[int, int] | None = field(default=None, compare=False)

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Lam:
    var: str
    type: Type
    body: Term

    def __str__(self) -> str:
        return f"λ{self.var}.{self.body}"


@dataclass(frozen=True)
class App:
    fn: Term
    arg: Term

    def __str__(self) -> str:
        head, args = spine(self)
        if isinstance(head, Lam):
            return f"({head})" + "".join(f"({a})" for a in args)
        return f"{head}({', '.join(str(a) for a in args)})"


Term = Var | Const | Lam | App


def spine(term: Term) -> tuple[Term, list[Term]]:
    """``f(a)(b)`` -> ``(f, [a, b])``."""
    args = []
    while isinstance(term, App):
        args.append(term.arg)
        term = term.fn
    return term, args[::-1]


def apply(fn: Term, *args: Term) -> Term:
    for arg in args:
        fn = App(fn, arg)
    return fn


def free_vars(term: Term) -> frozenset[str]:
    if isinstance(term, Var):
        return frozenset((term.name,))
    if isinstance(term, Const):
        return frozenset()
    if isinstance(term, Lam):
        return free_vars(term.body) - {term.var}
    return free_vars(term.fn) | free_vars(term.arg)


_fresh = itertools.count()


def substitute(term: Term, name: str, value: Term, value_free: frozenset[str] | None = None) -> Term:
    """``term[name := value]``, renaming bound variables that would capture a free variable of ``value``."""
    if value_free is None:
        value_free = free_vars(value)
    if isinstance(term, Var):
        return value if term.name == name else term
    if isinstance(term, Const):
        return term
    if isinstance(term, App):
        return App(
            substitute(term.fn, name, value, value_free), substitute(term.arg, name, value, value_free)
        )
    if term.var == name:
        return term
    if term.var in value_free and name in free_vars(term.body):
        fresh = f"{term.var.rstrip('0123456789')}{next(_fresh)}"
        body = substitute(term.body, term.var, Var(fresh), frozenset((fresh,)))
        return Lam(fresh, term.type, substitute(body, name, value, value_free))
    body = substitute(term.body, name, value, value_free)
    return term if body is term.body else Lam(term.var, term.type, body)


def _whnf(term: Term) -> Term:
    while isinstance(term, App):
        fn = _whnf(term.fn)
        if not isinstance(fn, Lam):
            return term if fn is term.fn else App(fn, term.arg)
        term = substitute(fn.body, fn.var, term.arg)
    return term


def _nf(term: Term) -> Term:
    """The normal form by normal-order evaluation, without recording steps (the fast path).

    Subterms that are already normal come back as the same objects, so nothing is rebuilt needlessly.
    """
    term = _whnf(term)
    if isinstance(term, Lam):
        body = _nf(term.body)
        return term if body is term.body else Lam(term.var, term.type, body)
    if isinstance(term, App):
        fn, arg = _nf(term.fn), _nf(term.arg)
        return term if fn is term.fn and arg is term.arg else App(fn, arg)
    return term


def _step(term: Term) -> Term | None:
    """One leftmost-outermost β-contraction, or None when ``term`` is normal."""
    if isinstance(term, App):
        if isinstance(term.fn, Lam):
            return substitute(term.fn.body, term.fn.var, term.arg)
        fn = _step(term.fn)
        if fn is not None:
            return App(fn, term.arg)
        arg = _step(term.arg)
        return None if arg is None else App(term.fn, arg)
    if isinstance(term, Lam):
        body = _step(term.body)
        return None if body is None else Lam(term.var, term.type, body)
    return None


def normalize(term: Term, record: Callable[[str], None] | None = None, limit: int = 10_000) -> Term:
    """The β-normal form (normal order); ``record`` receives ``"before →β after"`` for every step."""
    if record is None:
        return _nf(term)
    for _ in range(limit):
        reduced = _step(term)
        if reduced is None:
            return term
        if record is not None:
            record(f"{term} →β {reduced}")
        term = reduced
    raise RecursionError(f"no β-normal form within {limit} steps: {term}")


def type_of(term: Term, env: dict[str, Type] | None = None) -> Type:
    """The type of ``term``; raises :class:`TypeMismatch` if it has none."""
    env = env or {}
    if isinstance(term, Var):
        if term.name not in env:
            raise TypeMismatch(f"unbound variable {term.name!r}")
        return env[term.name]
    if isinstance(term, Const):
        return term.type
    if isinstance(term, Lam):
        return Arrow(term.type, type_of(term.body, {**env, term.var: term.type}))
    fn = type_of(term.fn, env)
    arg = type_of(term.arg, env)
    if not isinstance(fn, Arrow) or fn.arg != arg:
        raise TypeMismatch(f"cannot apply {term.fn} : {fn} to {term.arg} : {arg}")
    return fn.res


def alpha_key(term: Term) -> str:
    """A string equal for α-equivalent terms (bound variables numbered by depth)."""

    def go(t: Term, bound: dict[str, int]) -> str:
        if isinstance(t, Var):
            return f"#{len(bound) - bound[t.name]}" if t.name in bound else t.name
        if isinstance(t, Const):
            return t.name if t.span is None else f"{t.name}@{t.span[0]}"
        if isinstance(t, Lam):
            return f"λ.{go(t.body, {**bound, t.var: len(bound) + 1})}"
        return f"({go(t.fn, bound)} {go(t.arg, bound)})"

    return go(term, {})
