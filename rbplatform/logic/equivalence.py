"""Language equivalence of formulas and DFAs, and the shortest trace that tells two languages apart.

Two formulas (or DFAs) are equivalent when they accept the same non-empty finite traces; they are compared
through their minimal DFAs over the union of their atoms (so a formula that mentions an extra atom is
different unless that atom makes no difference). Restricted to a *domain* — a formula or DFA of the traces an
environment can produce — only the traces the domain accepts count.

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


def distinguishing_trace(a: DFA, b: DFA, domain: DFA | None = None) -> Trace | None:
    """The shortest non-empty trace accepted by exactly one of ``a`` and ``b`` (same atoms), or None.

    With ``domain`` (a DFA over some of their atoms: the traces an environment can produce) only the
    traces it accepts count. Breadth-first search of the product automaton; each step is a set of true
    atoms, listed sorted. Among traces of the same length, valuations with fewer true atoms are tried first.
    """
    if tuple(a.atoms) != tuple(b.atoms):
        raise ValueError(f"the DFAs have different atoms: {a.atoms} vs {b.atoms}")
    atoms = list(a.atoms)
    if domain is not None:
        outside = sorted(set(domain.atoms) - set(atoms))
        if outside:
            raise ValueError(f"the domain's atoms {outside} are not atoms of the DFAs {atoms}")
        domain = domain.with_atoms(atoms)
    valuations = sorted(range(2 ** len(atoms)), key=lambda v: (v.bit_count(), v))
    acc_a, acc_b = set(a.accepting), set(b.accepting)
    in_domain, dead = (set(domain.accepting), set(domain.dead)) if domain is not None else ({0}, set())
    start = (a.initial, b.initial, domain.initial if domain is not None else 0)
    parent: dict[tuple[int, int, int], tuple[tuple[int, int, int], int] | None] = {start: None}
    queue = deque([start])
    while queue:
        triple = queue.popleft()
        row_a, row_b = a.transitions[triple[0]], b.transitions[triple[1]]
        row_d = domain.transitions[triple[2]] if domain is not None else None
        for v in valuations:
            nxt = (row_a[v], row_b[v], row_d[v] if row_d is not None else 0)
            if nxt[2] in dead:
                continue
            if nxt[2] in in_domain and (nxt[0] in acc_a) != (nxt[1] in acc_b):
                return _trace(parent, triple, v, atoms)
            if nxt not in parent:
                parent[nxt] = (triple, v)
                queue.append(nxt)
    return None


def _trace(parent, state, last: int, atoms: Sequence[str]) -> Trace:
    steps = [last]
    while parent[state] is not None:
        state, v = parent[state]
        steps.append(v)
    steps.reverse()
    return [[atoms[i] for i in range(len(atoms)) if v >> i & 1] for v in steps]


@lru_cache(maxsize=8192)
def _dfa(formula: Formula, atoms: tuple[str, ...]) -> DFA:
    return compile_dfa(formula, atoms=list(atoms))


@lru_cache(maxsize=8192)
def _difference(f: Formula, g: Formula, domain: Formula | None = None) -> tuple[tuple[str, ...], ...] | None:
    atoms = _alphabet(f.atoms, g.atoms, domain.atoms if domain is not None else ())
    dom = _dfa(domain, tuple(sorted(domain.atoms))) if domain is not None else None
    trace = distinguishing_trace(_dfa(f, atoms), _dfa(g, atoms), dom)
    return None if trace is None else tuple(tuple(step) for step in trace)


def _alphabet(*atom_sets) -> tuple[str, ...]:
    atoms = tuple(sorted(set().union(*atom_sets)))
    if len(atoms) > MAX_ATOMS:
        raise UndecidedError(f"cannot compare languages over {len(atoms)} atoms (at most {MAX_ATOMS})")
    return atoms


def _over(x: Formula | DFA, atoms: tuple[str, ...]) -> DFA:
    return x.with_atoms(atoms) if isinstance(x, DFA) else _dfa(x, atoms)


def shortest_difference(
    f: Formula | str | DFA, g: Formula | str | DFA, domain: Formula | str | DFA | None = None
) -> Trace | None:
    """The shortest trace on which ``f`` and ``g`` disagree, or None when they are equivalent.

    ``f`` and ``g`` are formulas or DFAs, compared over the union of their atoms. With ``domain`` (the
    traces an environment can produce, as a formula or DFA) only the traces it accepts count: two
    languages that differ only on traces outside it are equivalent. Raises :class:`UndecidedError` over
    more than :data:`MAX_ATOMS` atoms, and the compiler's errors.

    >>> shortest_difference("F b", "F(a & F b)", domain="G(!a -> !b)")   # b never comes without a
    >>> shortest_difference("F b", "F(a & F b)")
    [['b']]
    """
    f, g = _operand(f), _operand(g)
    domain = _operand(domain) if domain is not None else None
    if f is g:
        return None
    if not any(isinstance(x, DFA) for x in (f, g, domain)):
        trace = _difference(f, g, domain)
        return None if trace is None else [list(step) for step in trace]
    atoms = _alphabet(*(x.atoms for x in (f, g, domain) if x is not None))
    dom = domain.with_atoms(atoms) if isinstance(domain, DFA) else None
    if domain is not None and dom is None:
        dom = _dfa(domain, atoms)
    return distinguishing_trace(_over(f, atoms), _over(g, atoms), dom)


def equivalent(
    f: Formula | str | DFA, g: Formula | str | DFA, domain: Formula | str | DFA | None = None
) -> bool:
    """Whether ``f`` and ``g`` accept the same non-empty finite traces (within ``domain`` if given; see
    :func:`shortest_difference`)."""
    return shortest_difference(f, g, domain) is None


def _operand(x: Formula | str | DFA) -> Formula | DFA:
    return parse(x) if isinstance(x, str) else x
