"""Exact language comparisons of explicit DFAs: product BFS, minimal size, dead states.

Both sides are given as :class:`~reference.ReferenceDFA` (atoms, initial, accepting, dense table); the
compiler's DFA is copied into one by :func:`explicit`. The alphabet of a comparison is every valuation
of the union of both atom sets, so two automata over different atom orders or supersets compare fine.
"""

from __future__ import annotations

from collections.abc import Sequence

from .reference import ReferenceDFA, letter_of


def explicit(dfa) -> ReferenceDFA:
    """A copy of an rbplatform DFA (``atoms``, ``initial``, ``accepting``, ``transitions``)."""
    return ReferenceDFA(
        atoms=tuple(dfa.atoms),
        initial=int(dfa.initial),
        accepting=frozenset(int(s) for s in dfa.accepting),
        transitions=tuple(tuple(int(t) for t in row) for row in dfa.transitions),
    )


def _projection(source: Sequence[str], target: Sequence[str]) -> list[int]:
    """For each valuation over ``target``, the valuation over ``source`` it restricts to."""
    where = [target.index(atom) for atom in source]
    return [sum(1 << i for i, bit in enumerate(where) if v >> bit & 1) for v in range(1 << len(target))]


def distinguishing_trace(a: ReferenceDFA, b: ReferenceDFA) -> list[frozenset[str]] | None:
    """A shortest non-empty trace that exactly one of ``a`` and ``b`` accepts, or None if none exists."""
    alphabet = tuple(sorted(set(a.atoms) | set(b.atoms)))
    project_a, project_b = _projection(a.atoms, alphabet), _projection(b.atoms, alphabet)
    parent: dict[tuple[int, int], tuple[tuple[int, int] | None, int]] = {}
    queue: list[tuple[int, int]] = []
    for v in range(1 << len(alphabet)):
        pair = (a.transitions[a.initial][project_a[v]], b.transitions[b.initial][project_b[v]])
        if pair not in parent:
            parent[pair] = (None, v)
            queue.append(pair)
    for pair in queue:  # breadth first: the first disagreement found has a shortest trace
        if (pair[0] in a.accepting) != (pair[1] in b.accepting):
            trace = []
            node: tuple[int, int] | None = pair
            while node is not None:
                node, v = parent[node]
                trace.append(letter_of(v, alphabet))
            return trace[::-1]
        for v in range(1 << len(alphabet)):
            succ = (a.transitions[pair[0]][project_a[v]], b.transitions[pair[1]][project_b[v]])
            if succ not in parent:
                parent[succ] = (pair, v)
                queue.append(succ)
    return None


def describe_trace(trace: Sequence[frozenset[str]]) -> str:
    return " ".join("{" + ",".join(sorted(letter)) + "}" for letter in trace)


def with_empty_trace(dfa: ReferenceDFA, accepts_empty: bool) -> ReferenceDFA:
    """The same language on non-empty traces, with the empty trace accepted iff ``accepts_empty``.

    A fresh initial state copies the old initial state's row, so no other state changes.
    """
    fresh = dfa.num_states
    return ReferenceDFA(
        atoms=dfa.atoms,
        initial=fresh,
        accepting=dfa.accepting | ({fresh} if accepts_empty else frozenset()),
        transitions=(*dfa.transitions, dfa.transitions[dfa.initial]),
    )


def reachable(dfa: ReferenceDFA) -> list[int]:
    seen = {dfa.initial}
    queue = [dfa.initial]
    for state in queue:
        for target in dfa.transitions[state]:
            if target not in seen:
                seen.add(target)
                queue.append(target)
    return queue


def minimal_size(dfa: ReferenceDFA) -> int:
    """The number of states of the minimal complete DFA of ``dfa``'s language (Moore's refinement)."""
    states = reachable(dfa)
    block = {s: int(s in dfa.accepting) for s in states}
    count = len(set(block.values()))
    while True:
        signature = {s: (block[s], *(block[t] for t in dfa.transitions[s])) for s in states}
        numbering: dict[tuple, int] = {}
        block = {s: numbering.setdefault(signature[s], len(numbering)) for s in states}
        if len(numbering) == count:
            return count
        count = len(numbering)


def dead_states(dfa: ReferenceDFA) -> frozenset[int]:
    """The states from which no accepting state can be reached."""
    predecessors: dict[int, set[int]] = {s: set() for s in range(dfa.num_states)}
    for source, row in enumerate(dfa.transitions):
        for target in row:
            predecessors[target].add(source)
    alive = set(dfa.accepting)
    queue = list(alive)
    for state in queue:
        for source in predecessors[state]:
            if source not in alive:
                alive.add(source)
                queue.append(source)
    return frozenset(range(dfa.num_states)) - alive
