"""The reference itself: MONA on ltlf2dfa's encoding, against the textbook semantics and by hand.

If the reference were wrong, the differential tests would prove nothing; these tests need only
`mona` and ltlf2dfa, not the compiler.
"""

from __future__ import annotations

import itertools
import random
from concurrent.futures import ThreadPoolExecutor

import pytest

from . import formula_gen as gen
from .languages import distinguishing_trace, minimal_size, with_empty_trace
from .reference import MONA, MonaTimeout, mona_program, reference_dfa, run_mona

MONA_THREADS = 2

pytestmark = [
    pytest.mark.mona,
    pytest.mark.skipif(MONA is None, reason="Debian's `mona` is not installed (apt-get install mona)"),
]


def _holds(tree: gen.Tree, trace: list[frozenset[str]], i: int) -> bool:
    """De Giacomo and Vardi's (IJCAI 2013) LTLf semantics at position i of a non-empty trace."""
    op, n = tree[0], len(trace)
    if op == "ap":
        return tree[1] in trace[i]
    if op in ("true", "false"):
        return op == "true"
    if op == "last":
        return i == n - 1
    if op == "!":
        return not _holds(tree[1], trace, i)
    if op == "X":
        return i + 1 < n and _holds(tree[1], trace, i + 1)
    if op == "WX":
        return i + 1 >= n or _holds(tree[1], trace, i + 1)
    if op == "F":
        return any(_holds(tree[1], trace, j) for j in range(i, n))
    if op == "G":
        return all(_holds(tree[1], trace, j) for j in range(i, n))
    left, right = tree[1], tree[2]
    if op == "&":
        return _holds(left, trace, i) and _holds(right, trace, i)
    if op == "|":
        return _holds(left, trace, i) or _holds(right, trace, i)
    if op == "->":
        return not _holds(left, trace, i) or _holds(right, trace, i)
    if op == "<->":
        return _holds(left, trace, i) == _holds(right, trace, i)
    if op == "U":
        return any(
            _holds(right, trace, j) and all(_holds(left, trace, k) for k in range(i, j)) for j in range(i, n)
        )
    if op == "R":
        return all(
            _holds(right, trace, j) or any(_holds(left, trace, k) for k in range(i, j)) for j in range(i, n)
        )
    raise ValueError(op)


def _subtrees(tree: gen.Tree) -> list[gen.Tree]:
    return [tree] if tree[0] == "ap" else [tree, *(s for child in tree[1:] for s in _subtrees(child))]


def _bit_rows(width: int) -> list[tuple[int, ...]]:
    return list(itertools.product((0, 1), repeat=width))


def test_reference_agrees_with_textbook_semantics():
    """MONA on ltlf2dfa's encoding decides every short non-empty trace as the definition does."""
    rng = random.Random(7)
    trees = [gen.random_formula(rng, "abc"[: rng.randint(1, 3)], rng.randint(1, 8)) for _ in range(250)]
    with ThreadPoolExecutor(MONA_THREADS) as pool:
        refs = list(pool.map(lambda t: reference_dfa(gen.to_ltlf2dfa(t)), trees))
    assert {t[0] for tree in trees for t in _subtrees(tree)} >= {*gen.UNARY, *gen.BINARY, *gen.CONSTANTS}
    for tree, ref in zip(trees, refs, strict=True):
        letters = [frozenset(itertools.compress(ref.atoms, bits)) for bits in _bit_rows(len(ref.atoms))]
        for length in (1, 2, 3, 4) if len(ref.atoms) < 3 else (1, 2, 3):
            for trace in itertools.product(letters, repeat=length):
                assert ref.accepts(trace) == _holds(tree, list(trace), 0), (gen.to_ours(tree), trace)


def test_reference_dfa_of_g_a_implies_f_b_is_exact():
    ref = reference_dfa("G(a -> F(b))")
    assert ref.atoms == ("a", "b")
    # empty trace: MONA accepts it (G holds vacuously); the minimal DFA has two states either way
    assert ref.initial in ref.accepting
    assert minimal_size(ref) == 2
    assert minimal_size(with_empty_trace(ref, accepts_empty=False)) == 3
    assert ref.accepts([{"a"}, set(), {"b"}])
    assert not ref.accepts([{"b"}, {"a"}])


def test_reference_last_and_weak_next_on_short_traces():
    last = reference_dfa("last")
    assert [last.accepts([set()] * n) for n in (1, 2, 3)] == [True, False, False]
    weak = reference_dfa("WX false")
    strong = reference_dfa("X true")
    assert [weak.accepts([set()] * n) for n in (1, 2, 3)] == [True, False, False]
    assert [strong.accepts([set()] * n) for n in (1, 2, 3)] == [False, True, True]


@pytest.mark.parametrize(
    ("name", "sizes"),
    [
        ("nested eventualities", lambda n: n + 1),
        ("eventuality conjunction", lambda n: 2**n),
        ("until chain", lambda n: max(n + 1, 3)),  # n = 1 is the atom a1: initial, accepting, dead
        ("response conjunction", lambda n: 2**n),
        ("bounded response", lambda n: 2**n + 1),
    ],
)
def test_reference_family_sizes_are_the_known_minimal_sizes(name, sizes):
    family = gen.family(name)
    for n in family.test_sizes[:4]:
        ref = reference_dfa(gen.to_ltlf2dfa(family.build(n)))
        accepts_empty = ref.initial in ref.accepting
        assert minimal_size(ref) == sizes(n), (name, n, accepts_empty)


def test_distinguishing_trace_is_a_shortest_one():
    eventually, always, now = reference_dfa("F a"), reference_dfa("G a"), reference_dfa("a")
    assert distinguishing_trace(eventually, eventually) is None
    assert distinguishing_trace(now, always) == [frozenset("a"), frozenset()]
    assert distinguishing_trace(eventually, now) == [frozenset(), frozenset("a")]
    # different atom sets compare over their union
    assert distinguishing_trace(reference_dfa("a | (b & !b)"), reference_dfa("a")) is None


def test_mona_is_stopped_at_its_time_limit():
    program = mona_program(gen.to_ltlf2dfa(gen.nested_eventualities(16)))  # about 20 s in full
    with pytest.raises(MonaTimeout):
        run_mona(program, timeout=0.5)
