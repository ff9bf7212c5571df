"""Parser, printer, hash-consing, NNF and simplification of LTLf/LDLf formulas."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings

from rbplatform.errors import RbpError
from rbplatform.logic import FormulaSyntaxError, evaluate, nnf, parse, simplify
from rbplatform.logic import syntax as s

from .strategies import formulas as shared_formulas

pytestmark = pytest.mark.filterwarnings("ignore:Generating overly large repr")

a, b, c = s.atom("a"), s.atom("b"), s.atom("c")

# the tree each text must parse to: precedence and associativity (docs/logic.md)
TREES = {
    "a -> b -> c": s.Implies(a, s.Implies(b, c)),
    "a <-> b <-> c": s.Equiv(s.Equiv(a, b), c),
    "a & b & c": s.And(s.And(a, b), c),
    "a | b | c": s.Or(s.Or(a, b), c),
    "a | b & c": s.Or(a, s.And(b, c)),
    "a & b -> c | a": s.Implies(s.And(a, b), s.Or(c, a)),
    "a -> b <-> c": s.Equiv(s.Implies(a, b), c),
    "a U b U c": s.U(a, s.U(b, c)),
    "a U b R c": s.U(a, s.R(b, c)),
    "a & b U c": s.And(a, s.U(b, c)),
    "!a U X b": s.U(s.Not(a), s.X(b)),
    "F a & b": s.And(s.F(a), b),
    "G F a": s.G(s.F(a)),
    "GF a": s.G(s.F(a)),
    "WX !a": s.WX(s.Not(a)),
    "~a": s.Not(a),
    "X X last": s.X(s.X(s.last)),
    "true | false": s.Or(s.true, s.false),
    "<a>b": s.diamond(s.prop(a), b),
    "[a & b]c": s.box(s.prop(s.And(a, b)), c),
    "<a ; b*>c & a": s.And(s.diamond(s.seq(s.prop(a), s.star(s.prop(b))), c), a),
    "<a + b ; c>last": s.diamond(s.choice(s.prop(a), s.seq(s.prop(b), s.prop(c))), s.last),
    "<(a + b) ; c>last": s.diamond(s.seq(s.choice(s.prop(a), s.prop(b)), s.prop(c)), s.last),
    "<(F a)? ; true>b": s.diamond(s.seq(s.test(s.F(a)), s.prop(s.true)), b),
    "[(a ; b)*]c": s.box(s.star(s.seq(s.prop(a), s.prop(b))), c),
    "<a*>[b]c": s.diamond(s.star(s.prop(a)), s.box(s.prop(b), c)),
    "<a & b*>c": s.diamond(s.star(s.prop(s.And(a, b))), c),
}


@pytest.mark.parametrize("text", sorted(TREES))
def test_parse_gives_the_documented_tree(text):
    assert parse(text) is TREES[text]


@pytest.mark.parametrize("text", sorted(TREES))
def test_printer_output_reparses_to_the_same_tree(text):
    f = parse(text)
    assert parse(str(f)) is f


def test_printer_uses_the_fewest_parentheses():
    assert str(parse("((a & b)) | (c)")) == "a & b | c"
    assert str(parse("(a | b) & c")) == "(a | b) & c"
    assert str(parse("(a -> b) -> c")) == "(a -> b) -> c"
    assert str(parse("a -> (b -> c)")) == "a -> b -> c"
    assert str(parse("(a U b) U c")) == "(a U b) U c"
    assert str(parse("G (a -> F b)")) == "G(a -> F b)"
    assert str(parse("< (a;b) * > c")) == "<(a ; b)*>c"
    assert str(parse("<(X a)?>b")) == "<(X a)?>b"


def test_hash_consing_shares_equal_trees():
    f, g = parse("G(a -> F b)"), parse("G ( a->F   b )")
    assert f is g and hash(f) == hash(g)
    assert s.F(s.atom("x")) is s.F(s.atom("x"))
    with pytest.raises(AttributeError):
        f.op = "X"


def test_atoms_and_propositional():
    f = parse("G(at_red_ball -> F <picked_up_key ; true*>open_door)")
    assert f.atoms == frozenset({"at_red_ball", "picked_up_key", "open_door"})
    assert parse("a & !b | c").is_propositional
    assert not parse("a & X b").is_propositional
    assert not parse("last").is_propositional


def test_keywords_are_not_atoms_and_longer_names_are():
    assert parse("lastly & trueish").atoms == frozenset({"lastly", "trueish"})
    assert parse("last") is s.last
    with pytest.raises(ValueError):
        s.atom("true")


@pytest.mark.parametrize(
    ("text", "column", "fragment"),
    [
        ("G(a -> F b", 11, "expected ')'"),
        ("a &", 4, "unexpected end of formula; expected a formula"),
        ("a && b", 4, "unexpected '&'"),
        ("a b", 3, "unexpected 'b'; expected an operator or the end of the formula"),
        ("a $ b", 3, "unexpected character '$'"),
        ("end", 1, "'end' is not supported; use 'last'"),
        ("a ; b", 1, "a regular expression (';') outside <...> or [...]"),
        ("<X a>b", 2, "must be propositional, not X a; write (X a)? for a test"),
        ("<(a;b)?>c", 3, "a test '?' applies to a formula"),
        ("a*", 1, "outside <...> or [...]"),
        ("   ", 1, "empty formula"),
    ],
)
def test_syntax_errors_name_the_column_and_show_a_caret(text, column, fragment):
    with pytest.raises(FormulaSyntaxError) as info:
        parse(text)
    err = info.value
    assert isinstance(err, RbpError)
    assert err.column == column
    assert fragment in str(err)
    lines = str(err).split("\n")
    assert len(lines) == 3 and lines[1] == "  " + text
    assert lines[2].index("^") == column + 1  # under the column, after the two-space indent


# ------------------------------------------------------------------------------------ properties

ATOMS = ("a", "b")
LETTERS = [frozenset(x) for r in range(3) for x in itertools.combinations(ATOMS, r)]
TRACES = [list(t) for n in range(4) for t in itertools.product(LETTERS, repeat=n)]


def formulas(max_leaves: int = 8):
    return shared_formulas(ATOMS, max_leaves, regex_leaves=3)


@settings(max_examples=300, deadline=None)
@given(formulas())
def test_any_formula_prints_to_text_that_parses_back(f):
    assert parse(str(f)) is f


def _only_literal_negations(f: s.Formula) -> bool:
    for g in f.walk():
        if g.op == s.NOT and g.args[0].op not in (s.ATOM, s.LAST):
            return False
        if g.op in (s.IMPLIES, s.EQUIV):
            return False
    return True


@settings(max_examples=150, deadline=None)
@given(formulas())
def test_nnf_is_equivalent_on_every_trace_and_negates_only_atoms(f):
    g = nnf(f)
    assert _only_literal_negations(g)
    assert all(evaluate(f, t) == evaluate(g, t) for t in TRACES)


@settings(max_examples=150, deadline=None)
@given(formulas())
def test_simplify_is_equivalent_on_every_trace(f):
    g = simplify(f)
    assert g.size <= f.size
    assert all(evaluate(f, t) == evaluate(g, t) for t in TRACES)


def test_simplify_examples():
    assert simplify(parse("a & true")) is a
    assert simplify(parse("!!a | false")) is a
    assert simplify(parse("F F a")) is parse("F a")
    assert simplify(parse("true U b")) is parse("F b")
    assert simplify(parse("G (a & false)")) is parse("G false")  # G false holds on the empty trace
    assert simplify(parse("F (a & false) | b U false")) is s.false
