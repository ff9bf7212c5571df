"""Formula → minimal complete DFA, in-process: symbolic derivatives, then symbolic partition refinement.

The construction is formula progression (derivatives) over a symbolic alphabet:

1. The formula is put in negation normal form and interned as a :class:`~rbplatform.logic.terms.Term`;
   its state is the initial state. A state (:mod:`.obligations`) is a Boolean combination of
   *obligations* — non-Boolean terms to be satisfied by the rest of the trace, read from its first
   position, the end position if the rest is empty — kept as a BDD over obligation variables and
   simplified by known implications between them; a state accepts iff it holds at the end.
2. The derivative ``δ(t)`` of an obligation is a multi-terminal BDD over the atoms (:mod:`.mtbdd`) whose
   leaves are the successor states: ``δ(a)`` tests ``a``; ``δ(X φ) = φ & !end``; ``δ(WX φ) = φ | end``;
   ``δ(last) = end``; ``δ(F φ) = δ(φ) | F φ``; ``δ(φ U ψ) = δ(ψ) | (δ(φ) & φ U ψ)``; the duals alike; and
   for LDLf ``δ(<ψ>φ) = ψ ? φ : false`` for a propositional step, ``δ(<ψ?>φ) = δ(ψ) & δ(φ)``,
   ``δ(<ρ;σ>φ) = δ(<ρ><σ>φ)``, ``δ(<ρ+σ>φ) = δ(<ρ>φ) | δ(<σ>φ)`` and
   ``δ(<ρ*>φ) = δ(φ) | δ(<ρ>mark(<ρ*>φ))`` where a mark reached without reading a letter is false
   (true under ``[ρ*]``): the least/greatest fixpoints of De Giacomo & Vardi (2013). A state's
   derivative follows its BDD, ``δ(v ? hi : lo) = δ(v) & δ(hi) | δ(!v) & δ(lo)``; ``&``/``|`` of leaves
   are the states' BDD operations, and every ``δ`` is memoized (per term, per BDD node), so states share
   their work.
3. States are explored breadth first; ``max_states`` bounds them.
4. Moore's partition refinement runs on the BDDs: a state's signature is its BDD with every leaf
   replaced by the leaf's current block, reduced and hash-consed — equal signatures are equal functions
   of the letter, so the fixpoint is the minimal DFA. No dense ``2**k`` alphabet is built at any point.
"""

from __future__ import annotations

import contextlib
import gc
import time
from collections.abc import Iterable, Iterator, Sequence

import numpy as np

from rbplatform.errors import RbpError

from . import syntax as s
from .dfa import DFA, _column_order
from .mtbdd import LEAF, MTBDD, DiagramTooLargeError
from .obligations import FALSE, TRUE, Obligations, State, state_labels
from .parser import parse
from .terms import (
    ALWAYS,
    AND,
    BOX,
    DIA,
    END,
    EVENTUALLY,
    FF,
    LAST,
    LIT,
    MARKF,
    MARKT,
    NEND,
    NEXT,
    NLAST,
    OR,
    RCHOICE,
    RELEASE,
    RPROP,
    RSEQ,
    RSTAR,
    RTEST,
    TT,
    UNTIL,
    WNEXT,
    Term,
    Terms,
)

DEFAULT_MAX_STATES = 100_000
# the successor diagrams may hold this many nodes per allowed state (the families of the benchmark use at
# most about 45 per explored state): the bound that stops a formula whose one state's successors are
# already exponential (``F a1 & ... & F a40``) before it exhausts memory
NODES_PER_STATE = 64
MAX_LABELLED_STATES = 1000  # bigger DFAs get no state labels (they are for people)
# small alphabets are minimized on the dense table with numpy (same result, less Python per state)
DENSE_MAX_ATOMS = 4
DENSE_MAX_ENTRIES = 1 << 18


class TooManyStatesError(RbpError):
    """The construction explored more states than ``max_states`` allows."""


class AtomsError(RbpError):
    """The ``atoms`` given to the compiler do not cover the formula's atoms or repeat one."""


class _Derivatives:
    """``δ`` of terms as MTBDDs, memoized, with ``&``/``|`` of MTBDDs over canonical term leaves."""

    def __init__(self, terms: Terms, max_nodes: int = 1 << 62):
        self.terms = terms
        self.ob = Obligations(terms)
        self.bdd = MTBDD(max_nodes)
        self.tt = self.bdd.leaf(self.ob.true_state)
        self.ff = self.bdd.leaf(self.ob.false_state)
        self._delta: dict[Term, int] = {}
        self._delta_node: dict[int, int] = {}
        self._modal: dict[tuple, int] = {}
        self._strip: dict[Term, Term] = {}
        self._and: dict[int, int] = {}
        self._or: dict[int, int] = {}

    # -------------------------------------------------------------------------- MTBDD connectives
    def conj(self, a: int, b: int) -> int:
        tt, ff = self.tt, self.ff
        if a == b or b == tt:
            return a
        if a == tt:
            return b
        if a == ff or b == ff:
            return ff
        if a > b:
            a, b = b, a
        memo = self._and
        key = a << 32 | b
        r = memo.get(key)
        if r is not None:
            return r
        bdd = self.bdd
        var, lo, hi = bdd.var, bdd.lo, bdd.hi
        va, vb = var[a], var[b]
        if va == LEAF and vb == LEAF:
            r = bdd.leaf(self.ob.state_and(bdd.value[a], bdd.value[b]))
        elif va == vb:
            r = bdd.node(va, self.conj(lo[a], lo[b]), self.conj(hi[a], hi[b]))
        elif va < vb:
            r = bdd.node(va, self.conj(lo[a], b), self.conj(hi[a], b))
        else:
            r = bdd.node(vb, self.conj(a, lo[b]), self.conj(a, hi[b]))
        memo[key] = r
        return r

    def disj(self, a: int, b: int) -> int:
        tt, ff = self.tt, self.ff
        if a == b or b == ff:
            return a
        if a == ff:
            return b
        if a == tt or b == tt:
            return tt
        if a > b:
            a, b = b, a
        memo = self._or
        key = a << 32 | b
        r = memo.get(key)
        if r is not None:
            return r
        bdd = self.bdd
        var, lo, hi = bdd.var, bdd.lo, bdd.hi
        va, vb = var[a], var[b]
        if va == LEAF and vb == LEAF:
            r = bdd.leaf(self.ob.state_or(bdd.value[a], bdd.value[b]))
        elif va == vb:
            r = bdd.node(va, self.disj(lo[a], lo[b]), self.disj(hi[a], hi[b]))
        elif va < vb:
            r = bdd.node(va, self.disj(lo[a], b), self.disj(hi[a], b))
        else:
            r = bdd.node(vb, self.disj(a, lo[b]), self.disj(a, hi[b]))
        memo[key] = r
        return r

    # ------------------------------------------------------------------------------- derivatives
    def leaf(self, t: Term) -> int:
        return self.bdd.leaf(self.ob.state_of(t))

    def delta_state(self, st: State) -> int:
        """The MTBDD of successors of a state."""
        return self.delta_node(st.node)

    def delta_node(self, n: int) -> int:
        """The successors of a state's BDD node: ``δ(v ? hi : lo) = δ(v) & δ(hi) | δ(!v) & δ(lo)``
        (memoized per node, so states share the work of their common sub-diagrams)."""
        if n <= TRUE:
            return self.tt if n == TRUE else self.ff
        r = self._delta_node.get(n)
        if r is not None:
            return r
        ob = self.ob
        v, lo, hi = ob.var[n], ob.lo[n], ob.hi[n]
        # δ(!v) is the pointwise complement of δ(v): the cases with a constant child need one of them
        if lo == FALSE or hi == FALSE:
            r = self._delta_chain(n)
        elif hi == TRUE:
            r = self.disj(self.delta(ob.pos[v]), self.delta_node(lo))
        elif lo == TRUE:
            r = self.disj(self.delta(ob.neg[v]), self.delta_node(hi))
        else:
            r = self.disj(
                self.conj(self.delta(ob.pos[v]), self.delta_node(hi)),
                self.conj(self.delta(ob.neg[v]), self.delta_node(lo)),
            )
        self._delta_node[n] = r
        return r

    def _delta_chain(self, n: int) -> int:
        """``δ`` of a node whose top is a conjunction of literals (nodes with one false child).

        The literals whose derivative reads the letter come first in the variable order; their
        derivatives are folded from the top (so states that share such literals share the folds, by
        the memo of ``conj``), the rest from the bottom (:meth:`delta_node`, memoized per node, so
        states that share a suffix of letter-independent obligations share its successor)."""
        ob, var = self.ob, self.bdd.var
        r, m = self.tt, n
        while True:
            lo, hi = ob.lo[m], ob.hi[m]
            if lo == FALSE:
                t, below = ob.pos[ob.var[m]], hi
            elif hi == FALSE:
                t, below = ob.neg[ob.var[m]], lo
            else:
                break
            d = self._delta.get(t)
            if d is None:
                d = self.delta(t)
            if var[d] == LEAF:
                if m == n:  # a letter-independent literal on top: fold from the bottom
                    return self.conj(d, self.delta_node(below))
                break
            r = self.conj(r, d)
            if r == self.ff:
                return r
            m = below
            if m == TRUE:
                return r
        return self.conj(r, self.delta_node(m))

    def delta(self, t: Term) -> int:
        """The MTBDD of successors of ``t`` after one letter (the letter is a real position)."""
        r = self._delta.get(t)
        if r is not None:
            return r
        terms, bdd, op = self.terms, self.bdd, t.op
        if op in (TT, NEND, MARKT):
            r = self.tt
        elif op in (FF, END, MARKF):
            r = self.ff
        elif op == LIT:
            r = bdd.node(t.a, self.ff, self.tt) if t.b else bdd.node(t.a, self.tt, self.ff)
        elif op == LAST:
            r = self.leaf(terms.end)
        elif op == NLAST:
            r = self.leaf(terms.nend)
        elif op == NEXT:  # φ at the next position, which must exist
            body = t.a
            r = self.leaf(terms.and_((body, terms.nend)) if body.end else body)
        elif op == WNEXT:  # φ at the next position, if there is one
            body = t.a
            r = self.leaf(body if body.end else terms.or_((body, terms.end)))
        elif op == EVENTUALLY:
            r = self.disj(self.delta(t.a), self.leaf(t))
        elif op == ALWAYS:
            r = self.conj(self.delta(t.a), self.leaf(t))
        elif op == UNTIL:
            r = self.disj(self.delta(t.b), self.conj(self.delta(t.a), self.leaf(t)))
        elif op == RELEASE:
            r = self.conj(self.delta(t.b), self.disj(self.delta(t.a), self.leaf(t)))
        elif op == AND:
            r = self.tt
            for c in t.a:
                r = self.conj(r, self.delta(c))
                if r == self.ff:
                    break
        elif op == OR:
            r = self.ff
            for c in t.a:
                r = self.disj(r, self.delta(c))
                if r == self.tt:
                    break
        elif op == DIA:
            r = self._diamond(t.a, t.b)
        elif op == BOX:
            r = self._box(t.a, t.b)
        else:
            raise AssertionError(op)
        self._delta[t] = r
        return r

    def _strip_marks(self, t: Term) -> Term:
        """The continuation term with its loop marks removed (a letter was read: the loop progressed)."""
        r = self._strip.get(t)
        if r is not None:
            return r
        if t.op in (MARKF, MARKT):
            r = self._strip_marks(t.a)
        elif t.op in (DIA, BOX):
            body = self._strip_marks(t.b)
            r = t if body is t.b else self.terms.modal(t.op, t.a, body)
        else:
            r = t
        self._strip[t] = r
        return r

    def _diamond(self, rho, body: Term) -> int:
        key = (DIA, rho, body)
        r = self._modal.get(key)
        if r is not None:
            return r
        terms, op = self.terms, rho.op
        if op == RPROP:
            r = self.conj(self.delta(rho.a), self.leaf(self._strip_marks(body)))
        elif op == RTEST:
            r = self.conj(self.delta(rho.a), self.delta(body))
        elif op == RSEQ:
            r = self._diamond(rho.a, terms.modal(DIA, rho.b, body))
        elif op == RCHOICE:
            r = self.disj(self._diamond(rho.a, body), self._diamond(rho.b, body))
        elif op == RSTAR:
            again = terms.mark(MARKF, terms.modal(DIA, rho, body))
            r = self.disj(self.delta(body), self._diamond(rho.a, again))
        else:
            raise AssertionError(op)
        self._modal[key] = r
        return r

    def _box(self, rho, body: Term) -> int:
        key = (BOX, rho, body)
        r = self._modal.get(key)
        if r is not None:
            return r
        terms, op = self.terms, rho.op
        if op == RPROP:
            r = self.disj(self.delta(terms.neg(rho.a)), self.leaf(self._strip_marks(body)))
        elif op == RTEST:
            r = self.disj(self.delta(terms.neg(rho.a)), self.delta(body))
        elif op == RSEQ:
            r = self._box(rho.a, terms.modal(BOX, rho.b, body))
        elif op == RCHOICE:
            r = self.conj(self._box(rho.a, body), self._box(rho.b, body))
        elif op == RSTAR:
            again = terms.mark(MARKT, terms.modal(BOX, rho, body))
            r = self.conj(self.delta(body), self._box(rho.a, again))
        else:
            raise AssertionError(op)
        self._modal[key] = r
        return r


def _term_id(t: Term) -> int:
    return t.id


def _resolve_atoms(f: s.Formula, atoms: Iterable[str] | None) -> tuple[str, ...]:
    if atoms is None:
        return tuple(sorted(f.atoms))
    atoms = tuple(atoms)
    if len(set(atoms)) != len(atoms):
        dup = sorted({a for a in atoms if atoms.count(a) > 1})
        raise AtomsError(f"atoms list repeats {', '.join(dup)}")
    missing = f.atoms - set(atoms)
    if missing:
        raise AtomsError(f"the formula's atoms {', '.join(sorted(missing))} are not among the given atoms")
    return atoms


def compile_dfa(
    formula: s.Formula | str,
    atoms: Sequence[str] | None = None,
    max_states: int = DEFAULT_MAX_STATES,
) -> DFA:
    """The minimal complete DFA of ``formula``.

    ``atoms`` fixes the alphabet and its bit order (a superset of the formula's atoms, in any order);
    default: the formula's atoms, sorted. Bit ``i`` of a valuation is ``atoms[i]``. The DFA accepts a
    non-empty trace iff :func:`~rbplatform.logic.evaluate` holds on it; its initial state accepts iff the
    formula holds on the empty trace (read at the end position, see docs/logic.md). Raises
    :class:`TooManyStatesError` when more than ``max_states`` states are explored.
    """
    start = time.perf_counter()
    f = parse(formula) if isinstance(formula, str) else formula
    with no_gc():
        # the construction's tables die (by reference counting) when _compile returns, before the
        # collector is back on: otherwise its first young collection would walk all of them
        dfa = _compile(f, atoms, max_states)
    dfa.formula = f
    dfa.compile_seconds = time.perf_counter() - start
    return dfa


def _compile(f: s.Formula, atoms: Sequence[str] | None, max_states: int) -> DFA:
    order = _resolve_atoms(f, atoms)
    terms = Terms(order)
    derivs = _Derivatives(terms, NODES_PER_STATE * max_states + 1024)
    initial = derivs.ob.state_of(terms.from_formula(s.nnf(f)))
    try:
        states, roots = _explore(derivs, initial, max_states, f)
    except DiagramTooLargeError:
        raise TooManyStatesError(
            f"compiling {f} built more than {derivs.bdd.max_nodes:,} decision-diagram nodes for "
            f"{len(derivs.ob._states):,} states (the bound that max_states={max_states} sets) before it "
            "explored them all; raise max_states or simplify the formula"
        ) from None
    if len(order) <= DENSE_MAX_ATOMS and len(states) << len(order) <= DENSE_MAX_ENTRIES:
        dfa = _minimize_dense(derivs.bdd, states, roots, order, derivs.ob)
    else:
        dfa = _minimize(derivs.bdd, states, roots, order, derivs.ob)
    terms.release()
    return dfa


@contextlib.contextmanager
def no_gc() -> Iterator[None]:
    """Pause the cyclic garbage collector: the construction allocates millions of small acyclic objects,
    and each full collection would also walk everything else the process holds (torch's objects)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def _explore(
    derivs: _Derivatives, initial: State, max_states: int, f: s.Formula
) -> tuple[list[State], list[int]]:
    states: list[State] = [initial]
    index: dict[State, int] = {initial: 0}
    roots: list[int] = []
    bdd = derivs.bdd
    var, lo, hi, value = bdd.var, bdd.lo, bdd.hi, bdd.value
    visited: set[int] = set()  # nodes whose leaves are all states already: shared across states
    i = 0
    while i < len(states):
        root = derivs.delta_state(states[i])
        roots.append(root)
        stack = [root]
        while stack:
            n = stack.pop()
            if n in visited:
                continue
            visited.add(n)
            if var[n] != LEAF:
                stack.append(hi[n])
                stack.append(lo[n])
                continue
            succ = value[n]
            if succ not in index:
                index[succ] = len(states)
                states.append(succ)
                if len(states) > max_states:
                    raise TooManyStatesError(
                        f"compiling {f} explored more than max_states={max_states} states "
                        "(before minimization); raise max_states or simplify the formula"
                    )
        i += 1
    return states, roots


def _minimize(bdd: MTBDD, states: list[State], roots: list[int], atoms, ob: Obligations) -> DFA:
    """Partition refinement on the decision diagrams, then the quotient numbered breadth first.

    A state's signature is its diagram with each leaf replaced by the leaf's block, reduced and
    hash-consed (one int). Blocks are split by signature until stable (Moore). Block ids are stable and
    the largest part of a split keeps the old id, so a round only recomputes the signatures of the
    nodes above states whose block changed (Hopcroft's "all but the largest" keeps that small). The
    signature table of the last round *is* the quotient's decision diagram.
    """
    var, lo, hi, value = bdd.var, bdd.lo, bdd.hi, bdd.value
    index = {st: i for i, st in enumerate(states)}
    # the nodes in use; a node's children were made before it, so ids are a bottom-up order
    used: set[int] = set()
    for root in roots:
        stack = [root]
        while stack:
            n = stack.pop()
            if n not in used:
                used.add(n)
                if var[n] != LEAF:
                    stack.append(lo[n])
                    stack.append(hi[n])
    order = sorted(used)
    block = [1 if st.end else 0 for st in states]
    blocks = len(set(block))
    if blocks == 1:
        block = [0] * len(states)
    leaf_state = {n: index[value[n]] for n in order if var[n] == LEAF}
    unique: dict[tuple[int, int, int], int] = {}
    entries: list[tuple[int, int, int]] = []
    sig: dict[int, int] = {}
    for n in order:
        if var[n] == LEAF:
            sig[n] = -1 - block[leaf_state[n]]
        else:
            a, b = sig[lo[n]], sig[hi[n]]
            if a == b:
                sig[n] = a
            else:
                key = (var[n], a, b)
                r = unique.get(key)
                if r is None:
                    r = unique[key] = len(entries)
                    entries.append(key)
                sig[n] = r
    parents: dict[int, list[int]] | None = None
    rooted: dict[int, list[int]] = {}
    for state, root in enumerate(roots):
        rooted.setdefault(root, []).append(state)
    leaf_of_state = {s_: n for n, s_ in leaf_state.items()}
    members: dict[int, list[int]] = {}
    for state, b in enumerate(block):
        members.setdefault(b, []).append(state)
    touched = set(members)  # blocks to (re)split
    while touched:
        changed: list[int] = []
        for b in touched:
            group = members[b]
            if len(group) == 1:
                continue
            parts: dict[int, list[int]] = {}
            for state in group:
                parts.setdefault(sig[roots[state]], []).append(state)
            if len(parts) == 1:
                continue
            pieces = sorted(parts.values(), key=len, reverse=True)
            members[b] = pieces[0]
            for piece in pieces[1:]:
                members[blocks] = piece
                for state in piece:
                    block[state] = blocks
                blocks += 1
                changed.extend(piece)
        if not changed:
            break
        if parents is None:
            parents = {n: [] for n in order}
            for n in order:
                if var[n] != LEAF:
                    parents[lo[n]].append(n)
                    parents[hi[n]].append(n)
        # recompute the signatures above the leaves of the states that moved, bottom-up
        dirty: set[int] = set()
        stack = [leaf_of_state[state] for state in changed if state in leaf_of_state]
        while stack:
            n = stack.pop()
            if n not in dirty:
                dirty.add(n)
                stack.extend(parents[n])
        touched = set()
        for n in sorted(dirty):
            old = sig[n]
            if var[n] == LEAF:
                new = -1 - block[leaf_state[n]]
            else:
                a, b = sig[lo[n]], sig[hi[n]]
                if a == b:
                    new = a
                else:
                    key = (var[n], a, b)
                    new = unique.get(key)
                    if new is None:
                        new = unique[key] = len(entries)
                        entries.append(key)
            if new != old:
                sig[n] = new
                for state in rooted.get(n, ()):
                    touched.add(block[state])
    return _quotient(states, roots, block, sig, entries, atoms, ob)


def _quotient(states, roots, block, sig, entries, atoms, ob: Obligations) -> DFA:
    """The DFA of the blocks: states numbered breadth first from the initial block, nodes copied from
    the final signature table (only those in use)."""
    rep: dict[int, int] = {}
    for i, b in enumerate(block):
        rep.setdefault(b, i)
    number: dict[int, int] = {block[0]: 0}
    order = [block[0]]
    ref: dict[int, int] = {}
    node_var: list[int] = []
    node_lo: list[int] = []
    node_hi: list[int] = []

    def copy(r: int) -> int:
        if r < 0:  # a block
            b = -1 - r
            q = number.get(b)
            if q is None:
                q = number[b] = len(order)
                order.append(b)
            return -1 - q
        out = ref.get(r)
        if out is None:
            v, a, b = entries[r]
            lo_r = copy(a)
            hi_r = copy(b)
            out = ref[r] = len(node_var)
            node_var.append(v)
            node_lo.append(lo_r)
            node_hi.append(hi_r)
        return out

    out_roots: list[int] = []
    k = 0
    while k < len(order):
        out_roots.append(copy(sig[roots[rep[order[k]]]]))
        k += 1
    accepting = [i for i, b in enumerate(order) if states[rep[b]].end]
    labels = None
    if len(order) <= MAX_LABELLED_STATES:
        labels = state_labels(ob, [states[rep[b]] for b in order])
    dfa = DFA(atoms, node_var, node_lo, node_hi, out_roots, accepting, initial=0, labels=labels)
    # minimal: the states that cannot accept are one rejecting state whose every letter loops
    acc = set(accepting)
    dfa.__dict__["dead"] = tuple(q for q, r in enumerate(out_roots) if r == -1 - q and q not in acc)
    return dfa


def _minimize_dense(bdd: MTBDD, states: list[State], roots: list[int], atoms, ob: Obligations) -> DFA:
    """Moore refinement on the dense table (numpy), for small alphabets; numbered like :func:`_quotient`."""
    k = len(atoms)
    width = 1 << k
    var = np.asarray(bdd.var, dtype=np.int64)
    lo = np.asarray(bdd.lo, dtype=np.int64)
    hi = np.asarray(bdd.hi, dtype=np.int64)
    leaf_state = np.full(len(bdd.var), -1, dtype=np.int64)
    for i, st in enumerate(states):
        node = bdd.leaf_node(st)
        if node is not None:  # the initial state may never be a successor
            leaf_state[node] = i
    cur = np.repeat(np.asarray(roots, dtype=np.int64)[:, None], width, axis=1)
    cols = np.arange(width, dtype=np.int64)[None, :]
    for _ in range(k):
        v = var[cur]
        inner = v != LEAF
        if not inner.any():
            break
        bit = (cols >> np.where(inner, v, 0)) & 1
        cur = np.where(inner, np.where(bit == 1, hi[cur], lo[cur]), cur)
    table = leaf_state[cur]
    block = np.asarray([1 if st.end else 0 for st in states], dtype=np.int64)
    count = len(np.unique(block))
    while True:
        # the signature (own block, block of each successor) as one int64 per state, packed in base
        # `count` and renumbered densely whenever the next column would overflow
        key, span = block, count
        for j in range(width):
            if span * count >= 1 << 62:
                _, key = np.unique(key, return_inverse=True)
                span = int(key.max()) + 1
            key = key.reshape(-1) * count + block[table[:, j]]
            span *= count
        _, key = np.unique(key, return_inverse=True)
        block = key.reshape(-1)
        new_count = int(block.max()) + 1
        if new_count == count:
            break
        count = new_count
    _, rep = np.unique(block, return_index=True)  # the first state of each block
    quotient = block[table[rep]]  # [blocks, width], entries are blocks
    rows = quotient[:, _column_order(k)].tolist()  # breadth first in the column order of the DFA
    number = [-1] * count
    first = int(block[0])
    number[first] = 0
    order = [first]
    i = 0
    while i < len(order):
        for b in rows[order[i]]:
            if number[b] < 0:
                number[b] = len(order)
                order.append(b)
        i += 1
    renumber = np.asarray(number, dtype=np.int64)
    dense = renumber[quotient[order]]
    reps = [int(rep[b]) for b in order]
    accepting = [j for j, s_ in enumerate(reps) if states[s_].end]
    labels = None
    if len(order) <= MAX_LABELLED_STATES:
        labels = state_labels(ob, [states[s_] for s_ in reps])
    dfa = DFA._from_dense(atoms, dense, accepting, initial=0, labels=labels)
    # minimal: the states that cannot accept are one rejecting state whose every letter loops
    loops = (dense == np.arange(len(order))[:, None]).all(axis=1)
    acc = set(accepting)
    dfa.__dict__["dead"] = tuple(int(q) for q in np.flatnonzero(loops) if int(q) not in acc)
    return dfa
