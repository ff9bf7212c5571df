"""Merging readings whose formulas have the same language (minimal DFAs over the union of their atoms)."""

from __future__ import annotations

from collections import deque
from functools import lru_cache
from typing import TYPE_CHECKING

from rbplatform.errors import RbpError

if TYPE_CHECKING:
    from rbplatform.logic import Formula

MAX_MERGE_ATOMS = 12


@lru_cache(maxsize=4096)
def _dfa(formula: Formula, atoms: tuple[str, ...]):
    from rbplatform.logic import compile_dfa

    return compile_dfa(formula, atoms=list(atoms))


def _formula(f: Formula | str) -> Formula:
    from rbplatform.logic import parse

    return parse(f) if isinstance(f, str) else f


@lru_cache(maxsize=4096)
def equivalent(a: Formula | str, b: Formula | str) -> bool:
    """Whether formulas ``a`` and ``b`` accept the same non-empty finite traces."""
    a, b = _formula(a), _formula(b)
    if a is b:
        return True
    atoms = tuple(sorted(a.atoms | b.atoms))
    if len(atoms) > MAX_MERGE_ATOMS:
        return False  # too large to decide cheaply: keep both readings
    try:
        da, db = _dfa(a, atoms), _dfa(b, atoms)
    except RbpError:  # e.g. over the compiler's state budget: keep both readings
        return False
    acc_a, acc_b = set(da.accepting), set(db.accepting)
    start = (da.initial, db.initial)
    seen, queue = {start}, deque([start])
    while queue:
        qa, qb = queue.popleft()
        row_a, row_b = da.transitions[qa], db.transitions[qb]
        for v in range(2 ** len(atoms)):
            pair = (row_a[v], row_b[v])
            if (pair[0] in acc_a) != (pair[1] in acc_b):
                return False
            if pair not in seen:
                seen.add(pair)
                queue.append(pair)
    return True


def merge(scored: list[tuple[Formula, float]]) -> list[tuple[Formula, float, list[Formula]]]:
    """Group ``(formula, score)`` pairs into language-equivalence classes scored by their best, best first.

    Each class is represented by its best-scored formula and lists the other formulas it absorbed.
    """
    classes: list[tuple[str, float, list[str]]] = []
    for text, score in sorted(scored, key=lambda p: -p[1]):
        for i, (rep, total, merged) in enumerate(classes):
            if rep is text or equivalent(rep, text):
                classes[i] = (rep, max(total, score), merged if rep is text else [*merged, text])
                break
        else:
            classes.append((text, score, []))
    return sorted(classes, key=lambda c: -c[1])
