"""The compiler's states: BDDs over obligations are canonical propositionally and use known implications."""

from __future__ import annotations

import itertools
import random

from rbplatform.logic import parse
from rbplatform.logic import syntax as s
from rbplatform.logic.obligations import FALSE, TRUE, Obligations
from rbplatform.logic.terms import AND, LIT, OR, Terms


def _setup(atoms="abcde"):
    terms = Terms(tuple(atoms))
    return terms, Obligations(terms)


def _node(terms: Terms, ob: Obligations, text: str) -> int:
    return ob.state_of(terms.from_formula(s.nnf(parse(text)))).node


def _random_boolean(terms: Terms, rng: random.Random, depth: int):
    if depth == 0 or rng.random() < 0.2:
        return terms.lit(rng.randrange(len(terms.atoms)), rng.random() < 0.5)
    kids = [_random_boolean(terms, rng, depth - 1) for _ in range(rng.randint(2, 3))]
    return terms.and_(kids) if rng.random() < 0.5 else terms.or_(kids)


def _truth(t, valuation: int) -> bool:
    if t.op == LIT:
        return bool(valuation >> t.a & 1) == t.b
    if t.op == AND:
        return all(_truth(c, valuation) for c in t.a)
    if t.op == OR:
        return any(_truth(c, valuation) for c in t.a)
    return t.op == 0  # TT


def _node_truth(ob: Obligations, n: int, valuation: int) -> bool:
    while n > TRUE:
        v = ob.var[n]
        lit = ob.pos[v]  # a literal term: is it true under the valuation?
        n = ob.hi[n] if bool(valuation >> lit.a & 1) == lit.b else ob.lo[n]
    return n == TRUE


def test_boolean_combinations_are_one_node_per_function():
    """Random and/or trees over literals: the node computes the tree's truth table, and two trees with
    the same truth table are the same node (states, simplified, too)."""
    terms, ob = _setup()
    rng = random.Random(3)
    by_table: dict[tuple[bool, ...], set[int]] = {}
    for _ in range(400):
        t = _random_boolean(terms, rng, 4)
        n = ob.of_term(t)
        table = tuple(_truth(t, v) for v in range(32))
        assert tuple(_node_truth(ob, n, v) for v in range(32)) == table
        assert ob.state_of(t).node == n  # literals imply nothing of one another: nothing to simplify
        by_table.setdefault(table, set()).add(n)
    assert all(len(nodes) == 1 for nodes in by_table.values())
    assert len(by_table) > 50


def test_propositionally_equivalent_obligations_are_one_state():
    terms, ob = _setup()
    node = lambda text: _node(terms, ob, text)  # noqa: E731
    assert node("F a | G !a") == TRUE and node("F a & G !a") == FALSE
    assert node("(X a & F b) | (X a & !F b)") == node("X a")
    assert node("(F a <-> G b) <-> !(F a <-> G b)") == FALSE
    assert node("F a & (F a | a U b)") == node("F a")


def test_implied_obligations_are_absorbed():
    terms, ob = _setup()
    node = lambda text: _node(terms, ob, text)  # noqa: E731
    assert node("F b | F(a & F b)") == node("F b")
    assert node("F b & F(a & F b)") == node("F(a & F b)")
    assert node("(b U c) | a U (b U c)") == node("a U (b U c)")
    assert node("c | (b U c)") == node("b U c")
    assert node("X a & WX a") == node("X a") and node("X a | WX a") == node("WX a")
    assert node("X a & WX !a") == FALSE
    assert node("F(a & F(b & F(c & F d))) | F(c & F d) | F d") == node("F d")


def test_until_chain_states_stay_linear():
    """The successors of a1 U (a2 U ... U an) are its n suffixes (and true/false), not subsets of them."""
    from rbplatform.logic import compile_dfa
    from rbplatform.logic import compiler as c

    n = 10
    text = " U (".join(f"a{i}" for i in range(1, n + 1)) + ")" * (n - 1)
    f = parse(text)
    terms = Terms(tuple(sorted(f.atoms)))
    derivs = c._Derivatives(terms)
    states, _ = c._explore(derivs, derivs.ob.state_of(terms.from_formula(s.nnf(f))), 1000, f)
    assert len(states) == n + 1 == compile_dfa(text).num_states
    assert all(a.node != b.node for a, b in itertools.combinations(states, 2))


def test_and_or_of_two_literal_states_agree_with_the_simplified_diagram():
    """``state_and``/``state_or`` of two one-obligation states (the fast path) give the node that
    simplifying the Boolean combination gives."""
    terms, ob = _setup()
    texts = [
        "F b",
        "F(a & F b)",
        "b U c",
        "a U (b U c)",
        "c",
        "X a",
        "WX a",
        "WX !a",
        "G !a",
        "F a",
        "G(a -> F b)",
    ]
    lits = [terms.from_formula(s.nnf(parse(t))) for t in texts]
    for p, q in itertools.product(lits, repeat=2):
        x, y = ob.state_of(p), ob.state_of(q)
        assert ob.state_and(x, y).node == ob.state_of(terms.and_((p, q))).node, (p, q)
        assert ob.state_or(x, y).node == ob.state_of(terms.or_((p, q))).node, (p, q)
