"""The compiler against the direct evaluator: exact languages, minimality, dead states, families, guards."""

from __future__ import annotations

import itertools
import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rbplatform.logic import (
    AtomsError,
    DenseTableError,
    TooManyStatesError,
    compile_dfa,
    evaluate,
    evaluate_prefixes,
    parse,
)
from rbplatform.logic import syntax as s

from .strategies import formulas as shared_formulas

pytestmark = pytest.mark.filterwarnings("ignore:Generating overly large repr")

ATOMS = ("a", "b", "c")


def formulas(max_leaves: int = 10):
    return shared_formulas(ATOMS, max_leaves, regex_leaves=4)


LETTERS = [frozenset(x) for r in range(4) for x in itertools.combinations(ATOMS, r)]
traces = st.lists(st.sampled_from(LETTERS), min_size=0, max_size=7)


def moore_size(dfa) -> int:
    """An independent minimal-size computation on the dense table (reachable part, Moore rounds)."""
    table = dfa.transitions
    reach, seen = [dfa.initial], {dfa.initial}
    for q in reach:
        for t in table[q]:
            if t not in seen:
                seen.add(t)
                reach.append(t)
    block = {q: q in dfa.accepting for q in reach}
    count = len(set(block.values()))
    while True:
        sig = {q: (block[q], *(block[t] for t in table[q])) for q in reach}
        ids: dict = {}
        block = {q: ids.setdefault(sig[q], len(ids)) for q in reach}
        if len(ids) == count:
            return count
        count = len(ids)


def cannot_accept(dfa) -> set[int]:
    table, acc = dfa.transitions, set(dfa.accepting)
    alive = set(acc)
    changed = True
    while changed:
        changed = False
        for q in range(dfa.num_states):
            if q not in alive and any(t in alive for t in table[q]):
                alive.add(q)
                changed = True
    return set(range(dfa.num_states)) - alive


# ------------------------------------------------------------------------------- exact languages


@pytest.mark.parametrize(
    ("formula", "atoms", "transitions", "accepting"),
    [
        ("F a", ("a",), [[0, 1], [1, 1]], [1]),
        ("G a", ("a",), [[1, 0], [1, 1]], [0]),
        ("a", ("a",), [[1, 2], [1, 1], [2, 2]], [2]),
        ("X a", ("a",), [[1, 1], [2, 3], [2, 2], [3, 3]], [3]),
        ("WX a", ("a",), [[1, 1], [2, 3], [2, 2], [3, 3]], [0, 1, 3]),
        ("last", (), [[1], [2], [2]], [1]),
        ("a U b", ("a", "b"), [[1, 0, 2, 2], [1, 1, 1, 1], [2, 2, 2, 2]], [2]),
        ("a R b", ("a", "b"), [[1, 1, 0, 2], [1, 1, 1, 1], [2, 2, 2, 2]], [0, 2]),
        ("G(a -> F b)", ("a", "b"), [[0, 1, 0, 0], [1, 1, 0, 0]], [0]),
        ("F(a & last)", ("a",), [[0, 1], [0, 1]], [1]),
        ("true", (), [[0]], [0]),
        ("false", (), [[0]], []),
        # a, then b, then a last position: exactly three letters
        (
            "<a ; b>last",
            ("a", "b"),
            [[1, 2, 1, 2], [1, 1, 1, 1], [1, 1, 3, 3], [4, 4, 4, 4], [1, 1, 1, 1]],
            [4],
        ),
    ],
)
def test_exact_language_of_small_formulas(formula, atoms, transitions, accepting):
    dfa = compile_dfa(formula)
    assert dfa.atoms == atoms
    assert dfa.initial == 0
    assert dfa.transitions == transitions
    assert list(dfa.accepting) == accepting
    assert set(dfa.dead) == cannot_accept(dfa)


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(formulas(), st.lists(traces, min_size=6, max_size=6))
def test_dfa_agrees_with_the_evaluator_on_every_prefix(f, some_traces):
    dfa = compile_dfa(f, atoms=ATOMS)
    for trace in some_traces:
        states = dfa.run(trace)
        got = [q in dfa.accepting for q in states]
        assert got == evaluate_prefixes(f, trace), (str(f), [sorted(x) for x in trace])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(formulas())
def test_dfa_is_minimal_complete_and_marks_exactly_the_dead_states(f):
    dfa = compile_dfa(f, atoms=ATOMS)
    table = dfa.transitions
    assert len(table) == dfa.num_states and all(len(row) == 8 for row in table)
    assert all(0 <= t < dfa.num_states for row in table for t in row)
    assert moore_size(dfa) == dfa.num_states
    assert set(dfa.dead) == cannot_accept(dfa)
    assert len(dfa.dead) <= 1  # minimal: all rejecting sinks are one state
    assert (dfa.initial in dfa.accepting) == evaluate(f, [])


def test_thousand_seeded_random_formulas_against_the_evaluator():
    """A fixed-seed sweep (independent of hypothesis' shrinking): 1000 formulas, 12 traces each."""
    rng = random.Random(2013)
    for _ in range(1000):
        f = _random_formula(rng, 4)
        dfa = compile_dfa(f, atoms=ATOMS)
        for _ in range(12):
            trace = [rng.choice(LETTERS) for _ in range(rng.randint(0, 6))]
            assert dfa.accepts(trace) == evaluate(f, trace), (str(f), [sorted(x) for x in trace])


def _random_formula(rng: random.Random, depth: int) -> s.Formula:
    if depth == 0 or rng.random() < 0.2:
        return rng.choice([s.atom(x) for x in ATOMS] * 4 + [s.true, s.false, s.last])
    roll = rng.randrange(13)
    if roll < 5:
        return [s.Not, s.X, s.WX, s.F, s.G][roll](_random_formula(rng, depth - 1))
    if roll < 11:
        op = [s.And, s.Or, s.Implies, s.Equiv, s.U, s.R][roll - 5]
        return op(_random_formula(rng, depth - 1), _random_formula(rng, depth - 1))
    return (s.diamond if roll == 11 else s.box)(_random_regex(rng, 2), _random_formula(rng, depth - 1))


def _random_regex(rng: random.Random, depth: int) -> s.Regex:
    roll = rng.randrange(5 if depth else 2)
    if roll == 0:
        x, y = s.atom(rng.choice(ATOMS)), s.atom(rng.choice(ATOMS))
        return s.prop(rng.choice([x, s.Not(x), s.And(x, y), s.Or(x, y), s.true]))
    if roll == 1:
        return s.test(_random_formula(rng, 1))
    if roll == 2:
        return s.seq(_random_regex(rng, depth - 1), _random_regex(rng, depth - 1))
    if roll == 3:
        return s.choice(_random_regex(rng, depth - 1), _random_regex(rng, depth - 1))
    return s.star(_random_regex(rng, depth - 1))


# ------------------------------------------------------------------------------ LDLf against LTLf

EQUIVALENT = [
    ("F a", "<true*>a"),
    ("G a", "[true*](a | [true]false)"),
    ("X b", "<true>(b & <true>true)"),
    ("WX b", "[true](b | [true]false)"),
    ("a U b", "<(a? ; true)*>(b & <true>true)"),
    ("a R b", "!<((!a)? ; true)*>(!b & <true>true)"),
    ("last", "<true>[true]false"),
    ("G(a -> X F b)", "[true*](a -> <true ; true*>b)"),
    ("F(a & X F(b & F c))", "<true* ; a ; true*>(b & <true*>c)"),
    ("F(a & X(b & F c))", "<true* ; a ; b><true*>c | F(a & X(b & c))"),
    ("a & X(a & X(a & last))", "<a ; a ; a>[true]false"),
]


@pytest.mark.parametrize(("ltl", "ldl"), EQUIVALENT)
def test_ldlf_formulas_compile_to_the_same_dfa_as_their_ltlf_equivalents(ltl, ldl):
    x, y = compile_dfa(ltl, atoms=ATOMS), compile_dfa(ldl, atoms=ATOMS)
    # minimal DFAs numbered breadth first over the same alphabet: equal languages, identical tables
    assert x.transitions == y.transitions
    assert x.accepting == y.accepting


def test_the_initial_state_says_what_the_formula_says_of_the_empty_trace():
    for text, accepts_empty in [("G a", True), ("F a", False), ("!a", True), ("WX a", True), ("last", False)]:
        dfa = compile_dfa(text)
        assert (dfa.initial in dfa.accepting) is accepts_empty is evaluate(text, [])


# ----------------------------------------------------------------------------------- families


def nested_eventualities(n: int) -> str:
    return "".join(f"F(a{i} & " for i in range(1, n)) + f"F a{n}" + ")" * (n - 1)


@pytest.mark.parametrize(
    ("formula", "states"),
    [
        (nested_eventualities(64), 65),
        (" U ".join(f"a{i}" for i in range(1, 65)), 65),
        (" & ".join(f"F a{i}" for i in range(1, 7)), 64),
        (" & ".join(f"G(a{i} -> F b{i})" for i in range(1, 5)), 16),
        ("G(a -> " + "X " * 5 + "b)", 33),
        (" | ".join(f"G a{i}" for i in range(1, 9)), 2**8 + 1 - 1),
    ],
)
def test_family_sizes(formula, states):
    dfa = compile_dfa(formula)
    assert dfa.num_states == states


def test_nested_eventualities_exactly():
    n = 64
    dfa = compile_dfa(nested_eventualities(n))
    assert dfa.dead == () and len(dfa.accepting) == 1
    assert not dfa.is_dense  # 2**64 columns: the transitions stay symbolic
    atoms = [f"a{i}" for i in range(1, n + 1)]
    q = dfa.initial
    for i in range(n):  # one atom at a time: every letter makes progress once
        assert q not in dfa.accepting
        q = dfa.next_state(q, {atoms[i]})
    assert q in dfa.accepting
    assert dfa.next_state(dfa.initial, set(atoms)) in dfa.accepting  # all at once
    assert dfa.next_state(dfa.initial, {atoms[1]}) == dfa.initial  # a2 before a1 is no progress
    with pytest.raises(DenseTableError, match="dense transition table"):
        dfa.transitions  # noqa: B018


def test_max_states_stops_with_a_clear_error():
    with pytest.raises(TooManyStatesError, match="more than max_states=50 states"):
        compile_dfa(" & ".join(f"F a{i}" for i in range(1, 10)), max_states=50)


def test_max_states_stops_a_formula_whose_first_successors_are_already_exponential():
    """One state of ``F a1 & ... & F a40`` has 2**40 successors: the bound must act while they are built."""
    with pytest.raises(TooManyStatesError, match=r"decision-diagram nodes .* max_states=1000 sets"):
        compile_dfa(" & ".join(f"F a{i}" for i in range(1, 41)), max_states=1000)


@pytest.mark.parametrize("n", [6, 8])
def test_a_formula_with_exactly_max_states_states_still_compiles(n):
    """The diagram bound leaves room for every state that max_states allows (2**n states here)."""
    assert compile_dfa(" & ".join(f"F a{i}" for i in range(1, n + 1)), max_states=2**n).num_states == 2**n
    assert compile_dfa(f"G(a -> {'X ' * n}b)", max_states=2**n + 1).num_states == 2**n + 1


def test_atoms_fix_the_alphabet_and_bit_order():
    base = compile_dfa("a U b")
    dfa = compile_dfa("a U b", atoms=["z", "b", "a"])
    assert dfa.atoms == ("z", "b", "a") and dfa.num_states == base.num_states
    for v in range(8):
        b, a = v >> 1 & 1, v >> 2 & 1  # bit 0 is z
        assert dfa.transitions[0][v] == base.transitions[0][a | b << 1]
    with pytest.raises(AtomsError, match="not among the given atoms"):
        compile_dfa("a U b", atoms=["a"])
    with pytest.raises(AtomsError, match="repeats a"):
        compile_dfa("a", atoms=["a", "a"])


def test_state_labels_name_the_obligations():
    dfa = compile_dfa("F(a & F b)")
    assert dfa.labels == ("F((a & F(b)))", "F(b)", "true")
    assert compile_dfa("G(a -> F b)").labels == ("G((!a | F(b)))", "F(b) & G((!a | F(b)))")
    assert str(dfa.formula) == "F(a & F b)" and dfa.compile_seconds > 0


def test_compile_accepts_a_parsed_formula():
    f = parse("G(a -> F b)")
    assert compile_dfa(f).transitions == compile_dfa("G(a -> F b)").transitions
