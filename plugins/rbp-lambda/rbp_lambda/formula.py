"""Grounded formulas as small tuples, with the cheap simplifications of ``true``/``false`` and a printer into
the logic core's syntax (fully parenthesised binary operators, so it re-parses to the intended tree).

>>> show(conj(eventually(atom("at_box")), TRUE))
'F at_box'
"""

from __future__ import annotations

Formula = tuple

TRUE: Formula = ("true",)
FALSE: Formula = ("false",)


def atom(name: str) -> Formula:
    return ("atom", name)


def neg(a: Formula) -> Formula:
    if a == TRUE:
        return FALSE
    if a == FALSE:
        return TRUE
    if a[0] == "not":
        return a[1]
    return ("not", a)


def conj(a: Formula, b: Formula) -> Formula:
    if a in (TRUE, b):
        return b
    if b == TRUE:
        return a
    if FALSE in (a, b):
        return FALSE
    return ("and", a, b)


def disj(a: Formula, b: Formula) -> Formula:
    if a in (FALSE, b):
        return b
    if b == FALSE:
        return a
    if TRUE in (a, b):
        return TRUE
    return ("or", a, b)


def implies(a: Formula, b: Formula) -> Formula:
    if a == TRUE:
        return b
    if a == FALSE or b == TRUE:
        return TRUE
    return ("implies", a, b)


def eventually(a: Formula) -> Formula:
    return a if a in (TRUE, FALSE) or a[0] == "F" else ("F", a)


def always(a: Formula) -> Formula:
    return a if a in (TRUE, FALSE) or a[0] == "G" else ("G", a)


def strong_next(a: Formula) -> Formula:
    return FALSE if a == FALSE else ("X", a)


def until(a: Formula, b: Formula) -> Formula:
    if b in (TRUE, FALSE):
        return b
    if a == TRUE:
        return eventually(b)
    if a == FALSE:
        return b
    return ("U", a, b)


BUILDERS = {
    "not": neg,
    "and": conj,
    "or": disj,
    "implies": implies,
    "F": eventually,
    "G": always,
    "X": strong_next,
    "U": until,
}

_INFIX = {"and": "&", "or": "|", "implies": "->", "U": "U"}


def show(f: Formula, top: bool = True) -> str:
    """The logic core's text form: ``F(at_box & X opened_box)``."""
    op = f[0]
    if op == "atom":
        return f[1]
    if op in ("true", "false"):
        return op
    if op == "not":
        return "!" + show(f[1], False)
    if op in ("F", "G", "X"):
        inner = show(f[1], True)
        return (
            f"{op} {inner}"
            if f[1][0] in ("atom", "true", "false", "not", "F", "G", "X")
            else f"{op}({inner})"
        )
    text = f"{show(f[1], False)} {_INFIX[op]} {show(f[2], False)}"
    return text if top else f"({text})"


def to_logic(f: Formula):
    """The logic core's hash-consed :class:`rbplatform.logic.Formula` for ``f`` (no re-parsing)."""
    from rbplatform.logic import syntax as lx

    op = f[0]
    if op == "atom":
        return lx.atom(f[1])
    if op in ("true", "false"):
        return lx.true if op == "true" else lx.false
    args = [to_logic(a) for a in f[1:]]
    return _LOGIC[op](lx)(*args)


_LOGIC = {
    "not": lambda lx: lx.Not,
    "and": lambda lx: lx.And,
    "or": lambda lx: lx.Or,
    "implies": lambda lx: lx.Implies,
    "F": lambda lx: lx.F,
    "G": lambda lx: lx.G,
    "X": lambda lx: lx.X,
    "U": lambda lx: lx.U,
}


def atoms_of(f: Formula) -> set[str]:
    if f[0] == "atom":
        return {f[1]}
    return set().union(*(atoms_of(a) for a in f[1:] if isinstance(a, tuple)))
