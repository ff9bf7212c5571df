"""The direct finite-trace semantics of LTLf/LDLf (De Giacomo & Vardi, IJCAI 2013): the reference.

A trace ``π = π(0) … π(n-1)`` is a sequence of sets of true atoms. Formulas are evaluated at positions
``0 … n``, where position ``n`` is the *end*, just after the final position (LDLf steps can reach it; the
LTLf operators are read through their standard LDLf encodings, e.g. ``X φ = <true>(φ & !end)``):

* an atom holds at ``i`` iff ``i < n`` and it is in ``π(i)``; ``last`` holds iff ``i = n - 1``;
* ``X φ``: ``i + 1 < n`` and ``φ`` at ``i + 1``; ``WX φ``: ``i + 1 >= n`` or ``φ`` at ``i + 1``;
* ``F``, ``G``, ``U``, ``R`` quantify over the positions ``i <= j < n``;
* ``<ρ>φ`` / ``[ρ]φ``: ``φ`` at some / every ``j`` with ``(i, j)`` in the relation of ``ρ``, where a
  propositional step ``ψ`` relates ``i`` to ``i + 1`` when ``i < n`` and ``π(i)`` satisfies ``ψ``, a test
  ``ψ?`` relates ``i`` to itself when ``ψ`` holds at ``i``, and ``;``, ``+``, ``*`` are composition, union
  and reflexive-transitive closure.

``evaluate(f, trace)`` is the truth at position 0. For a non-empty trace that is the standard LTLf/LDLf
semantics. For the empty trace, position 0 is the end: ``G a``, ``WX a``, ``!a`` hold; ``a``, ``F a``,
``X a``, ``last`` do not — exactly what the compiled DFA's initial state says.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from . import syntax as s
from .parser import parse

Letter = Iterable[str] | Mapping[str, bool]


def letter_set(letter: Letter) -> frozenset[str]:
    """The true atoms of one step: a set of names or a mapping name -> bool."""
    if isinstance(letter, Mapping):
        return frozenset(k for k, v in letter.items() if v)
    if isinstance(letter, str):
        raise TypeError(f"a trace step is a set of atom names, not the string {letter!r}")
    return frozenset(letter)


def evaluate(formula: s.Formula | str, trace: Sequence[Letter]) -> bool:
    """Whether ``trace`` (a sequence of sets of true atoms) satisfies ``formula`` at its first position."""
    f = parse(formula) if isinstance(formula, str) else formula
    return _Evaluator([letter_set(x) for x in trace]).truth(f)[0]


def evaluate_prefixes(formula: s.Formula | str, trace: Sequence[Letter]) -> list[bool]:
    """``[evaluate(formula, trace[:m]) for m in 0..len(trace)]``: what a DFA reports after each step."""
    f = parse(formula) if isinstance(formula, str) else formula
    letters = [letter_set(x) for x in trace]
    return [_Evaluator(letters[:m]).truth(f)[0] for m in range(len(letters) + 1)]


class _Evaluator:
    """Truth vectors over positions ``0..n`` for each subformula, computed once each."""

    def __init__(self, trace: list[frozenset[str]]):
        self.trace = trace
        self.n = len(trace)
        self.memo: dict[s.Formula, list[bool]] = {}
        self.reach_memo: dict[s.Regex, list[frozenset[int]]] = {}

    def truth(self, f: s.Formula) -> list[bool]:
        """``v[i]`` = whether ``f`` holds at position ``i``, for ``i`` in ``0..n``."""
        if f in self.memo:
            return self.memo[f]
        n, op, args = self.n, f.op, f.args
        positions = range(n + 1)
        if op == s.ATOM:
            v = [i < n and f.name in self.trace[i] for i in positions]
        elif op == s.TRUE:
            v = [True] * (n + 1)
        elif op == s.FALSE:
            v = [False] * (n + 1)
        elif op == s.LAST:
            v = [i == n - 1 for i in positions]
        elif op == s.NOT:
            v = [not x for x in self.truth(args[0])]
        elif op == s.AND:
            a, b = self.truth(args[0]), self.truth(args[1])
            v = [x and y for x, y in zip(a, b, strict=True)]
        elif op == s.OR:
            a, b = self.truth(args[0]), self.truth(args[1])
            v = [x or y for x, y in zip(a, b, strict=True)]
        elif op == s.IMPLIES:
            a, b = self.truth(args[0]), self.truth(args[1])
            v = [(not x) or y for x, y in zip(a, b, strict=True)]
        elif op == s.EQUIV:
            a, b = self.truth(args[0]), self.truth(args[1])
            v = [x == y for x, y in zip(a, b, strict=True)]
        elif op == s.NEXT:
            a = self.truth(args[0])
            v = [i + 1 < n and a[i + 1] for i in positions]
        elif op == s.WEAK_NEXT:
            a = self.truth(args[0])
            v = [i + 1 >= n or a[i + 1] for i in positions]
        elif op == s.EVENTUALLY:
            a = self.truth(args[0])
            v = [any(a[j] for j in range(i, n)) for i in positions]
        elif op == s.ALWAYS:
            a = self.truth(args[0])
            v = [all(a[j] for j in range(i, n)) for i in positions]
        elif op == s.UNTIL:
            a, b = self.truth(args[0]), self.truth(args[1])
            v = [any(b[j] and all(a[k] for k in range(i, j)) for j in range(i, n)) for i in positions]
        elif op == s.RELEASE:
            a, b = self.truth(args[0]), self.truth(args[1])
            v = [all(b[j] or any(a[k] for k in range(i, j)) for j in range(i, n)) for i in positions]
        elif op == s.DIAMOND:
            reach, body = self.reach(args[0]), self.truth(args[1])
            v = [any(body[j] for j in reach[i]) for i in positions]
        elif op == s.BOX:
            reach, body = self.reach(args[0]), self.truth(args[1])
            v = [all(body[j] for j in reach[i]) for i in positions]
        else:
            raise AssertionError(op)
        self.memo[f] = v
        return v

    def reach(self, r: s.Regex) -> list[frozenset[int]]:
        """``reach[i]`` = the positions ``j`` with ``(i, j)`` in the relation of ``r``."""
        if r in self.reach_memo:
            return self.reach_memo[r]
        n, op, args = self.n, r.op, r.args
        positions = range(n + 1)
        if op == s.PROP:
            holds = self.truth(args[0])
            out = [frozenset({i + 1}) if i < n and holds[i] else frozenset() for i in positions]
        elif op == s.TEST:
            holds = self.truth(args[0])
            out = [frozenset({i}) if holds[i] else frozenset() for i in positions]
        elif op == s.SEQ:
            first, second = self.reach(args[0]), self.reach(args[1])
            out = [frozenset().union(*(second[j] for j in first[i])) for i in positions]
        elif op == s.CHOICE:
            a, b = self.reach(args[0]), self.reach(args[1])
            out = [a[i] | b[i] for i in positions]
        elif op == s.STAR:
            step = self.reach(args[0])
            out = []
            for i in positions:
                seen, frontier = {i}, [i]
                while frontier:
                    j = frontier.pop()
                    for k in step[j]:
                        if k not in seen:
                            seen.add(k)
                            frontier.append(k)
                out.append(frozenset(seen))
        else:
            raise AssertionError(op)
        self.reach_memo[r] = out
        return out
