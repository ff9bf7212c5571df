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


class Terms:
    """The interning table of one compilation, with the Boolean constructors and the implication test."""

    def __init__(self, atoms: Sequence[str]):
        self.atoms = tuple(atoms)
        self.var_of = {a: i for i, a in enumerate(self.atoms)}
        self._table: dict[tuple, Term] = {}
        self._neg: dict[int, Term] = {}
        self._imp: dict[tuple[int, int], bool] = {}
        self._implies: dict[int, bool] = {}
        self.tt = self._make(TT, None, None)
        self.ff = self._make(FF, None, None)
        self.end = self._make(END, None, None)
        self.nend = self._make(NEND, None, None)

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


class _Shower:
    """Renders terms over some atoms, memoized per term (terms are shared DAGs)."""

    def __init__(self, atoms: Sequence[str]):
        self.atoms = atoms
        self._memo: dict[Term, str] = {}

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
