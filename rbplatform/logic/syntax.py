"""The abstract syntax of LTLf/LDLf: immutable, hash-consed formulas and regular expressions.

Every :class:`Formula` and :class:`Regex` is interned: building the same tree twice gives the same object,
so ``==`` is ``is`` and hashing is O(1). ``str(f)`` prints the formula in the concrete syntax of
``ltlf.lark`` with the fewest parentheses that re-parse to the same tree.

Formulas are built with the constructors below (``atom("a")``, ``F(a)``, ``a & b``, ``U(a, b)``,
``diamond(seq(prop(a), star(prop(true))), b)``) or by :func:`rbplatform.logic.parse`.
"""

from __future__ import annotations

import re
import weakref
from collections.abc import Iterator
from typing import ClassVar

ATOM_RE = re.compile(r"[a-z][a-z0-9_]*")
KEYWORDS = frozenset({"true", "false", "last", "end"})

# formula operators
ATOM, TRUE, FALSE, LAST = "atom", "true", "false", "last"
NOT, AND, OR, IMPLIES, EQUIV = "!", "&", "|", "->", "<->"
NEXT, WEAK_NEXT, EVENTUALLY, ALWAYS = "X", "WX", "F", "G"
UNTIL, RELEASE = "U", "R"
DIAMOND, BOX = "<>", "[]"
# regular-expression operators
PROP, TEST, SEQ, CHOICE, STAR = "prop", "?", ";", "+", "*"

UNARY = frozenset({NOT, NEXT, WEAK_NEXT, EVENTUALLY, ALWAYS})
BINARY = frozenset({AND, OR, IMPLIES, EQUIV, UNTIL, RELEASE})
TEMPORAL = frozenset({NEXT, WEAK_NEXT, EVENTUALLY, ALWAYS, UNTIL, RELEASE, LAST, DIAMOND, BOX})

# binding strength for the printer (higher binds tighter); see docs/logic.md
_PREC = {EQUIV: 1, IMPLIES: 2, OR: 3, AND: 4, UNTIL: 5, RELEASE: 5}
_RIGHT_ASSOC = frozenset({IMPLIES, UNTIL, RELEASE})
_UNARY_PREC = 6
_ATOMIC_PREC = 7


class _Interned:
    """Base of hash-consed nodes: one object per (op, args, name)."""

    __slots__ = ("__weakref__", "_hash", "args", "name", "op")
    _table: ClassVar[weakref.WeakValueDictionary]
    op: str
    args: tuple
    name: str | None

    def __new__(cls, op: str, args: tuple = (), name: str | None = None):
        key = (op, args, name)
        node = cls._table.get(key)
        if node is None:
            node = object.__new__(cls)
            object.__setattr__(node, "op", op)
            object.__setattr__(node, "args", args)
            object.__setattr__(node, "name", name)
            object.__setattr__(node, "_hash", hash(key))
            cls._table[key] = node
        return node

    def __setattr__(self, key, value):
        raise AttributeError(f"{type(self).__name__} is immutable")

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        return self is other

    def __reduce__(self):
        return (type(self), (self.op, self.args, self.name))


class Formula(_Interned):
    """An LTLf/LDLf formula. Combine with ``&``, ``|``, ``~`` (negation), ``>>`` (implication)."""

    __slots__ = ()
    _table: ClassVar[weakref.WeakValueDictionary] = weakref.WeakValueDictionary()

    def __and__(self, other: Formula) -> Formula:
        return Formula(AND, (self, other))

    def __or__(self, other: Formula) -> Formula:
        return Formula(OR, (self, other))

    def __invert__(self) -> Formula:
        return Formula(NOT, (self,))

    def __rshift__(self, other: Formula) -> Formula:
        return Formula(IMPLIES, (self, other))

    def __lt__(self, other: Formula) -> bool:  # a stable order for sorting (printing order)
        return str(self) < str(other)

    @property
    def atoms(self) -> frozenset[str]:
        """The atomic propositions that occur in the formula."""
        return frozenset(_atoms(self))

    @property
    def is_propositional(self) -> bool:
        """True if the formula has no temporal operator (it speaks of one position only)."""
        return all(node.op not in TEMPORAL for node in self.walk())

    def walk(self) -> Iterator[Formula]:
        """Every distinct subformula (formulas inside regular expressions included), each once."""
        seen: set[int] = set()
        stack: list[Formula | Regex] = [self]
        while stack:
            node = stack.pop()
            if id(node) in seen:
                continue
            seen.add(id(node))
            if isinstance(node, Formula):
                yield node
            stack.extend(node.args)

    @property
    def size(self) -> int:
        """The number of nodes of the tree (shared subtrees counted each time)."""
        return 1 + sum(a.size for a in self.args)

    def __str__(self) -> str:
        return _print(self)

    def __repr__(self) -> str:
        return f"Formula({str(self)!r})"


class Regex(_Interned):
    """A regular expression of LDLf over propositional formulas (``prop``) and tests (``test``)."""

    __slots__ = ()
    _table: ClassVar[weakref.WeakValueDictionary] = weakref.WeakValueDictionary()

    @property
    def size(self) -> int:
        return 1 + sum(a.size for a in self.args)

    def __str__(self) -> str:
        return _print_regex(self, 0)

    def __repr__(self) -> str:
        return f"Regex({str(self)!r})"


def _atoms(f: Formula | Regex) -> set[str]:
    found: set[str] = set()
    stack = [f]
    seen: set[int] = set()
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if node.op == ATOM:
            found.add(node.name)
        stack.extend(node.args)
    return found


# ---------------------------------------------------------------------------------------------- builders


def is_atom_name(name: object) -> bool:
    """``[a-z][a-z0-9_]*`` but not a keyword, or a descriptor atom in canonical form
    (``at[key::isnextto(box)]``, :mod:`rbplatform.logic.descriptors`)."""
    if not isinstance(name, str):
        return False
    if ATOM_RE.fullmatch(name):
        return name not in KEYWORDS
    from .descriptors import is_canonical, might_be_descriptor_atom

    return might_be_descriptor_atom(name) and is_canonical(name)


def atom(name: str) -> Formula:
    """The atomic proposition ``name`` (:func:`is_atom_name`)."""
    if not is_atom_name(name):
        raise ValueError(
            f"{name!r} is not an atom name ([a-z][a-z0-9_]*, not {', '.join(sorted(KEYWORDS))}; "
            "or a descriptor atom such as at[key::isleftof(red_door)])"
        )
    return Formula(ATOM, (), name)


true = Formula(TRUE)
false = Formula(FALSE)
last = Formula(LAST)


def Not(f: Formula) -> Formula:
    return Formula(NOT, (f,))


def And(*fs: Formula) -> Formula:
    """Left-nested conjunction (``true`` for none)."""
    return _fold(AND, fs, true)


def Or(*fs: Formula) -> Formula:
    """Left-nested disjunction (``false`` for none)."""
    return _fold(OR, fs, false)


def _fold(op: str, fs: tuple[Formula, ...], unit: Formula) -> Formula:
    if not fs:
        return unit
    result = fs[0]
    for f in fs[1:]:
        result = Formula(op, (result, f))
    return result


def Implies(a: Formula, b: Formula) -> Formula:
    return Formula(IMPLIES, (a, b))


def Equiv(a: Formula, b: Formula) -> Formula:
    return Formula(EQUIV, (a, b))


def X(f: Formula) -> Formula:
    """Strong next: there is a next position and ``f`` holds there."""
    return Formula(NEXT, (f,))


def WX(f: Formula) -> Formula:
    """Weak next: if there is a next position, ``f`` holds there."""
    return Formula(WEAK_NEXT, (f,))


def F(f: Formula) -> Formula:
    return Formula(EVENTUALLY, (f,))


def G(f: Formula) -> Formula:
    return Formula(ALWAYS, (f,))


def U(a: Formula, b: Formula) -> Formula:
    return Formula(UNTIL, (a, b))


def R(a: Formula, b: Formula) -> Formula:
    return Formula(RELEASE, (a, b))


def diamond(rho: Regex, f: Formula) -> Formula:
    """``<rho>f``: some way of matching ``rho`` from here ends where ``f`` holds."""
    return Formula(DIAMOND, (rho, f))


def box(rho: Regex, f: Formula) -> Formula:
    """``[rho]f``: every way of matching ``rho`` from here ends where ``f`` holds."""
    return Formula(BOX, (rho, f))


def prop(f: Formula) -> Regex:
    """One step whose position satisfies the propositional formula ``f``."""
    if not f.is_propositional:
        raise ValueError(f"a regular-expression step must be propositional, not {f}; use a test ({f})?")
    return Regex(PROP, (f,))


def test(f: Formula) -> Regex:
    """``f?``: no step; ``f`` holds at the current position."""
    return Regex(TEST, (f,))


test.__test__ = False  # not a pytest test


def seq(*rs: Regex) -> Regex:
    result = rs[0]
    for r in rs[1:]:
        result = Regex(SEQ, (result, r))
    return result


def choice(*rs: Regex) -> Regex:
    result = rs[0]
    for r in rs[1:]:
        result = Regex(CHOICE, (result, r))
    return result


def star(r: Regex) -> Regex:
    return Regex(STAR, (r,))


# -------------------------------------------------------------------------------------------- printing


def _prec(f: Formula) -> int:
    if f.op in _PREC:
        return _PREC[f.op]
    if f.op in UNARY or f.op in (DIAMOND, BOX):
        return _UNARY_PREC
    return _ATOMIC_PREC


def _print(f: Formula) -> str:
    op = f.op
    if op == ATOM:
        return f.name
    if op in (TRUE, FALSE, LAST):
        return op
    if op in _PREC:
        left, right = f.args
        p = _PREC[op]
        # the side that associates gets equal precedence without parentheses
        lp = p + 1 if op in _RIGHT_ASSOC else p
        rp = p if op in _RIGHT_ASSOC else p + 1
        return f"{_wrap(left, lp)} {op} {_wrap(right, rp)}"
    if op == NOT:
        return "!" + _wrap(f.args[0], _UNARY_PREC)
    if op in UNARY:
        body = _wrap(f.args[0], _UNARY_PREC)
        return f"{op}{body}" if body.startswith("(") else f"{op} {body}"
    if op == DIAMOND:
        return f"<{_print_regex(f.args[0], 0)}>{_wrap(f.args[1], _UNARY_PREC)}"
    if op == BOX:
        return f"[{_print_regex(f.args[0], 0)}]{_wrap(f.args[1], _UNARY_PREC)}"
    raise AssertionError(op)


def _wrap(f: Formula, need: int) -> str:
    text = _print(f)
    return f"({text})" if _prec(f) < need else text


_REGEX_PREC = {CHOICE: 0, SEQ: 1, STAR: 2, TEST: 2, PROP: 3}


def _print_regex(r: Regex, need: int) -> str:
    op = r.op
    if op == PROP:
        inner = r.args[0]
        text = _print(inner)
        return text if _prec(inner) >= _ATOMIC_PREC else f"({text})"
    if op == TEST:
        inner = r.args[0]
        text = _print(inner)
        text = text if _prec(inner) >= _ATOMIC_PREC else f"({text})"
        out = text + "?"
    elif op == STAR:
        out = _print_regex(r.args[0], 2) + "*"
    else:  # SEQ, CHOICE: left-associative
        p = _REGEX_PREC[op]
        out = f"{_print_regex(r.args[0], p)}{' ; ' if op == SEQ else ' + '}{_print_regex(r.args[1], p + 1)}"
    return f"({out})" if _REGEX_PREC[op] < need else out


# --------------------------------------------------------------------------- negation normal form etc.


def nnf(f: Formula) -> Formula:
    """Negation normal form: ``!`` only on atoms and ``last``; no ``->`` or ``<->``."""
    return _nnf(f, False, {})


def _nnf(f: Formula, neg: bool, memo: dict) -> Formula:
    key = (f, neg)
    if key in memo:
        return memo[key]
    op, args = f.op, f.args
    if op in (ATOM, LAST):
        out = Not(f) if neg else f
    elif op == TRUE:
        out = false if neg else true
    elif op == FALSE:
        out = true if neg else false
    elif op == NOT:
        out = _nnf(args[0], not neg, memo)
    elif op in (AND, OR):
        a, b = (_nnf(x, neg, memo) for x in args)
        out = Formula((OR if op == AND else AND) if neg else op, (a, b))
    elif op == IMPLIES:  # a -> b == !a | b
        a, b = _nnf(args[0], not neg, memo), _nnf(args[1], neg, memo)
        out = Formula(AND if neg else OR, (a, b))
    elif op == EQUIV:  # a <-> b == (a -> b) & (b -> a), expanded here: one frame a level in deep nests
        a, b = args
        pa, na, pb, nb = _nnf(a, False, memo), _nnf(a, True, memo), _nnf(b, False, memo), _nnf(b, True, memo)
        # (a & !b) | (b & !a) when negated, else (!a | b) & (!b | a)
        out = Or(And(pa, nb), And(pb, na)) if neg else And(Or(na, pb), Or(nb, pa))
    elif op in (NEXT, WEAK_NEXT, EVENTUALLY, ALWAYS):
        dual = {NEXT: WEAK_NEXT, WEAK_NEXT: NEXT, EVENTUALLY: ALWAYS, ALWAYS: EVENTUALLY}
        out = Formula(dual[op] if neg else op, (_nnf(args[0], neg, memo),))
    elif op in (UNTIL, RELEASE):
        a, b = (_nnf(x, neg, memo) for x in args)
        out = Formula((RELEASE if op == UNTIL else UNTIL) if neg else op, (a, b))
    elif op in (DIAMOND, BOX):
        rho = _nnf_regex(args[0], memo)
        body = _nnf(args[1], neg, memo)
        out = Formula((BOX if op == DIAMOND else DIAMOND) if neg else op, (rho, body))
    else:
        raise AssertionError(op)
    memo[key] = out
    return out


def _nnf_regex(r: Regex, memo: dict) -> Regex:
    if r.op in (PROP, TEST):
        return Regex(r.op, (_nnf(r.args[0], False, memo),))
    return Regex(r.op, tuple(_nnf_regex(a, memo) for a in r.args))


def simplify(f: Formula) -> Formula:
    """Cheap rewrites that preserve the truth at every position (so on every trace, the empty one too):
    constants, double negation, idempotence, ``F F``, ``G G``, ``true U b``, ``false R b``."""
    return _simplify(f, {})


def _simplify(f: Formula, memo: dict) -> Formula:
    if f in memo:
        return memo[f]
    op = f.op
    args = tuple(_simplify(a, memo) if isinstance(a, Formula) else _simplify_regex(a, memo) for a in f.args)
    out = Formula(op, args, f.name)
    if op == NOT:
        (a,) = args
        out = {TRUE: false, FALSE: true}.get(a.op) or (a.args[0] if a.op == NOT else out)
    elif op == AND:
        a, b = args
        if a is false or b is false:
            out = false
        elif a is true or a is b:
            out = b
        elif b is true:
            out = a
    elif op == OR:
        a, b = args
        if a is true or b is true:
            out = true
        elif a is false or a is b:
            out = b
        elif b is false:
            out = a
    elif op == IMPLIES:
        a, b = args
        if a is false or b is true:
            out = true
        elif a is true:
            out = b
    # only rewrites that also hold at the end position (reachable inside <ρ>/[ρ], and the empty trace):
    # F true, G false, a U true, a R false, false U b, true R b differ from their "obvious" forms there
    elif op in (EVENTUALLY, ALWAYS):
        (a,) = args
        if a.op == op or a is (false if op == EVENTUALLY else true):
            out = a
    elif op == UNTIL:
        a, b = args
        if b is false:
            out = false
        elif a is true:
            out = F(b)
    elif op == RELEASE:
        a, b = args
        if b is true:
            out = true
        elif a is false:
            out = G(b)
    memo[f] = out
    return out


def _simplify_regex(r: Regex, memo: dict) -> Regex:
    return Regex(
        r.op,
        tuple(_simplify(a, memo) if isinstance(a, Formula) else _simplify_regex(a, memo) for a in r.args),
    )
