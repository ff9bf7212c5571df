"""Formula → minimal complete DFA, in-process: symbolic derivatives, then symbolic partition refinement.

The construction is formula progression (derivatives) over a symbolic alphabet:

1. The formula is put in negation normal form and interned as a :class:`~rbplatform.logic.terms.Term`;
   that term is the initial state. A state is a term to be satisfied by the rest of the trace, read from
   its first position — the end position if the rest is empty — so a state accepts iff ``term.end``.
2. The derivative ``δ(t)`` of a state is a multi-terminal BDD over the atoms (:mod:`.mtbdd`) whose leaves
   are the successor states: ``δ(a)`` tests ``a``; ``δ(X φ) = φ & !end``; ``δ(WX φ) = φ | end``;
   ``δ(last) = end``; ``δ(F φ) = δ(φ) | F φ``; ``δ(φ U ψ) = δ(ψ) | (δ(φ) & φ U ψ)``; the duals alike; and
   for LDLf ``δ(<ψ>φ) = ψ ? φ : false`` for a propositional step, ``δ(<ψ?>φ) = δ(ψ) & δ(φ)``,
   ``δ(<ρ;σ>φ) = δ(<ρ><σ>φ)``, ``δ(<ρ+σ>φ) = δ(<ρ>φ) | δ(<σ>φ)`` and
   ``δ(<ρ*>φ) = δ(φ) | δ(<ρ>mark(<ρ*>φ))`` where a mark reached without reading a letter is false
   (true under ``[ρ*]``): the least/greatest fixpoints of De Giacomo & Vardi (2013). ``&``/``|`` of
   leaves are canonical (sorted, flattened, subsumption), and every ``δ`` is memoized per term, so states
   share their BDD nodes.
3. States are explored breadth first; ``max_states`` bounds them.
4. Moore's partition refinement runs on the BDDs: a state's signature is its BDD with every leaf
   replaced by the leaf's current block, reduced and hash-consed — equal signatures are equal functions
   of the letter, so the fixpoint is the minimal DFA. No dense ``2**k`` alphabet is built at any point.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence

from rbplatform.errors import RbpError

from . import syntax as s
from .dfa import DFA
from .mtbdd import LEAF, MTBDD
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
    State,
    Term,
    Terms,
)

DEFAULT_MAX_STATES = 100_000


class TooManyStatesError(RbpError):
    """The construction explored more states than ``max_states`` allows."""


class AtomsError(RbpError):
    """The ``atoms`` given to the compiler do not cover the formula's atoms or repeat one."""


class _Derivatives:
    """``δ`` of terms as MTBDDs, memoized, with ``&``/``|`` of MTBDDs over canonical term leaves."""

    def __init__(self, terms: Terms):
        self.terms = terms
        self.bdd = MTBDD()
        self.tt = self.bdd.leaf(terms.true_state)
        self.ff = self.bdd.leaf(terms.false_state)
        self._delta: dict[Term, int] = {}
        self._delta_state: dict[State, int] = {}
        self._modal: dict[tuple, int] = {}
        self._strip: dict[Term, Term] = {}
        self._and: dict[tuple[int, int], int] = {}
        self._or: dict[tuple[int, int], int] = {}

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
        r = memo.get((a, b))
        if r is not None:
            return r
        bdd = self.bdd
        var, lo, hi = bdd.var, bdd.lo, bdd.hi
        va, vb = var[a], var[b]
        if va == LEAF and vb == LEAF:
            r = bdd.leaf(self.terms.state_and(bdd.value[a], bdd.value[b]))
        elif va == vb:
            r = bdd.node(va, self.conj(lo[a], lo[b]), self.conj(hi[a], hi[b]))
        elif va < vb:
            r = bdd.node(va, self.conj(lo[a], b), self.conj(hi[a], b))
        else:
            r = bdd.node(vb, self.conj(a, lo[b]), self.conj(a, hi[b]))
        memo[(a, b)] = r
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
        r = memo.get((a, b))
        if r is not None:
            return r
        bdd = self.bdd
        var, lo, hi = bdd.var, bdd.lo, bdd.hi
        va, vb = var[a], var[b]
        if va == LEAF and vb == LEAF:
            r = bdd.leaf(self.terms.state_or(bdd.value[a], bdd.value[b]))
        elif va == vb:
            r = bdd.node(va, self.disj(lo[a], lo[b]), self.disj(hi[a], hi[b]))
        elif va < vb:
            r = bdd.node(va, self.disj(lo[a], b), self.disj(hi[a], b))
        else:
            r = bdd.node(vb, self.disj(a, lo[b]), self.disj(a, hi[b]))
        memo[(a, b)] = r
        return r

    # ------------------------------------------------------------------------------- derivatives
    def leaf(self, t: Term) -> int:
        return self.bdd.leaf(self.terms.state_of(t))

    def delta_state(self, st: State) -> int:
        """The MTBDD of successors of a state: ``|`` over its cubes of ``&`` over their terms."""
        r = self._delta_state.get(st)
        if r is not None:
            return r
        r = self.ff
        for cube in st.cubes:
            c = self.tt
            for t in sorted(cube, key=_term_id):
                c = self.conj(c, self.delta(t))
                if c == self.ff:
                    break
            r = self.disj(r, c)
            if r == self.tt:
                break
        self._delta_state[st] = r
        return r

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
    order = _resolve_atoms(f, atoms)
    terms = Terms(order)
    derivs = _Derivatives(terms)
    initial = terms.state_of(terms.from_formula(s.nnf(f)))
    states, roots = _explore(derivs, initial, max_states, f)
    dfa = _minimize(derivs.bdd, states, roots, order, terms)
    dfa.formula = f
    dfa.compile_seconds = time.perf_counter() - start
    return dfa


def _explore(
    derivs: _Derivatives, initial: State, max_states: int, f: s.Formula
) -> tuple[list[State], list[int]]:
    states: list[State] = [initial]
    index: dict[State, int] = {initial: 0}
    roots: list[int] = []
    leaves_of = derivs.bdd.leaves_of
    i = 0
    while i < len(states):
        root = derivs.delta_state(states[i])
        roots.append(root)
        for succ in leaves_of(root):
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


def _minimize(bdd: MTBDD, states: list[State], roots: list[int], atoms, terms: Terms) -> DFA:
    """Moore refinement on the decision diagrams, then the quotient numbered breadth first."""
    var, lo, hi, value = bdd.var, bdd.lo, bdd.hi, bdd.value
    index = {st: i for i, st in enumerate(states)}
    leaf_state = {bdd.leaf(st): i for i, st in enumerate(states)}
    block = [1 if st.end else 0 for st in states]
    count = len(set(block))
    while True:
        signature = _Signatures(var, lo, hi, leaf_state, block)
        numbering: dict[tuple[int, int], int] = {}
        block = [
            numbering.setdefault((block[i], signature(roots[i])), len(numbering)) for i in range(len(states))
        ]
        if len(numbering) == count:
            break
        count = len(numbering)
    del value
    return _build(bdd, states, roots, block, index, atoms, terms)


class _Signatures:
    """A state's decision diagram with each leaf replaced by its block, reduced and numbered."""

    def __init__(self, var, lo, hi, leaf_state, block):
        self.var, self.lo, self.hi, self.leaf_state, self.block = var, lo, hi, leaf_state, block
        self.memo: dict[int, int] = {}
        self.unique: dict[tuple[int, int, int], int] = {}

    def __call__(self, n: int) -> int:
        r = self.memo.get(n)
        if r is not None:
            return r
        v = self.var[n]
        if v == LEAF:
            r = -1 - self.block[self.leaf_state[n]]
        else:
            lo_r, hi_r = self(self.lo[n]), self(self.hi[n])
            if lo_r == hi_r:
                r = lo_r
            else:
                key = (v, lo_r, hi_r)
                r = self.unique.get(key)
                if r is None:
                    r = self.unique[key] = len(self.unique)
        self.memo[n] = r
        return r


def _build(bdd: MTBDD, states, roots, block, index, atoms, terms: Terms) -> DFA:
    """Number the blocks breadth first from the initial one and copy their BDDs with state leaves."""
    rep: dict[int, int] = {}
    for i, b in enumerate(block):
        rep.setdefault(b, i)
    number: dict[int, int] = {block[0]: 0}
    order = [block[0]]
    out = MTBDD()
    out_roots: list[int] = []
    memo: dict[int, int] = {}

    def state_of(st: State) -> int:
        b = block[index[st]]
        if b not in number:
            number[b] = len(order)
            order.append(b)
        return number[b]

    k = 0
    while k < len(order):
        out_roots.append(bdd.map_leaves(roots[rep[order[k]]], state_of, memo, into=out))
        k += 1
    accepting = [i for i, b in enumerate(order) if states[rep[b]].end]
    labels = [terms.show_state(states[rep[b]]) for b in order]
    return DFA._from_mtbdd(atoms, out, out_roots, accepting, initial=0, labels=labels)
