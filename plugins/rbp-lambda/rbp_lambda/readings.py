"""Merging readings whose formulas have the same language (minimal DFAs over the union of their atoms)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rbplatform.errors import RbpError

if TYPE_CHECKING:
    from rbplatform.logic import Formula

MAX_MERGE_ATOMS = 12  # above this, readings are kept apart rather than compared (too costly to decide)


def equivalent(a: Formula | str, b: Formula | str) -> bool:
    """Whether ``a`` and ``b`` accept the same non-empty finite traces; False when too large to say."""
    from rbplatform.logic import equivalent as same_language
    from rbplatform.logic import parse

    a, b = (parse(f) if isinstance(f, str) else f for f in (a, b))
    if len(a.atoms | b.atoms) > MAX_MERGE_ATOMS:
        return False
    try:
        return same_language(a, b)
    except RbpError:  # e.g. over the compiler's state budget: keep both readings
        return False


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
