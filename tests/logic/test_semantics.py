"""The direct finite-trace evaluator: each operator on hand-made traces, the empty-trace convention,
and the LDLf encodings of the LTLf operators (De Giacomo & Vardi 2013) on every short trace."""

from __future__ import annotations

import itertools

import pytest

from rbplatform.logic import evaluate, evaluate_prefixes, parse

A, B, N = {"a"}, {"b"}, set()
AB = {"a", "b"}


@pytest.mark.parametrize(
    ("formula", "trace", "expected"),
    [
        ("a", [A, N], True),
        ("a", [N, A], False),
        ("!a", [N], True),
        ("X a", [N, A], True),
        ("X a", [A], False),  # strong next: there must be a next position
        ("WX a", [A], True),  # weak next at the last position holds
        ("WX a", [N, N], False),
        ("WX false", [N], True),
        ("WX false", [N, N], False),
        ("X true", [N], False),
        ("last", [N], True),
        ("last", [N, N], False),
        ("X last", [N, N], True),
        ("X last", [N, N, N], False),
        ("F a", [N, N, A], True),
        ("F a", [N, N, N], False),
        ("G a", [A, AB, A], True),
        ("G a", [A, B, A], False),
        ("F(a & last)", [N, A], True),
        ("F(a & last)", [A, N], False),
        ("a U b", [A, A, B], True),
        ("a U b", [B], True),
        ("a U b", [A, A, A], False),  # strong until: b must come
        ("a U b", [A, N, B], False),
        ("a R b", [B, B, B], True),  # b may hold to the end
        ("a R b", [B, AB, N], True),
        ("a R b", [B, N], False),
        ("G(a -> X b)", [A, B, N], True),
        ("G(a -> X b)", [N, A], False),
        ("G(a -> WX b)", [N, A], True),
        ("G(a -> F b)", [A, N, B, A, AB], True),
        ("G(a -> F b)", [A, N, B, A], False),
        ("a <-> X b", [N, N], True),
        ("a -> b", [A], False),
        # LDLf
        ("<a>b", [A, B], True),
        ("<a>b", [A], False),  # after the step we are at the end, where b is false
        ("<a>!b", [A], True),  # ... and !b true
        ("<a>last", [A, N], True),
        ("[a]b", [N], True),
        ("[a]b", [A, N], False),
        ("<true*>b", [N, N, B], True),
        ("[true*](a | [true]false)", [A, A], True),  # G a, written in LDLf
        ("[true*](a | [true]false)", [A, N], False),
        ("<(a ; b)*>[true]false", [A, B, A, B], True),  # (a;b)* matches the whole trace: then the end
        ("<(a ; b)*>[true]false", [A, B, A], False),
        ("<(a ; b)* ; true>[true]false", [A, B, A, B, N], True),
        ("<(a ; b)* ; true>[true]false", [A, B, A, N], False),
        ("<(F b)? ; a>true", [A, B], True),
        ("<(F b)? ; a>true", [A, A], False),
        ("<(a? ; true)*>b", [A, A, B], True),  # a U b, with a star over a test
        ("<(a? ; true)*>b", [A, N, B], False),
        ("<a* ; (last)?>true", [A, A], True),
        ("<a*>[true]false", [A, A], True),
        ("<(a?)*>a", [A], True),  # a star of a test loops without progress
        ("[(a?)*]a", [N], False),
    ],
)
def test_each_operator(formula, trace, expected):
    assert evaluate(formula, trace) is expected


def test_letters_may_be_sets_lists_or_mappings():
    assert evaluate("a & X !b", [["a"], {"a": True, "b": False}])
    with pytest.raises(TypeError):
        evaluate("a", ["a"])


@pytest.mark.parametrize(
    ("formula", "expected"),
    [
        ("G a", True),
        ("WX a", True),
        ("!a", True),
        ("a R b", True),
        ("[a]b", True),
        ("true", True),
        ("a", False),
        ("F a", False),
        ("X a", False),
        ("last", False),
        ("a U b", False),
        ("<a>true", False),
        ("false", False),
        ("!last", True),
        ("<(true)?>!a", True),
    ],
)
def test_the_empty_trace_is_read_at_the_end_position(formula, expected):
    assert evaluate(formula, []) is expected


def test_evaluate_prefixes_is_evaluate_on_each_prefix():
    trace = [A, N, B, A]
    assert evaluate_prefixes("G(a -> F b)", trace) == [True, False, False, True, False]


# LTLf operators and their LDLf encodings (De Giacomo & Vardi 2013; ``end`` is ``[true]false``)
ENCODINGS = [
    ("X {p}", "<true>({p} & !([true]false))"),
    ("WX {p}", "[true]({p} | [true]false)"),
    ("F {p}", "<true*>({p} & !([true]false))"),
    ("G {p}", "[true*]({p} | [true]false)"),
    ("{p} U {q}", "<({p}? ; true)*>({q} & !([true]false))"),
    ("{p} R {q}", "!<((!({p}))? ; true)*>(!({q}) & !([true]false))"),
    ("last", "<true>[true]false"),
]
OPERANDS = [("a", "b"), ("X a", "!b"), ("a U b", "G b"), ("last", "F(a & X b)"), ("WX a", "a R b")]
LETTERS = [frozenset(x) for r in range(3) for x in itertools.combinations("ab", r)]
TRACES = [list(t) for n in range(1, 5) for t in itertools.product(LETTERS, repeat=n)]


@pytest.mark.parametrize("encoding", ENCODINGS, ids=lambda e: e[0])
@pytest.mark.parametrize("operands", OPERANDS, ids=str)
def test_ltlf_operators_agree_with_their_ldlf_encodings(encoding, operands):
    p, q = operands
    ltl, ldl = (parse(x.format(p=f"({p})", q=f"({q})")) for x in encoding)
    for trace in TRACES:
        assert evaluate(ltl, trace) == evaluate(ldl, trace), (str(ltl), str(ldl), trace)
