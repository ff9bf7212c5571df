"""The compiler's normal form: hash-consed NNF terms with n-ary, sorted, flattened ``&``/``|``.

A term is read at a position of a trace that *may be the end* (just past the final position), exactly as
in :mod:`rbplatform.logic.semantics`. Besides the NNF of the user's formula a term may contain ``END``
("this is the end") and ``NEND`` ("there is a position here"), which the derivative of ``X``/``WX``/``last``
introduces, and the marks ``MARKF``/``MARKT`` that stop unproductive loops of ``*`` (De Giacomo & Vardi's
construction). ``term.end`` is the term's truth at the end position — a state's acceptance.

Conjunctions and disjunctions are canonical up to cheap reasoning: constants, duplicates, complementary
children (``p`` and its dual), and subsumption by a sound syntactic implication test (:meth:`Terms.implies`)
that is valid at every position, the end included.
"""

from __future__ import annotations

import functools
import operator
from collections.abc import Sequence

from . import syntax as s

# term operators
TT, FF, END, NEND, LIT, LAST, NLAST = range(7)
NEXT, WNEXT, EVENTUALLY, ALWAYS, UNTIL, RELEASE = range(7, 13)
AND, OR, DIA, BOX, MARKF, MARKT = range(13, 19)
# regular expressions
RPROP, RTEST, RSEQ, RCHOICE, RSTAR = range(20, 25)

_NAMES = {NEXT: "X", WNEXT: "WX", EVENTUALLY: "F", ALWAYS: "G"}


class Term:
    """One interned node; ``id`` orders children canonically, ``end`` is the truth at the end position."""

    __slots__ = ("a", "b", "end", "id", "ng", "op")

    def __init__(self, op: int, a, b, ident: int, end: bool):
        self.op, self.a, self.b, self.id, self.end = op, a, b, ident, end
        self.ng: Term | None = None  # the negation, once computed

    def __repr__(self) -> str:
        return f"Term({self.id})"


class State:
    """A state of the construction: a disjunction of cubes, each a conjunction of obligation terms.

    ``cubes`` is a frozenset of frozensets of terms, reduced: no cube holds a term and its dual or a term
    implied by another of its terms, and no cube implies another cube. ``TRUE`` is one empty cube,
    ``FALSE`` no cube. The representation is finite over a finite closure of terms, so the exploration
    terminates; it is canonical only up to the cheap reasoning, which minimization makes up for.
    """

    __slots__ = ("cubes", "end", "id", "one")

    def __init__(self, cubes: frozenset[frozenset[Term]], ident: int):
        self.cubes = cubes
        self.id = ident
        self.end = any(all(map(_END, cube)) for cube in cubes)
        self.one: frozenset[Term] | None = next(iter(cubes)) if len(cubes) == 1 else None  # a lone cube

    def __repr__(self) -> str:
        return f"State({self.id})"


_END = operator.attrgetter("end")
CUBE_PAIRS = 64  # beyond this many cube pairs, absorption only drops supersets (cheap, still sound)


def _subset_index(cubes: frozenset) -> dict[Term | None, list[frozenset]]:
    """The cubes by their least frequent term (``None`` for the empty cube): a proper subset of a cube
    ``c`` can only sit under a term of ``c`` (or ``None``)."""
    freq: dict[Term, int] = {}
    for d in cubes:
        for t in d:
            freq[t] = freq.get(t, 0) + 1
    index: dict[Term | None, list[frozenset]] = {}
    for d in cubes:
        index.setdefault(min(d, key=freq.__getitem__) if d else None, []).append(d)
    return index


def _has_subset_in(c: frozenset, index: dict, excluded) -> bool:
    """Whether a cube of the :func:`_subset_index` ``index``, not in ``excluded``, is a proper subset of c."""
    get = index.get
    for key in (None, *c):
        for d in get(key, ()):
            if d < c and d not in excluded:
                return True
    return False


MAX_CUBES = 256  # beyond this a Boolean combination of the user's stays one opaque obligation


class Terms:
    """The interning table of one compilation, with the Boolean constructors and the implication test."""

    def __init__(self, atoms: Sequence[str]):
        self.atoms = tuple(atoms)
        self.var_of = {a: i for i, a in enumerate(self.atoms)}
        self._table: dict[tuple, Term] = {}
        self._neg: dict[int, Term] = {}
        self._imp: dict[tuple[int, int], bool] = {}
        self._implies: dict[int, bool] = {}
        self._cube_imp: dict[tuple[frozenset, frozenset], bool] = {}
        self._sub_index: dict[frozenset, dict] = {}
        self._merged: dict[tuple[frozenset, frozenset], frozenset | None] = {}
        self.tt = self._make(TT, None, None)
        self.ff = self._make(FF, None, None)
        self.end = self._make(END, None, None)
        self.nend = self._make(NEND, None, None)
        self._states: dict[frozenset, State] = {}
        self._state_of: dict[Term, State] = {}
        self._state_and: dict[tuple[int, int], State] = {}
        self._state_or: dict[tuple[int, int], State] = {}
        self.true_state = self._state(frozenset({frozenset()}))
        self.false_state = self._state(frozenset())

    def release(self) -> None:
        """Break the only reference cycles (term <-> its negation), so that reference counting frees
        the whole construction without the cyclic collector."""
        for t in self._table.values():
            t.ng = None

    # ------------------------------------------------------------------------------------- interning
    def _make(self, op: int, a, b) -> Term:
        key = (op, a, b)
        t = self._table.get(key)
        if t is None:
            t = Term(op, a, b, len(self._table), _end_truth(op, a, b))
            self._table[key] = t
        return t

    def lit(self, var: int, positive: bool) -> Term:
        return self._make(LIT, var, positive)

    def unary(self, op: int, x: Term) -> Term:
        if op == EVENTUALLY:
            if x.op in (TT, FF):  # F true holds exactly where a position is; F false never
                return self.nend if x.op == TT else self.ff
            if x.op == EVENTUALLY:
                return x
        elif op == ALWAYS:
            if x.op in (TT, FF):
                return self.tt if x.op == TT else self.end
            if x.op == ALWAYS:
                return x
        elif op == NEXT and x.op == FF:
            return self.ff
        elif op == WNEXT and x.op == TT:
            return self.tt
        return self._make(op, x, None)

    def binary(self, op: int, x: Term, y: Term) -> Term:
        if op == UNTIL:
            if y.op == FF or x.op == FF:
                return self.and_((y, self.nend)) if x.op == FF else self.ff
            if x.op == TT:
                return self.unary(EVENTUALLY, y)
        elif op == RELEASE:
            if y.op == TT or x.op == TT:
                return self.or_((y, self.end)) if x.op == TT else self.tt
            if x.op == FF:
                return self.unary(ALWAYS, y)
        return self._make(op, x, y)

    def modal(self, op: int, rho, body: Term) -> Term:
        return self._make(op, rho, body)

    def mark(self, op: int, x: Term) -> Term:
        return self._make(op, x, None)

    def regex(self, op: int, a, b=None):
        return self._make(op, a, b)

    # --------------------------------------------------------------------------- Boolean connectives
    def and_(self, children) -> Term:
        return self._junction(AND, children)

    def or_(self, children) -> Term:
        return self._junction(OR, children)

    def _junction(self, op: int, children) -> Term:
        unit, zero = (self.tt, self.ff) if op == AND else (self.ff, self.tt)
        flat: dict[int, Term] = {}
        for c in children:
            if c is zero:
                return zero
            if c is unit:
                continue
            if c.op == op:
                for g in c.a:
                    flat[g.id] = g
            else:
                flat[c.id] = c
        if not flat:
            return unit
        if len(flat) == 1:
            return next(iter(flat.values()))
        neg = self.neg
        for c in flat.values():
            if neg(c).id in flat:
                return zero
        kids = sorted(flat.values(), key=_by_id)
        if len(kids) <= 24:
            kids = self._subsume(op, kids)
            if len(kids) == 1:
                return kids[0]
        return self._make(op, tuple(kids), None)

    def _subsume(self, op: int, kids: list[Term]) -> list[Term]:
        """Drop a child implied by another (``|``) or implying another (``&``)."""
        implies = self.implies
        removed: set[int] = set()
        for c in kids:
            for d in kids:
                if d is c or d.id in removed:
                    continue
                if implies(c, d) if op == OR else implies(d, c):
                    removed.add(c.id)
                    break
        return [c for c in kids if c.id not in removed] if removed else kids

    def neg(self, t: Term) -> Term:
        """The NNF dual of ``t`` (its negation)."""
        n = self._neg.get(t.id)
        if n is not None:
            return n
        op = t.op
        if op == TT:
            n = self.ff
        elif op == FF:
            n = self.tt
        elif op == END:
            n = self.nend
        elif op == NEND:
            n = self.end
        elif op == LIT:
            n = self.lit(t.a, not t.b)
        elif op == LAST:
            n = self._make(NLAST, None, None)
        elif op == NLAST:
            n = self._make(LAST, None, None)
        elif op in (NEXT, WNEXT, EVENTUALLY, ALWAYS):
            dual = {NEXT: WNEXT, WNEXT: NEXT, EVENTUALLY: ALWAYS, ALWAYS: EVENTUALLY}[op]
            n = self._make(dual, self.neg(t.a), None)
        elif op in (UNTIL, RELEASE):
            n = self._make(RELEASE if op == UNTIL else UNTIL, self.neg(t.a), self.neg(t.b))
        elif op in (AND, OR):
            n = self._junction(OR if op == AND else AND, [self.neg(c) for c in t.a])
        elif op in (DIA, BOX):
            n = self._make(BOX if op == DIA else DIA, t.a, self.neg(t.b))
        else:
            raise AssertionError(f"no negation of term op {op}")
        self._neg[t.id] = n
        self._neg[n.id] = t
        t.ng, n.ng = n, t
        return n

    # ------------------------------------------------------------------------------------- states
    def _state(self, cubes: frozenset) -> State:
        st = self._states.get(cubes)
        if st is None:
            st = self._states[cubes] = State(cubes, len(self._states))
        return st

    def state_of(self, t: Term) -> State:
        """The state of one term: Boolean structure on top becomes cubes (if not too many)."""
        st = self._state_of.get(t)
        if st is not None:
            return st
        if t.op == TT:
            st = self.true_state
        elif t.op == FF:
            st = self.false_state
        elif t.op == OR:
            st = self.false_state
            for c in t.a:
                st = self.state_or(st, self.state_of(c))
        elif t.op == AND:
            st = self.true_state
            for c in t.a:
                st = self.state_and(st, self.state_of(c))
                if len(st.cubes) > MAX_CUBES:
                    st = self._state(frozenset({frozenset({t})}))
                    break
        else:
            st = self._state(frozenset({frozenset({t})}))
        self._state_of[t] = st
        return st

    def state_or(self, x: State, y: State) -> State:
        if x is y or not y.cubes:
            return x
        if not x.cubes:
            return y
        if x.id > y.id:
            x, y = y, x
        key = (x.id, y.id)
        st = self._state_or.get(key)
        if st is None:
            st = self._state_or[key] = self._state(self._absorb_across(x.cubes, y.cubes))
        return st

    def _absorb_across(self, xs: frozenset, ys: frozenset) -> frozenset:
        """The union of two absorbed cube sets, absorbed: only cubes from different sides compare."""
        common = xs & ys
        only_x, only_y = xs - common, ys - common
        if not only_x or not only_y:
            return xs | ys
        if len(only_x) * len(only_y) > CUBE_PAIRS:  # many cubes: only drop supersets
            drop_x = self._with_subset_in(only_x, ys, ())
            drop_y = self._with_subset_in(only_y, xs, drop_x)
            if not drop_x and not drop_y:
                return xs | ys
            return (xs | ys) - drop_x - drop_y
        implies = self._cube_implies
        drop_x = set()
        for c in only_x:
            for d in ys:
                if implies(c, d):
                    drop_x.add(c)
                    break
        drop_y = set()
        for d in only_y:
            for c in xs:
                if c not in drop_x and implies(d, c):
                    drop_y.add(d)
                    break
        if not drop_x and not drop_y:
            return xs | ys
        return (xs | ys) - drop_x - drop_y

    def state_and(self, x: State, y: State) -> State:
        if x is y or y is self.true_state:
            return x
        if x is self.true_state:
            return y
        if not x.cubes or not y.cubes:
            return self.false_state
        if x.id > y.id:
            x, y = y, x
        key = (x.id, y.id)
        st = self._state_and.get(key)
        if st is None and len(x.cubes) == 1 and len(y.cubes) == 1:  # the common case: two cubes
            (c,), (d,) = x.cubes, y.cubes
            m = self._merge_cubes(c, d)
            st = self._state_and[key] = self.false_state if m is None else self._state(frozenset((m,)))
        elif st is None:
            cubes = set()
            for c in x.cubes:
                for d in y.cubes:
                    m = self._merge_cubes(c, d)
                    if m is not None:
                        cubes.add(m)
            st = self._state_and[key] = self._state(self._absorb(frozenset(cubes)))
        return st

    def state_and_all(self, parts: list[State]) -> State:
        """The conjunction of several states; single cubes are merged at once."""
        if len(parts) == 1:
            return parts[0]
        false = self.false_state
        if any(st is false for st in parts):
            return false
        parts = [st for st in parts if st is not self.true_state]
        if not parts:
            return self.true_state
        if len(parts) == 1:
            return parts[0]
        if all(len(st.cubes) == 1 for st in parts):
            atoms: set[Term] = set()
            for st in parts:
                atoms |= next(iter(st.cubes))
            cube = self._reduce_cube(atoms)
            return self._state(frozenset({cube})) if cube is not None else self.false_state
        out = self.true_state
        for st in parts:
            out = self.state_and(out, st)
        return out

    def cube_state(self, atoms: set[Term]) -> State:
        """The state of the conjunction of ``atoms`` (one reduced cube, or false)."""
        cube = self._reduce_cube(atoms)
        return self.false_state if cube is None else self._state(frozenset((cube,)))

    def _reduce_cube(self, atoms: set[Term]) -> frozenset | None:
        """A reduced cube of the conjunction of ``atoms``, or None if it is false."""
        neg = self.neg
        for x in atoms:
            n = x.ng
            if (n if n is not None else neg(x)) in atoms:
                return None
        if len(atoms) <= 1:
            return frozenset(atoms)
        op_pairs = _implier_pairs(frozenset([x.op for x in atoms]))
        if not op_pairs:
            return frozenset(atoms)
        by_op: dict[int, list[Term]] = {}
        for x in atoms:
            by_op.setdefault(x.op, []).append(x)
        checks = [(by_op[q], by_op[p]) for q, p in op_pairs]
        implies, known = self.implies, self._implies
        drop: set[Term] = set()
        for weaker, stronger in checks:
            for x in weaker:
                if x in drop:
                    continue
                xid = x.id
                for y in stronger:
                    if y is x or y in drop:
                        continue
                    r = known.get(y.id << 32 | xid)
                    if r is None:
                        r = implies(y, x)
                    if r:
                        drop.add(x)
                        break
        return frozenset(atoms - drop) if drop else frozenset(atoms)

    def _merge_cubes(self, c: frozenset, d: frozenset) -> frozenset | None:
        """The reduced conjunction of two reduced cubes, or None if it is false."""
        if c <= d:
            return d
        if d <= c:
            return c
        key = (c, d)
        r = self._merged.get(key, self)  # self: not known yet (None is a result: false)
        if r is self:
            r = self._merged[key] = self._merge_distinct(c, d)
        return r

    def _merge_distinct(self, c: frozenset, d: frozenset) -> frozenset | None:
        only_c, only_d = c - d, d - c
        neg, implies, known = self.neg, self.implies, self._implies
        for x in only_c:
            n = x.ng
            if (n if n is not None else neg(x)) in only_d:
                return None
        drop = set()
        may = _MAY_IMPLY
        if not _may_relate(frozenset([x.op for x in only_c]), frozenset([y.op for y in only_d])):
            return c | d
        for x in only_c:
            xid, xop = x.id, x.op
            for y in only_d:
                if y in drop:
                    continue
                yid, yop = y.id, y.op
                if (yop, xop) in may:
                    r = known.get(yid << 32 | xid)
                    if r is None:
                        r = implies(y, x)
                    if r:
                        drop.add(x)
                        break
                if (xop, yop) in may:
                    r = known.get(xid << 32 | yid)
                    if r is None:
                        r = implies(x, y)
                    if r:
                        drop.add(y)
        return (c | d) - drop if drop else c | d

    def _absorb(self, cubes: frozenset) -> frozenset:
        """Drop every cube that implies another (``C | D == D`` when ``C -> D``)."""
        if len(cubes) <= 1:
            return cubes
        if len(cubes) > MAX_CUBES or len(cubes) ** 2 > CUBE_PAIRS:
            index = _subset_index(cubes)
            return frozenset(c for c in cubes if not _has_subset_in(c, index, ()))
        order = sorted(cubes, key=len)
        kept: list[frozenset] = []
        for i, c in enumerate(order):
            # c is redundant if it implies a kept cube or a later cube that is not implied back
            if any(self._cube_implies(c, d) for d in kept):
                continue
            if any(self._cube_implies(c, d) and not self._cube_implies(d, c) for d in order[i + 1 :]):
                continue
            kept.append(c)
        return frozenset(kept)

    def _with_subset_in(self, cands, cubes: frozenset, excluded) -> set:
        """The cubes of ``cands`` that have a proper subset in ``cubes`` (not in ``excluded``)."""
        if len(cands) <= 4 or len(cubes) <= 64:  # compare directly (in C): no index is worth building
            pool = cubes - excluded if excluded else cubes
            return {c for c in cands if any(map(c.__gt__, pool))}
        index = self._subset_index(cubes)
        return {c for c in cands if _has_subset_in(c, index, excluded)}

    def _subset_index(self, cubes: frozenset) -> dict:
        index = self._sub_index.get(cubes)
        if index is None:
            index = self._sub_index[cubes] = _subset_index(cubes)
        return index

    def _cube_implies(self, c: frozenset, d: frozenset) -> bool:
        """Sound test that cube ``c`` implies cube ``d``: each term of ``d`` is implied by one of ``c``."""
        if d <= c:
            return True
        key = (c, d)
        r = self._cube_imp.get(key)
        if r is None:
            r = self._cube_imp[key] = self._cube_implies_terms(c, d)
        return r

    def _cube_implies_terms(self, c: frozenset, d: frozenset) -> bool:
        implies, known = self.implies, self._implies
        only_c = c - d
        for y in d - c:
            yid, implier_ops = y.id, _IMPLIERS[y.op]
            for x in only_c:
                if x.op not in implier_ops:
                    continue
                r = known.get(x.id << 32 | yid)
                if r is None:
                    r = implies(x, y)
                if r:
                    break
            else:
                return False
        return True

    def show_state(self, st: State) -> str:
        return _Shower(self.atoms).state(st)

    # ---------------------------------------------------------------------------------- implication
    def implies(self, p: Term, q: Term) -> bool:
        """Sound (incomplete) test that ``p`` implies ``q`` at every position, the end included."""
        key = p.id << 32 | q.id
        r = self._implies.get(key)
        if r is None:
            r = p is q or (not (p.end and not q.end) and self._imp_ne(p, q))
            self._implies[key] = r
        return r

    def _imp_ne(self, p: Term, q: Term) -> bool:
        """Sound test that ``p`` implies ``q`` at every position that is not the end."""
        if p is q or p.op == FF or q.op == TT or p.op == END or q.op == NEND:
            return True
        key = (p.id, q.id)
        r = self._imp.get(key)
        if r is None:
            self._imp[key] = False  # cycle guard (never needed for well-founded recursion)
            r = self._imp_rules(p, q)
            self._imp[key] = r
        return r

    def _imp_rules(self, p: Term, q: Term) -> bool:
        imp = self._imp_ne
        pop, qop = p.op, q.op
        if qop == AND:
            return all(imp(p, c) for c in q.a)
        if pop == OR:
            return all(imp(c, q) for c in p.a)
        if pop == AND and any(imp(c, q) for c in p.a):
            return True
        if qop == OR and any(imp(p, c) for c in q.a):
            return True
        if qop == EVENTUALLY:
            if imp(p, q.a):
                return True
            if pop in (EVENTUALLY, NEXT, ALWAYS):
                return imp(p.a, q)
            if pop == UNTIL:
                return imp(p.b, q)
        elif qop == UNTIL:
            if imp(p, q.b):
                return True
            if pop == UNTIL and imp(p.a, q.a) and imp(p.b, q.b):
                return True
        elif qop == ALWAYS:
            if pop == ALWAYS:
                return imp(p.a, q.a)
        elif qop == RELEASE:
            if imp(p, q.a) and imp(p, q.b):
                return True
            if pop == RELEASE and imp(p.a, q.a) and imp(p.b, q.b):
                return True
            if pop == ALWAYS and imp(p.a, q.b):
                return True
        elif qop == NEXT:
            return pop == NEXT and imp(p.a, q.a)
        elif qop == WNEXT:
            return pop in (NEXT, WNEXT) and imp(p.a, q.a)
        elif qop == NLAST:
            return pop == NEXT
        if pop == ALWAYS:
            return imp(p.a, q)
        if pop == RELEASE:
            return imp(p.b, q)
        return False

    # ---------------------------------------------------------------------------------- conversion
    def from_formula(self, f: s.Formula) -> Term:
        """The term of an NNF formula (``nnf`` it first)."""
        memo: dict = {}
        return self._from(f, memo)

    def _from(self, f: s.Formula, memo: dict) -> Term:
        t = memo.get(f)
        if t is not None:
            return t
        op, args = f.op, f.args
        if op == s.ATOM:
            t = self.lit(self.var_of[f.name], True)
        elif op == s.TRUE:
            t = self.tt
        elif op == s.FALSE:
            t = self.ff
        elif op == s.LAST:
            t = self._make(LAST, None, None)
        elif op == s.NOT:
            (a,) = args
            if a.op == s.ATOM:
                t = self.lit(self.var_of[a.name], False)
            elif a.op == s.LAST:
                t = self._make(NLAST, None, None)
            else:
                raise AssertionError("not in NNF")
        elif op == s.AND:
            t = self.and_([self._from(a, memo) for a in args])
        elif op == s.OR:
            t = self.or_([self._from(a, memo) for a in args])
        elif op in (s.NEXT, s.WEAK_NEXT, s.EVENTUALLY, s.ALWAYS):
            code = {s.NEXT: NEXT, s.WEAK_NEXT: WNEXT, s.EVENTUALLY: EVENTUALLY, s.ALWAYS: ALWAYS}[op]
            t = self.unary(code, self._from(args[0], memo))
        elif op in (s.UNTIL, s.RELEASE):
            t = self.binary(
                UNTIL if op == s.UNTIL else RELEASE, self._from(args[0], memo), self._from(args[1], memo)
            )
        elif op in (s.DIAMOND, s.BOX):
            t = self.modal(
                DIA if op == s.DIAMOND else BOX, self._regex(args[0], memo), self._from(args[1], memo)
            )
        else:
            raise AssertionError(f"not in NNF: {op}")
        memo[f] = t
        return t

    def _regex(self, r: s.Regex, memo: dict):
        op = r.op
        if op == s.PROP:
            return self.regex(RPROP, self._from(r.args[0], memo))
        if op == s.TEST:
            return self.regex(RTEST, self._from(r.args[0], memo))
        if op == s.STAR:
            return self.regex(RSTAR, self._regex(r.args[0], memo))
        code = RSEQ if op == s.SEQ else RCHOICE
        return self.regex(code, self._regex(r.args[0], memo), self._regex(r.args[1], memo))

    # ------------------------------------------------------------------------------------- display
    def show(self, t: Term) -> str:
        """A readable rendering of a term (``end`` included), for state labels."""
        return _Shower(self.atoms).term(t)


class StateLabels:
    """The labels of some states, rendered when called (a DFA renders them on first use)."""

    def __init__(self, atoms: Sequence[str], states: Sequence[State]):
        self.atoms, self.states = tuple(atoms), list(states)

    def __call__(self) -> list[str]:
        shower = _Shower(self.atoms)
        return [shower.state(st) for st in self.states]


class _Shower:
    """Renders terms over some atoms, memoized per term (terms are shared DAGs)."""

    def __init__(self, atoms: Sequence[str]):
        self.atoms = atoms
        self._memo: dict[Term, str] = {}

    def state(self, st: State) -> str:
        if not st.cubes:
            return "false"
        parts = []
        for cube in sorted(st.cubes, key=lambda c: sorted(t.id for t in c)):
            atoms = [self.term(t) for t in sorted(cube, key=_by_id)]
            parts.append(" & ".join(atoms) if atoms else "true")
        if len(parts) == 1:
            return parts[0]
        return " | ".join(f"({p})" if " & " in p else p for p in parts)

    def term(self, t: Term) -> str:
        r = self._memo.get(t)
        if r is None:
            r = self._memo[t] = self._term(t)
        return r

    def _term(self, t: Term) -> str:
        show = self.term
        op = t.op
        if op == TT:
            return "true"
        if op == FF:
            return "false"
        if op == END:
            return "end"
        if op == NEND:
            return "!end"
        if op == LIT:
            return self.atoms[t.a] if t.b else "!" + self.atoms[t.a]
        if op == LAST:
            return "last"
        if op == NLAST:
            return "!last"
        if op in _NAMES:
            return f"{_NAMES[op]}({show(t.a)})"
        if op in (UNTIL, RELEASE):
            return f"({show(t.a)} {'U' if op == UNTIL else 'R'} {show(t.b)})"
        if op in (AND, OR):
            sep = " & " if op == AND else " | "
            return "(" + sep.join(show(c) for c in t.a) + ")"
        if op in (DIA, BOX):
            inner = self.regex(t.a)
            return f"<{inner}>{show(t.b)}" if op == DIA else f"[{inner}]{show(t.b)}"
        if op in (MARKF, MARKT):
            return show(t.a)
        raise AssertionError(op)

    def regex(self, r) -> str:
        op = r.op
        if op == RPROP:
            return self.term(r.a)
        if op == RTEST:
            return f"({self.term(r.a)})?"
        if op == RSTAR:
            return f"({self.regex(r.a)})*"
        sep = " ; " if op == RSEQ else " + "
        return f"({self.regex(r.a)}{sep}{self.regex(r.b)})"


def _may_imply_table() -> frozenset[tuple[int, int]]:
    """The (op of p, op of q) pairs for which ``_imp_rules`` can prove that p implies q.

    Pairs of strong nexts are left out on purpose: ``X p & X q`` with ``p -> q`` is rare, and checking
    every pair of pending ``X`` obligations dominated bounded-response formulas."""
    ops = range(RSTAR + 1)
    pairs = set()
    for p in ops:
        for q in ops:
            if q in (AND, OR, EVENTUALLY, UNTIL, RELEASE, TT, NEND) or p in (AND, OR, FF, END):
                ok = True
            elif q == ALWAYS:
                ok = p in (ALWAYS, RELEASE)
            elif q == WNEXT:
                ok = p in (NEXT, WNEXT)
            elif q in (NEXT, NLAST):
                ok = False
            else:  # an atom, last, a modality: only ``G p -> p`` and ``p' R p -> p`` apply
                ok = p in (ALWAYS, RELEASE)
            if ok:
                pairs.add((p, q))
    return frozenset(pairs)


_MAY_IMPLY = _may_imply_table()


@functools.cache
def _may_relate(ops_a: frozenset[int], ops_b: frozenset[int]) -> bool:
    """Whether a term with an op in one set may imply a term with an op in the other, either way."""
    return any((p, q) in _MAY_IMPLY or (q, p) in _MAY_IMPLY for p in ops_a for q in ops_b)


# for each op of q, the ops of p that may imply it
_IMPLIERS = {q: tuple(p for p in range(RSTAR + 1) if (p, q) in _MAY_IMPLY) for q in range(RSTAR + 1)}


@functools.cache
def _implier_pairs(ops: frozenset[int]) -> tuple[tuple[int, int], ...]:
    """The (op of q, op of p) pairs among ``ops`` for which a p may imply a q."""
    return tuple((q, p) for q in sorted(ops) for p in _IMPLIERS[q] if p in ops)


def _by_id(t: Term) -> int:
    return t.id


def _nullable_at_end(r) -> bool:
    """Whether the regular expression relates the end position to itself (tests only, all true there)."""
    op = r.op
    if op == RPROP:
        return False
    if op == RTEST:
        return r.a.end
    if op == RSEQ:
        return _nullable_at_end(r.a) and _nullable_at_end(r.b)
    if op == RCHOICE:
        return _nullable_at_end(r.a) or _nullable_at_end(r.b)
    if op == RSTAR:
        return True
    raise AssertionError(op)


def _end_truth(op: int, a, b) -> bool:
    """The truth of a term at the end position (see :mod:`rbplatform.logic.semantics`)."""
    if op in (TT, END, NLAST, WNEXT, ALWAYS, RELEASE):
        return True
    if op in (FF, NEND, LAST, NEXT, EVENTUALLY, UNTIL):
        return False
    if op == LIT:
        return not b
    if op == AND:
        return all(c.end for c in a)
    if op == OR:
        return any(c.end for c in a)
    if op == DIA:
        return _nullable_at_end(a) and b.end
    if op == BOX:
        return (not _nullable_at_end(a)) or b.end
    if op in (MARKF, MARKT):
        return a.end
    return False  # regular expressions: unused
