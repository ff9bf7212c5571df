"""Language equivalence of formulas and DFAs, and the shortest trace that tells two languages apart.

Two formulas are equivalent when they accept the same non-empty finite traces; they are compared through
their minimal DFAs over the union of their atoms (so a formula that mentions an extra atom is different
unless that atom makes no difference).

>>> equivalent("F a & F b", "F(a & F b) | F(b & F a)")
True
>>> shortest_difference("F a", "G a")
[[], ['a']]
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from functools import lru_cache

from rbplatform.errors import RbpError

from .compiler import compile_dfa
from .dfa import DFA
from .parser import parse
from .syntax import Formula

MAX_ATOMS = 16  # 2**16 valuations per pair of states: more than any sentence of ours needs

Trace = list[list[str]]


class UndecidedError(RbpError):
    """Two formulas too large to compare (more than :data:`MAX_ATOMS` atoms together)."""


def distinguishing_trace(a: DFA, b: DFA) -> Trace | None:
    """The shortest non-empty trace accepted by exactly one of ``a`` and ``b`` (same atoms), or None.

    Breadth-first search of the product automaton; each step is a set of true atoms, listed sorted.
    Among traces of the same length, valuations with fewer true atoms are tried first.
    """
    if tuple(a.atoms) != tuple(b.atoms):
        raise ValueError(f"the DFAs have different atoms: {a.atoms} vs {b.atoms}")
    atoms = list(a.atoms)
    valuations = sorted(range(2 ** len(atoms)), key=lambda v: (v.bit_count(), v))
    acc_a, acc_b = set(a.accepting), set(b.accepting)
    start = (a.initial, b.initial)
    parent: dict[tuple[int, int], tuple[tuple[int, int], int] | None] = {start: None}
    queue = deque([start])
    while queue:
        pair = queue.popleft()
        row_a, row_b = a.transitions[pair[0]], b.transitions[pair[1]]
        for v in valuations:
            nxt = (row_a[v], row_b[v])
            if (nxt[0] in acc_a) != (nxt[1] in acc_b):
                return _trace(parent, pair, v, atoms)
            if nxt not in parent:
                parent[nxt] = (pair, v)
                queue.append(nxt)
    return None


def _trace(parent, pair, last: int, atoms: Sequence[str]) -> Trace:
    steps = [last]
    while parent[pair] is not None:
        pair, v = parent[pair]
        steps.append(v)
    steps.reverse()
    return [[atoms[i] for i in range(len(atoms)) if v >> i & 1] for v in steps]


def _formula(f: Formula | str) -> Formula:
    return parse(f) if isinstance(f, str) else f


@lru_cache(maxsize=8192)
def _dfa(formula: Formula, atoms: tuple[str, ...]) -> DFA:
    return compile_dfa(formula, atoms=list(atoms))


@lru_cache(maxsize=8192)
def _difference(f: Formula, g: Formula) -> tuple[tuple[str, ...], ...] | None:
    atoms = tuple(sorted(f.atoms | g.atoms))
    if len(atoms) > MAX_ATOMS:
        raise UndecidedError(f"cannot compare formulas over {len(atoms)} atoms (at most {MAX_ATOMS})")
    trace = distinguishing_trace(_dfa(f, atoms), _dfa(g, atoms))
    return None if trace is None else tuple(tuple(step) for step in trace)


def shortest_difference(f: Formula | str, g: Formula | str) -> Trace | None:
    """The shortest trace on which ``f`` and ``g`` disagree, or None when they are equivalent.

    Raises :class:`UndecidedError` over more than :data:`MAX_ATOMS` atoms, and the compiler's errors.
    """
    f, g = _formula(f), _formula(g)
    if f is g:
        return None
    trace = _difference(f, g)
    return None if trace is None else [list(step) for step in trace]


def equivalent(f: Formula | str, g: Formula | str) -> bool:
    """Whether ``f`` and ``g`` accept the same non-empty finite traces (see :func:`shortest_difference`)."""
    return shortest_difference(f, g) is None
