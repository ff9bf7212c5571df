"""Merging readings whose formulas have the same language (minimal DFAs over the union of their atoms)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rbplatform.translate import same_meaning

if TYPE_CHECKING:
    from rbplatform.logic import Formula

equivalent = same_meaning  # the translator interface's merge test (rbplatform/translate.py)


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
