"""Multi-terminal BDDs: the symbolic alphabet of the compiler and of :class:`~rbplatform.logic.DFA`.

A node is an int. Internal nodes test variable ``var[n]`` (an atom index; the order of the variables is
the order of the atoms) and go to ``lo[n]`` when it is false and ``hi[n]`` when it is true. Leaves carry a
value (``value[n]``) and have ``var[n] == LEAF``. Nodes are reduced and shared, so two nodes denote the
same function iff they are the same int.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

LEAF = 1 << 30


class DiagramTooLargeError(Exception):
    """More nodes than the diagram's ``max_nodes`` (a caller turns this into its own error)."""


class MTBDD:
    """A unique table of nodes with memoized binary ``apply``; at most ``max_nodes`` nodes (leaves too)."""

    def __init__(self, max_nodes: int = 1 << 62) -> None:
        self.max_nodes = max_nodes
        self.var: list[int] = []
        self.lo: list[int] = []
        self.hi: list[int] = []
        self.value: list[Hashable] = []
        self._nodes: dict[tuple[int, int, int], int] = {}
        self._leaves: dict[Hashable, int] = {}

    def leaf(self, value: Hashable) -> int:
        n = self._leaves.get(value)
        if n is None:
            n = len(self.var)
            if n >= self.max_nodes:
                raise DiagramTooLargeError(n)
            self.var.append(LEAF)
            self.lo.append(-1)
            self.hi.append(-1)
            self.value.append(value)
            self._leaves[value] = n
        return n

    def leaf_node(self, value: Hashable) -> int | None:
        """The leaf of ``value`` if it exists (without making one)."""
        return self._leaves.get(value)

    def node(self, var: int, lo: int, hi: int) -> int:
        if lo == hi:
            return lo
        key = (var, lo, hi)
        n = self._nodes.get(key)
        if n is None:
            n = len(self.var)
            if n >= self.max_nodes:
                raise DiagramTooLargeError(n)
            self.var.append(var)
            self.lo.append(lo)
            self.hi.append(hi)
            self.value.append(None)
            self._nodes[key] = n
        return n

    def is_leaf(self, n: int) -> bool:
        return self.var[n] == LEAF

    def apply(self, combine: Callable[[Hashable, Hashable], Hashable], a: int, b: int, memo: dict) -> int:
        """The node of ``combine(value_a, value_b)`` pointwise; ``memo`` is one dict per ``combine``."""
        key = (a, b)
        r = memo.get(key)
        if r is not None:
            return r
        var, lo, hi = self.var, self.lo, self.hi
        va, vb = var[a], var[b]
        if va == LEAF and vb == LEAF:
            r = self.leaf(combine(self.value[a], self.value[b]))
        elif va == vb:
            r = self.node(
                va, self.apply(combine, lo[a], lo[b], memo), self.apply(combine, hi[a], hi[b], memo)
            )
        elif va < vb:
            r = self.node(va, self.apply(combine, lo[a], b, memo), self.apply(combine, hi[a], b, memo))
        else:
            r = self.node(vb, self.apply(combine, a, lo[b], memo), self.apply(combine, a, hi[b], memo))
        memo[key] = r
        return r

    def map_leaves(
        self, root: int, f: Callable[[Hashable], Hashable], memo: dict, into: MTBDD | None = None
    ) -> int:
        """The node (in ``into``, default self) of ``f(value)`` pointwise."""
        target = self if into is None else into
        r = memo.get(root)
        if r is not None:
            return r
        if self.var[root] == LEAF:
            r = target.leaf(f(self.value[root]))
        else:
            r = target.node(
                self.var[root],
                self.map_leaves(self.lo[root], f, memo, into),
                self.map_leaves(self.hi[root], f, memo, into),
            )
        memo[root] = r
        return r

    def restrict(self, n: int, var: int, value: bool) -> int:
        """The cofactor of ``n`` with variable ``var`` fixed (``n`` must not test variables above ``var``)."""
        if self.var[n] == var:
            return self.hi[n] if value else self.lo[n]
        return n

    def ite_var(self, var: int, hi: int, lo: int, memo: dict) -> int:
        """The node "if ``var`` then ``hi`` else ``lo``" for any order of ``var`` against the children's."""
        key = (var, hi, lo)
        r = memo.get(key)
        if r is not None:
            return r
        top = min(self.var[hi], self.var[lo])
        if var < top:
            r = self.node(var, lo, hi)
        else:  # split on the children's top variable first
            h0, h1 = self.restrict(hi, top, False), self.restrict(hi, top, True)
            l0, l1 = self.restrict(lo, top, False), self.restrict(lo, top, True)
            r = self.node(top, self.ite_var(var, h0, l0, memo), self.ite_var(var, h1, l1, memo))
        memo[key] = r
        return r

    def leaves_of(self, root: int) -> list[Hashable]:
        """The distinct leaf values below ``root``, in depth-first (false branch first) order."""
        seen: set[int] = set()
        out: list[Hashable] = []
        stack = [root]
        var, lo, hi = self.var, self.lo, self.hi
        while stack:
            n = stack.pop()
            if n in seen:
                continue
            seen.add(n)
            if var[n] == LEAF:
                out.append(self.value[n])
            else:
                stack.append(hi[n])
                stack.append(lo[n])
        return out

    def evaluate(self, root: int, valuation: int) -> Hashable:
        """The leaf value reached by the valuation (bit ``i`` = variable ``i``)."""
        var, lo, hi = self.var, self.lo, self.hi
        n = root
        while var[n] != LEAF:
            n = hi[n] if valuation >> var[n] & 1 else lo[n]
        return self.value[n]
