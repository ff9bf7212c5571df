"""Fuzzing the logic core: any text gives a formula or a FormulaSyntaxError, any formula tree prints back to
itself and compiles (or stops with an RbpError) in bounded time."""

from __future__ import annotations

import random

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from rbplatform.errors import RbpError
from rbplatform.logic import DFA, Formula, FormulaSyntaxError, compile_dfa, evaluate, parse
from rbplatform.logic import syntax as s
from rbplatform.logic.parser import MAX_DEPTH, FormulaTooDeepError

from ..logic import formula_gen as gen
from ..logic.strategies import formulas
from .fuzzing import TOKENS, cpu_bounded, fuzz_settings

tokens = st.lists(st.sampled_from(TOKENS), max_size=40)
token_text = tokens.map(" ".join) | tokens.map("".join)
any_text = st.text(st.characters(exclude_categories=()), max_size=80)  # lone surrogates too


def _parse_cleanly(text: str) -> Formula | None:
    """``parse(text)``; a syntax error must say where, with a caret under the column it names."""
    try:
        formula = cpu_bounded(2.0, parse, text)
    except FormulaSyntaxError as exc:
        assert isinstance(exc, RbpError)
        flat = " ".join(text.split("\n"))
        assert 1 <= exc.column <= len(flat) + 1, (exc.column, text)
        message = str(exc).split("\n")
        assert message[0] == f"{exc.problem} at column {exc.column}"
        assert message[1] == f"  {flat}" and message[2].startswith("  " + " " * (exc.column - 1) + "^")
        return None
    assert isinstance(formula, Formula)
    assert cpu_bounded(2.0, parse, str(formula)) is formula, text
    return formula


@fuzz_settings(800)
@given(st.one_of(token_text, any_text))
@example("!" * 5000 + "a")  # was RecursionError in the transformer (regression: see below)
@example("(" * 3000 + "a" + ")" * 3000)
@example("a" * 100_000)
@example("<a?>b ; c")
@example("<(a)?*>b")
def test_any_text_parses_or_is_a_syntax_error(text):
    _parse_cleanly(text)


@fuzz_settings(250)
@given(formulas("abc", max_leaves=12))
def test_formula_trees_print_back_to_themselves_and_compile_within_bounds(f):
    assert parse(str(f)) is f
    try:
        dfa = cpu_bounded(10.0, compile_dfa, f, None, 2_000)
    except RbpError as exc:  # over max_states: an error that says so
        assert "max_states" in str(exc)
    else:
        assert isinstance(dfa, DFA) and dfa.num_states >= 1


@fuzz_settings(200)
@given(st.integers(0, 2**32 - 1), st.integers(1, 16))
def test_random_ltlf_texts_compile_within_bounds(seed, size):
    """The differential tests' generator (every operator, constants) as text, compiled with a state budget."""
    tree = gen.random_formula(random.Random(seed), "abcd", size)
    f = _parse_cleanly(gen.to_ours(tree))
    assert f is not None
    try:
        cpu_bounded(10.0, compile_dfa, f, None, 2_000)
    except RbpError as exc:
        assert "max_states" in str(exc)


UNARY = ("!", "X ", "WX ", "F ", "G ", "<a*>", "[b]", "<(c)?>")
BINARY = (" & ", " | ", " -> ", " <-> ", " U ", " R ")


@fuzz_settings(60)
@given(st.lists(st.tuples(st.booleans(), st.integers(0, 5)), min_size=120, max_size=200))
def test_deep_formulas_parse_or_are_refused_as_too_deep(steps):
    """Nesting around MAX_DEPTH operators: within it a formula that prints back, beyond it a clean error."""
    text, depth = "a", 0
    for binary, k in steps:
        text = f"b{BINARY[k]}({text})" if binary else f"{UNARY[k]}({text})"
        depth += 1
    try:
        f = parse(text)
    except FormulaTooDeepError as exc:
        assert depth >= MAX_DEPTH and "nested too deeply" in exc.problem  # `<a*>` adds a level (the star)
    else:
        assert depth <= MAX_DEPTH  # parentheses add none
        assert parse(str(f)) is f


# --- regressions: nesting deeper than Python's recursion limit raised RecursionError (or a lark VisitError
# wrapping it) from the transformer instead of a syntax error


@pytest.mark.parametrize(
    "text",
    [
        "!" * 5000 + "a",
        "X " * 2000 + "a",
        " & ".join(["a"] * 2000),  # left-associative: as deep as it is long
        " -> ".join(["a"] * 2000),
        " U ".join(["a"] * 2000),
        "<" * 1000 + "a" + ">a" * 1000,
        "<a" + "*" * 2000 + ">b",
    ],
    ids=["not", "next", "and", "implies", "until", "diamonds", "stars"],
)
def test_nesting_beyond_the_limit_is_a_syntax_error(text):
    with pytest.raises(FormulaTooDeepError) as info:
        parse(text)
    assert info.value.problem == f"formula nested too deeply: more than {MAX_DEPTH} levels of operators"
    assert isinstance(info.value, FormulaSyntaxError) and 1 <= info.value.column <= len(text)


def test_the_depth_limit_is_exact_and_leaves_room_for_the_printer_and_the_compiler():
    assert parse("!" * MAX_DEPTH + "a") is not None
    with pytest.raises(FormulaTooDeepError) as info:
        parse("!" * (MAX_DEPTH + 1) + "a")
    assert info.value.column == MAX_DEPTH + 1  # the caret is under the first operator too many
    nested = s.F(s.atom("a64"))  # F(a1 & F(a2 & ... F a64)): 127 operators deep
    for i in range(63, 0, -1):
        nested = s.F(s.And(s.atom(f"a{i}"), nested))
    assert _called_from_deep(200, parse, str(s.F(nested))) is s.F(nested)  # a caller 200 frames deep
    assert _called_from_deep(200, compile_dfa, str(nested)).num_states == 65


def _called_from_deep(frames: int, fn, *args):
    """``fn(*args)`` called ``frames`` Python frames deeper than here (a caller with a deep stack)."""
    return fn(*args) if frames == 0 else _called_from_deep(frames - 1, fn, *args)


def test_a_long_equivalence_chain_within_the_limit_compiles():
    """Regression: nnf() rewrote ``a <-> b`` into ``(a -> b) & (b -> a)`` and recursed on that, about seven
    frames a level, so a chain of 143 ``<->`` ended in RecursionError inside compile_dfa — and one of 128
    (within the parser's limit) as soon as the caller's stack was 200 frames deep."""
    atoms = [f"a{i}" for i in range(MAX_DEPTH + 1)]
    f = parse(" <-> ".join(atoms))
    dfa = _called_from_deep(200, compile_dfa, f)
    for trace in ([set(atoms[:3])], [set(atoms[:4])], [set(atoms[1::2]), set()]):
        assert dfa.accepts(trace) == evaluate(f, trace)
