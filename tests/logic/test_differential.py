"""The compiler against an independent reference: MONA on ltlf2dfa's encoding (Debian's `mona`).

For every formula: the languages agree on every non-empty trace (a product BFS over the explicit
alphabet; a failure names a shortest distinguishing trace and the smallest failing subformula), the
compiled DFA is minimal (its state count is the minimal DFA's for its language, whatever it says about
the empty trace), and its dead states are exactly those that can no longer reach acceptance.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import pytest

from rbplatform.logic import compile_dfa

from . import formula_gen as gen
from .languages import dead_states, describe_trace, distinguishing_trace, explicit, minimal_size
from .languages import with_empty_trace as with_empty
from .reference import MONA, ReferenceDFA, reference_dfa

pytestmark = [
    pytest.mark.mona,
    pytest.mark.skipif(MONA is None, reason="Debian's `mona` is not installed (apt-get install mona)"),
]

SEEDS = range(10)
FORMULAS_PER_SEED = 110  # 1100 random formulas in all
MONA_THREADS = 2


def _atoms_for(tree: gen.Tree, index: int) -> tuple[str, ...] | None:
    """Mostly the compiler's own atom order; every third formula a reversed superset with an extra atom."""
    if index % 3:
        return None
    return tuple(sorted(gen.atoms_of(tree) | {"z"}, reverse=True))


def _problem(tree: gen.Tree, ref: ReferenceDFA, atoms: tuple[str, ...] | None) -> str | None:
    """What is wrong with the compiler's DFA for ``tree`` (None if nothing)."""
    dfa = compile_dfa(gen.to_ours(tree), atoms=atoms)
    expected_atoms = atoms if atoms is not None else tuple(sorted(gen.atoms_of(tree)))
    if tuple(dfa.atoms) != expected_atoms:
        return f"atoms {tuple(dfa.atoms)} instead of {expected_atoms}"
    ours = explicit(dfa)
    trace = distinguishing_trace(ours, ref)
    if trace is not None:
        verdict = "accepts" if ref.accepts(trace) else "rejects"
        return f"MONA {verdict} the trace {describe_trace(trace)} and the compiler does not"
    minimal = minimal_size(with_empty(ref, ours.initial in ours.accepting))
    if ours.num_states != minimal:
        return f"{ours.num_states} states, the minimal DFA has {minimal}"
    if frozenset(int(s) for s in dfa.dead) != dead_states(ours):
        return f"dead states {sorted(dfa.dead)}, should be {sorted(dead_states(ours))}"
    return None


def _subtrees(tree: gen.Tree) -> list[gen.Tree]:
    found = [tree]
    if tree[0] != "ap":
        for child in tree[1:]:
            found += _subtrees(child)
    return found


def _smallest_failure(tree: gen.Tree) -> tuple[gen.Tree, str]:
    """The smallest subformula of a failing formula that fails too (a readable counterexample)."""
    for sub in sorted(set(_subtrees(tree)), key=lambda t: (gen.size_of(t), gen.to_ours(t))):
        problem = _problem(sub, reference_dfa(gen.to_ltlf2dfa(sub)), None)
        if problem:
            return sub, problem
    return tree, _problem(tree, reference_dfa(gen.to_ltlf2dfa(tree)), None) or "fails only with atoms given"


def _check_all(trees: list[gen.Tree]) -> None:
    """Compare every tree with MONA; MONA runs in a small thread pool while the compiler runs here."""
    atom_orders = [_atoms_for(tree, i) for i, tree in enumerate(trees)]
    failures = []
    with ThreadPoolExecutor(MONA_THREADS) as pool:
        refs = [
            pool.submit(reference_dfa, gen.to_ltlf2dfa(tree), atoms or tuple(sorted(gen.atoms_of(tree))))
            for tree, atoms in zip(trees, atom_orders, strict=True)
        ]
        for tree, atoms, ref in zip(trees, atom_orders, refs, strict=True):
            problem = _problem(tree, ref.result(), atoms)
            if problem:
                failures.append((tree, atoms, problem))
    if failures:
        tree, atoms, problem = failures[0]
        small, small_problem = _smallest_failure(tree)
        pytest.fail(
            f"{len(failures)} of {len(trees)} formulas disagree with MONA; the first: {gen.to_ours(tree)} "
            f"(atoms {atoms}): {problem}\nsmallest failing subformula: {gen.to_ours(small)}: {small_problem}"
        )


@pytest.mark.parametrize("seed", SEEDS)
def test_random_formulas_agree_with_mona(seed):
    trees = gen.random_formulas(seed, FORMULAS_PER_SEED, max_atoms=5, max_size=10)
    assert {op for tree in trees for op in _operators(tree)} >= {*gen.UNARY, *gen.BINARY, *gen.CONSTANTS}
    _check_all(trees)


def test_larger_random_formulas_agree_with_mona():
    _check_all(gen.random_formulas(99, 60, max_atoms=5, max_size=16, min_size=11))


FAMILY_CASES = [(family.name, n) for family in gen.FAMILIES for n in family.test_sizes]


@pytest.mark.parametrize(("name", "n"), FAMILY_CASES, ids=[f"{name}-{n}" for name, n in FAMILY_CASES])
def test_benchmark_family_agrees_with_mona(name, n):
    _check_all([gen.family(name).build(n)])


@pytest.mark.parametrize("n", [2, 4, 8, 12])
def test_benchmark_random_formulas_agree_with_mona(n):
    _check_all(gen.random_of_size(n))


def _operators(tree: gen.Tree) -> set[str]:
    return {t[0] for t in _subtrees(tree)} - {"ap"}
