"""The compiler's states: reduced ordered BDDs over temporal obligations, simplified by known implications.

A state is a Boolean function of *obligation variables*. A variable stands for one non-Boolean term
(``F φ``, ``X φ``, ``φ U ψ``, a literal, ``end``, a modality, ...) and its negation: the term ``t`` is the
variable true, its NNF dual ``neg(t)`` the variable false. The Boolean structure of a term (its ``&`` and
``|``) becomes BDD structure, so two states that are propositionally equivalent over their obligations are
the same node — ``F a | G !a`` is ``true``, ``(p & q) | (p & !q)`` is ``p``.

On top of that, :meth:`Obligations.simplify` uses the sound implication test of :meth:`Terms.implies`
(valid at every position, the end included): below a node testing ``t``, a variable ``u`` that ``t`` (or
``!t``) decides is fixed, and a node whose branches agree under those facts is dropped. So ``F b |
F(a & F b)`` is ``F b`` and ``a U (b U c) | (b U c)`` is ``a U (b U c)`` — what keeps nested
eventualities and until chains linear. Every state is equivalent at every position to the formula it was
built from; the state space is finite because the variables come from the formula's finite closure.
"""

from __future__ import annotations

from .terms import (
    _MAY_IMPLY,
    ALWAYS,
    AND,
    BOX,
    DIA,
    EVENTUALLY,
    FF,
    LIT,
    MARKF,
    MARKT,
    OR,
    RCHOICE,
    RELEASE,
    RPROP,
    RSEQ,
    RSTAR,
    RTEST,
    TT,
    UNTIL,
    Term,
    Terms,
    _by_id,
    _Shower,
)

# the ops whose term (or regular expression) may read atoms at the current position through its arguments
_READS_NOW = frozenset(
    {EVENTUALLY, ALWAYS, UNTIL, RELEASE, AND, OR, DIA, BOX, RPROP, RTEST, RSEQ, RCHOICE, RSTAR}
)
NO_VAR = 1 << 62  # the "variable" of the two terminals: below every variable
FALSE, TRUE = 0, 1


class State:
    """One state: a BDD node (``node``, also its ``id``), with its truth at the end position."""

    __slots__ = ("end", "id", "node")

    def __init__(self, node: int, end: bool):
        self.node = self.id = node
        self.end = end

    def __repr__(self) -> str:
        return f"State({self.node})"


class Obligations:
    """The BDD of one compilation: variables, unique table, ``&``/``|``, simplification, states."""

    def __init__(self, terms: Terms):
        self.terms = terms
        self.pos: list[Term] = []  # the term of each variable set true
        self.neg: list[Term] = []  # ... and set false
        self._var_of: dict[Term, tuple[int, bool]] = {}
        self.var: list[int] = [NO_VAR, NO_VAR]  # each node's variable
        self.level: list[int] = []  # each variable's place in the order (below: the greater)
        self._lev: list[int] = [NO_VAR, NO_VAR]  # each node's variable's level
        self._first: dict[Term, int] = {}
        self._width = len(terms.atoms)
        self.lo: list[int] = [FALSE, TRUE]
        self.hi: list[int] = [FALSE, TRUE]
        self.at_end: list[bool] = [False, True]  # each node's truth at the end position
        self.support: list[int] = [0, 0]  # each node's variables, a bit mask
        self._unique: dict[tuple[int, int, int], int] = {}
        self._and: dict[int, int] = {}
        self._or: dict[int, int] = {}
        self._of_term: dict[Term, int] = {}
        self._simple: dict[int, int] = {FALSE: FALSE, TRUE: TRUE}
        # bit masks over the variables: per variable v, those related to it (checked[v]); per v and value
        # b, at index 2 * v + b, those known to be true (ones) / false (zeros) when v = b
        self._checked: list[int] = []
        self._related: list[int] = []  # per variable v: those u that v = 0 or v = 1 forces
        self._ones: list[int] = []
        self._zeros: list[int] = []
        self._restrict: dict[tuple, dict[int, int]] = {}
        self._states: dict[int, State] = {}
        self._state_and: dict[int, State] = {}
        self._state_or: dict[int, State] = {}
        self.false_state = self.state(FALSE)
        self.true_state = self.state(TRUE)

    # ------------------------------------------------------------------------------------ nodes
    def variable(self, t: Term) -> tuple[int, bool]:
        """The variable of a non-Boolean term and the polarity that means ``t``."""
        r = self._var_of.get(t)
        if r is None:
            n = _negation(self.terms, t)
            v = len(self.pos)
            # variables are ordered by the first atom their term reads (then by age), so that a
            # state's diagram tests them roughly in the order of their derivatives' atoms
            self.level.append(min(self._first_atom(t), self._first_atom(n)) << 32 | v)
            self.pos.append(t)
            self.neg.append(n)
            self._checked.append(0)
            self._related.append(0)
            self._ones += (0, 0)
            self._zeros += (0, 0)
            r = self._var_of[t] = (v, True)
            self._var_of[n] = (v, False)
        return r

    def _first_atom(self, t) -> int:
        """The least atom that a term (or regular expression) reads at the current position; the
        number of atoms if none."""
        r = self._first.get(t)
        if r is None:
            op = t.op
            if op == LIT:
                r = t.a
            elif op in _READS_NOW:
                r = self._width
                for x in (t.a, t.b) if op not in (AND, OR) else t.a:
                    if x is not None:
                        r = min(r, self._first_atom(x))
            else:  # X, WX, last, end, constants, marks: nothing now
                r = self._width
            self._first[t] = r
        return r

    def mk(self, v: int, lo: int, hi: int) -> int:
        if lo == hi:
            return lo
        key = (v, lo, hi)
        n = self._unique.get(key)
        if n is None:
            n = self._unique[key] = len(self.var)
            self.var.append(v)
            self._lev.append(self.level[v])
            self.lo.append(lo)
            self.hi.append(hi)
            self.at_end.append(self.at_end[hi] if self.pos[v].end else self.at_end[lo])
            self.support.append(self.support[lo] | self.support[hi] | 1 << v)
        return n

    def of_term(self, t: Term) -> int:
        """The node of a term: its ``&``/``|`` structure as BDD structure over obligation variables."""
        r = self._of_term.get(t)
        if r is not None:
            return r
        op = t.op
        if op == TT:
            r = TRUE
        elif op == FF:
            r = FALSE
        elif op == AND:
            r = TRUE
            for c in t.a:
                r = self.conj(r, self.of_term(c))
        elif op == OR:
            r = FALSE
            for c in t.a:
                r = self.disj(r, self.of_term(c))
        else:
            v, positive = self.variable(t)
            r = self.mk(v, FALSE, TRUE) if positive else self.mk(v, TRUE, FALSE)
        self._of_term[t] = r
        return r

    def conj(self, a: int, b: int) -> int:
        if a == b or b == TRUE:
            return a
        if a == TRUE:
            return b
        if a == FALSE or b == FALSE:
            return FALSE
        if a > b:
            a, b = b, a
        key = a << 32 | b
        r = self._and.get(key)
        if r is None:
            lev, lo, hi = self._lev, self.lo, self.hi
            la, lb = lev[a], lev[b]
            if la == lb:
                r = self.mk(self.var[a], self.conj(lo[a], lo[b]), self.conj(hi[a], hi[b]))
            else:
                if la > lb:
                    a, b = b, a
                # a's children against b; a terminal child needs no call (false, or b itself)
                x, y = lo[a], hi[a]
                x = b if x == TRUE else x if x == FALSE else self.conj(x, b)
                y = b if y == TRUE else y if y == FALSE else self.conj(y, b)
                r = self.mk(self.var[a], x, y)
            self._and[key] = r
        return r

    def disj(self, a: int, b: int) -> int:
        if a == b or b == FALSE:
            return a
        if a == FALSE:
            return b
        if a == TRUE or b == TRUE:
            return TRUE
        if a > b:
            a, b = b, a
        key = a << 32 | b
        r = self._or.get(key)
        if r is None:
            lev, lo, hi = self._lev, self.lo, self.hi
            la, lb = lev[a], lev[b]
            if la == lb:
                r = self.mk(self.var[a], self.disj(lo[a], lo[b]), self.disj(hi[a], hi[b]))
            else:
                if la > lb:
                    a, b = b, a
                x, y = lo[a], hi[a]  # a terminal child needs no call (true, or b itself)
                x = b if x == FALSE else x if x == TRUE else self.disj(x, b)
                y = b if y == FALSE else y if y == TRUE else self.disj(y, b)
                r = self.mk(self.var[a], x, y)
            self._or[key] = r
        return r

    # ----------------------------------------------------------------------------- simplification
    def simplify(self, n: int) -> int:
        """An equivalent node with variables fixed where an ancestor's value implies them.

        At a node testing ``v`` with (simplified) children ``lo``, ``hi``: ``ctx1``/``ctx0`` are the
        values that ``v`` true/false forces on the variables below (by :meth:`Terms.implies`). The node
        is ``lo`` if ``hi`` and ``lo`` agree given ``ctx1``, ``hi`` if they agree given ``ctx0``, and
        otherwise tests ``v`` over ``lo`` restricted by ``ctx0`` and ``hi`` restricted by ``ctx1``.
        """
        r = self._simple.get(n)
        if r is not None:
            return r
        v, lo, hi = self.var[n], self.lo[n], self.hi[n]
        simple = self._simple
        lo = simple.get(lo, -1)
        if lo < 0:
            lo = self.simplify(self.lo[n])
        hi = simple.get(hi, -1)
        if hi < 0:
            hi = self.simplify(self.hi[n])
        below = self.support[lo] | self.support[hi]
        if below & ~self._checked[v]:
            self._relate_all(v, below)
        if not below & self._related[v]:  # nothing below is forced by v: the common case
            r = self.mk(v, lo, hi)
            self._simple[n] = r
            self._simple.setdefault(r, r)
            return r
        # a conjunction (lo false) is most often simplified by what v false forces, the rest by v true
        first = 0 if lo == FALSE else 1
        ctx = self._context(v, first, below)
        lo_f, hi_f = self._restricted(lo, ctx), self._restricted(hi, ctx)
        if lo_f == hi_f:  # v's value does not matter where it is `first`
            r = lo if first else hi
        else:
            ctx = self._context(v, 1 - first, below)
            lo_s, hi_s = self._restricted(lo, ctx), self._restricted(hi, ctx)
            if lo_s == hi_s:
                r = hi if first else lo
            else:
                r = self.mk(v, lo_s, hi_f) if first else self.mk(v, lo_f, hi_s)
        self._simple[n] = r
        self._simple.setdefault(r, r)
        return r

    def _relate_all(self, v: int, below: int) -> None:
        """Relate ``v`` to the variables of ``below`` (a mask) that it was not related to yet."""
        new = below & ~self._checked[v]
        self._checked[v] |= new
        masks = [0, 0, 0, 0]  # ones and zeros under v = 0, then under v = 1
        while new:
            low = new & -new
            new ^= low
            w0, w1 = self._relate(v, low.bit_length() - 1)
            if w0 >= 0:
                masks[w0 ^ 1] |= low
            if w1 >= 0:
                masks[2 + (w1 ^ 1)] |= low
        i = 2 * v
        self._ones[i] |= masks[0]
        self._zeros[i] |= masks[1]
        self._ones[i + 1] |= masks[2]
        self._zeros[i + 1] |= masks[3]
        self._related[v] |= masks[0] | masks[1] | masks[2] | masks[3]

    def _context(self, v: int, b: int, below: int) -> tuple[tuple[int, int, int], ...]:
        """The (level, variable, value) triples of what ``v = b`` forces on the variables ``below`` (a
        mask, all related to ``v`` already), in the order of the levels."""
        i = 2 * v + b
        ones, zeros = below & self._ones[i], below & self._zeros[i]
        if not ones and not zeros:
            return ()
        ctx = []
        hits = ones | zeros
        level = self.level
        while hits:
            low = hits & -hits
            hits ^= low
            u = low.bit_length() - 1
            ctx.append((level[u], u, 1 if ones & low else 0))
        ctx.sort()
        return tuple(ctx)

    def _relate(self, v: int, u: int) -> tuple[int, int]:
        """The values ``u`` must take when ``v`` is false and when it is true (-1: not known), from
        implications between the two in any polarity. When ``v -> u`` or ``u -> v`` holds (the common
        facts) the other polarities are not tried."""
        pv, nv, pu, nu = self.pos[v], self.neg[v], self.pos[u], self.neg[u]
        imp = self._implies
        down, up = imp(pv, pu), imp(pu, pv)
        if down or up:
            return (0 if up else -1), (1 if down else -1)
        w1 = 0 if imp(pu, nv) else 1 if imp(nu, nv) else 0 if imp(pv, nu) else -1
        w0 = 1 if imp(nv, pu) else 0 if imp(nv, nu) else 1 if imp(nu, pv) else -1
        return w0, w1

    def _implies(self, p: Term, q: Term) -> bool:
        return (p.op, q.op) in _MAY_IMPLY and self.terms.implies(p, q)

    def _restricted(self, n: int, ctx: tuple) -> int:
        """``n`` with the variables of ``ctx`` fixed (a cofactor)."""
        if not ctx or n <= TRUE:
            return n
        memo = self._restrict.get(ctx)
        if memo is None:
            memo = self._restrict[ctx] = {}
        return self._restrict_in(n, {u: b for _, u, b in ctx}, ctx[-1][0], memo)

    def _restrict_in(self, n: int, fixed: dict[int, int], last: int, memo: dict[int, int]) -> int:
        if self._lev[n] > last:  # the terminals too
            return n
        r = memo.get(n)
        if r is None:
            v = self.var[n]
            b = fixed.get(v)
            if b is None:
                r = self.mk(
                    v,
                    self._restrict_in(self.lo[n], fixed, last, memo),
                    self._restrict_in(self.hi[n], fixed, last, memo),
                )
            else:
                r = self._restrict_in(self.hi[n] if b else self.lo[n], fixed, last, memo)
            memo[n] = r
        return r

    # ----------------------------------------------------------------------------------- states
    def state(self, n: int) -> State:
        """The state of a node (simplified first)."""
        n = self.simplify(n)
        st = self._states.get(n)
        if st is None:
            st = self._states[n] = State(n, self.at_end[n])
        return st

    def state_of(self, t: Term) -> State:
        return self.state(self.of_term(t))

    def state_and(self, x: State, y: State) -> State:
        a, b = x.node, y.node
        if a > b:
            a, b = b, a
        key = a << 32 | b
        st = self._state_and.get(key)
        if st is None:
            n = self._literals(a, b, True) if a > TRUE else -1
            st = self._state_and[key] = self.state(self.conj(a, b) if n < 0 else n)
        return st

    def state_or(self, x: State, y: State) -> State:
        a, b = x.node, y.node
        if a > b:
            a, b = b, a
        key = a << 32 | b
        st = self._state_or.get(key)
        if st is None:
            n = self._literals(a, b, False) if a > TRUE else -1
            st = self._state_or[key] = self.state(self.disj(a, b) if n < 0 else n)
        return st

    def _literals(self, a: int, b: int, conj: bool) -> int:
        """``a & b`` (or ``a | b``) when both are literals of different variables, with the relation
        of the two applied directly (and the result known simplified); -1 if they are not literals."""
        lo, hi = self.lo, self.hi
        if lo[a] + hi[a] != 1 or lo[b] + hi[b] != 1:  # a literal's children are false and true
            return -1
        v, u = self.var[a], self.var[b]
        if v == u:
            return -1
        if self._lev[a] > self._lev[b]:
            v, u, a, b = u, v, b, a
        if not self._checked[v] >> u & 1:
            self._relate_all(v, 1 << u)
        pa, pb = hi[a], hi[b]  # 1 for a positive literal
        low, i = 1 << u, 2 * v + pa  # the masks of v at the value that makes literal a true
        j = i ^ 1  # ... and false
        ones, zeros = self._ones, self._zeros
        # what literal b is when literal a is true, and when it is false (-1: not known)
        when_a = pb if ones[i] & low else 1 - pb if zeros[i] & low else -1
        when_not_a = pb if ones[j] & low else 1 - pb if zeros[j] & low else -1
        if conj:
            if when_a == 1:  # a -> b
                return a
            if when_not_a == 0:  # b -> a
                return b
            if when_a == 0:  # a -> !b
                return FALSE
            r = self.conj(a, b)
        else:
            if when_a == 1:
                return b
            if when_not_a == 0:
                return a
            if when_not_a == 1:  # !a -> b
                return TRUE
            r = self.disj(a, b)
        self._simple.setdefault(r, r)
        return r


def _negation(terms: Terms, t: Term) -> Term:
    """The dual of a term; loop marks (never the top of a state's term) dualize like their bodies."""
    if t.op in (MARKF, MARKT):
        return terms.mark(MARKT if t.op == MARKF else MARKF, _negation(terms, t.a))
    return terms.neg(t)


class StateLabels:
    """The labels of some states, rendered when called (a DFA renders them on first use).

    Holds only the sub-diagrams of those states (not the construction's tables)."""

    def __init__(self, atoms, nodes: dict[int, tuple[Term, Term, int, int]], roots: list[int]):
        self.atoms, self.nodes, self.roots = tuple(atoms), nodes, roots

    def __call__(self) -> list[str]:
        shower = _Shower(self.atoms)
        return [self._show(shower, root) for root in self.roots]

    def _show(self, shower: _Shower, root: int) -> str:
        if root == FALSE:
            return "false"
        cubes: list[list[Term]] = []
        path: list[Term] = []
        nodes = self.nodes

        def walk(n: int) -> None:
            if n == TRUE:
                cubes.append(sorted(path, key=_by_id))
            elif n != FALSE:
                neg, pos, lo, hi = nodes[n]
                path.append(neg)
                walk(lo)
                path[-1] = pos
                walk(hi)
                path.pop()

        walk(root)
        cubes.sort(key=lambda c: [t.id for t in c])
        parts = [" & ".join(shower.term(t) for t in c) if c else "true" for c in cubes]
        if len(parts) == 1:
            return parts[0]
        return " | ".join(f"({p})" if " & " in p else p for p in parts)


def state_labels(ob: Obligations, states: list[State]) -> StateLabels:
    """Labels of ``states`` that keep only their own sub-diagrams alive."""
    nodes: dict[int, tuple[Term, Term, int, int]] = {}
    stack = [st.node for st in states]
    while stack:
        n = stack.pop()
        if n > TRUE and n not in nodes:
            v, lo, hi = ob.var[n], ob.lo[n], ob.hi[n]
            nodes[n] = (ob.neg[v], ob.pos[v], lo, hi)
            stack.append(lo)
            stack.append(hi)
    return StateLabels(ob.terms.atoms, nodes, [st.node for st in states])
