"""LDLf (`<ρ>φ`, `[ρ]φ` with `;` `+` `*` `φ?`) compiled by rbplatform, checked on non-empty traces.

Each LDLf formula is compared, by DFA language equivalence, with an LTLf equivalent compiled by the
independent reference (MONA on ltlf2dfa's encoding) — hand-written cases, and the standard LTLf-to-LDLf
translation (De Giacomo and Vardi, IJCAI 2013) of random LTLf formulas. Regular properties LTLf cannot
state (parity of the length) are compared with DFAs written out by hand.

Semantics: De Giacomo and Vardi's. A propositional step or an atom needs a position (it is false at the
end, just after the last position, where `[true]false` holds), so `[true*]a` is unsatisfiable while
`[true*](a | [true]false)` is `G a`.
"""

from __future__ import annotations

import random
from concurrent.futures import ThreadPoolExecutor

import pytest

from rbplatform.logic import compile_dfa

from . import formula_gen as gen
from .languages import describe_trace, distinguishing_trace, explicit, minimal_size, with_empty_trace
from .reference import MONA, ReferenceDFA, reference_dfa

pytestmark = [
    pytest.mark.mona,
    pytest.mark.skipif(MONA is None, reason="Debian's `mona` is not installed (apt-get install mona)"),
]

END = "[true]false"

# (LDLf in rbplatform's syntax, an LTLf equivalent in ltlf2dfa's syntax)
CASES = [
    # the eventuality and the invariant as regular-expression modalities
    ("<true*>a", "F a"),
    ("<true*>(a & b)", "F (a & b)"),
    (f"[true*](a | {END})", "G a"),
    (f"[true*]((a -> b) | {END})", "G (a -> b)"),
    ("[true*]a", "false"),  # the end position is reachable and has no a
    ("[true*]<true>true", "false"),
    ("<a*>[true]false", "G a"),
    # tests and sequences
    ("<a?;true>b", "a & X b"),
    ("<a;b>true", "a & X b"),
    ("<a;b;c>true", "a & X (b & X c)"),
    ("<(a?;true)*>b", "a U b"),
    ("<(a?)*>b", "b"),
    ("<(F b)?;true>true", "F b"),
    ("<(<a>true)?;true>b", "a & X b"),
    ("<true;true>true", "X true"),
    ("<true>true", "true"),
    (END, "false"),
    (f"<true>{END}", "last"),
    (f"[true](a | {END})", "WX a"),
    ("<true>a", "X a"),
    (f"[(!a?;true)*](b | {END})", "a R b"),
    # choice, and propositional formulas as steps
    ("<a + b>true", "a | b"),
    ("<a + (b;c)>true", "a | (b & X c)"),
    ("<(a + b)*>c", "(a | b) U c"),
    ("<(a & !b)>true", "a & !b"),
    ("<!a>true", "!a"),
    ("[a]false", "!a"),
    ("[a*]false", "false"),
    ("<(a -> b)>true", "a -> b"),
    # precedence: `+` < `;` < postfix `*` `?`; a modality binds like a prefix operator
    ("<a;b + c>true", "(a & X b) | c"),
    ("<a*;b>true", "a U b"),
    ("<a;b*>c", "a & X (b U c)"),
    ("<a>b & c", "(a & X b) & c"),
    ("!<a>true", "!a"),
    # LDLf and LTLf mixed
    (f"<true*>(a & [true*](b | {END}))", "F (a & G b)"),
    ("G(a -> <true;true>b)", "G (a -> X X b)"),
    ("F <a;b>true", "F (a & X b)"),
    ("(<a*>b) U c", "(a U b) U c"),
    ("<true*>(G a)", "true"),  # G a holds vacuously at the end, which <true*> reaches
]


def _problem(ldlf: str, ref: ReferenceDFA) -> str | None:
    dfa = compile_dfa(ldlf, atoms=ref.atoms)
    ours = explicit(dfa)
    trace = distinguishing_trace(ours, ref)
    if trace is not None:
        verdict = "accepts" if ref.accepts(trace) else "rejects"
        return f"the reference {verdict} {describe_trace(trace)}, the compiler does not"
    minimal = minimal_size(with_empty_trace(ref, ours.initial in ours.accepting))
    if ours.num_states != minimal:
        return f"{ours.num_states} states, the minimal DFA has {minimal}"
    return None


@pytest.mark.parametrize(("ldlf", "ltlf"), CASES, ids=[c[0] for c in CASES])
def test_ldlf_case_equals_its_ltlf_equivalent(ldlf, ltlf):
    atoms = tuple(sorted(set("abc") & set(ldlf + ltlf)))
    problem = _problem(ldlf, reference_dfa(ltlf, atoms))
    assert problem is None, f"{ldlf} vs {ltlf}: {problem}"


def to_ldlf(tree: gen.Tree, rng: random.Random) -> str:
    """The LDLf translation of an LTLf tree (atoms printed as `a` or `<a>true` at random)."""
    op = tree[0]
    if op == "ap":
        return tree[1] if rng.random() < 0.5 else f"<{tree[1]}>true"
    args = [to_ldlf(child, rng) for child in tree[1:]]
    if op in ("true", "false"):
        return op
    if op == "last":
        return f"<true>{END}"
    if op == "!":
        return f"!({args[0]})"
    if op == "X":
        return f"<true>(({args[0]}) & <true>true)"
    if op == "WX":
        return f"[true](({args[0]}) | {END})"
    if op == "F":
        return f"<true*>(({args[0]}) & <true>true)"
    if op == "G":
        return f"[true*](({args[0]}) | {END})"
    if op == "U":
        return f"<(({args[0]})?;true)*>(({args[1]}) & <true>true)"
    if op == "R":
        return f"[((!({args[0]}))?;true)*](({args[1]}) | {END})"
    return f"(({args[0]}) {op} ({args[1]}))"


def test_translated_random_ltlf_formulas_equal_the_reference():
    rng = random.Random(2013)
    trees = [gen.random_formula(rng, "abc"[: rng.randint(1, 3)], rng.randint(1, 6)) for _ in range(150)]
    texts = [to_ldlf(tree, rng) for tree in trees]
    with ThreadPoolExecutor(2) as pool:
        refs = list(pool.map(lambda t: reference_dfa(gen.to_ltlf2dfa(t), ("a", "b", "c")), trees))
    failures = [
        (text, tree, p)
        for text, tree, ref in zip(texts, trees, refs, strict=True)
        if (p := _problem(text, ref))
    ]
    assert not failures, "\n".join(f"{t} (from {gen.to_ours(tree)}): {p}" for t, tree, p in failures[:5])


# Regular properties beyond LTLf, against DFAs written out by hand (bit 0 of a valuation: a, ...)
EVEN_LENGTH = ReferenceDFA(atoms=(), initial=0, accepting=frozenset({0}), transitions=((1,), (0,)))
A_AT_EVEN_POSITIONS = ReferenceDFA(  # states: next position even, next odd, violated
    atoms=("a",), initial=0, accepting=frozenset({0, 1}), transitions=((2, 1), (0, 0), (2, 2))
)


def _ab_star_c() -> ReferenceDFA:
    """Traces that start with (a b)* c: waiting for a or c, waiting for b, accepted, rejected."""
    rows = []
    for state in range(4):
        row = []
        for v in range(8):
            a, b, c = v & 1, v & 2, v & 4
            if state == 0:
                row.append(2 if c else 1 if a else 3)
            elif state == 1:
                row.append(0 if b else 3)
            else:
                row.append(state)
        rows.append(tuple(row))
    return ReferenceDFA(atoms=("a", "b", "c"), initial=0, accepting=frozenset({2}), transitions=tuple(rows))


@pytest.mark.parametrize(
    ("ldlf", "expected"),
    [
        (f"<(true;true)*>{END}", EVEN_LENGTH),
        (f"[(true;true)*](a | {END})", A_AT_EVEN_POSITIONS),
        ("<(a;b)*;c>true", _ab_star_c()),
    ],
    ids=["even length", "a at even positions", "(a;b)*;c"],
)
def test_ldlf_beyond_ltlf_equals_hand_written_dfa(ldlf, expected):
    problem = _problem(ldlf, expected)
    assert problem is None, f"{ldlf}: {problem}"
