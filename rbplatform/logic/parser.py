"""Text to :class:`~rbplatform.logic.syntax.Formula`: the lark grammar ``ltlf.lark`` and its transformer.

Errors are :class:`FormulaSyntaxError`: the column, the line with a caret under the offending text, and what
the parser expected there — never a lark traceback. Formulas nest at most :data:`MAX_DEPTH` operators deep:
the transformer, the printer and the compiler recurse on the tree.
"""

from __future__ import annotations

import functools
from pathlib import Path

import lark
from lark import Lark, Transformer, v_args

from rbplatform.errors import RbpError

from . import syntax as s
from .descriptors import COMPARATORS, Constraint, Descriptor, DescriptorAtom

_TOKEN_NAMES = {
    "NAME": "an atom",
    "LPAR": "'('",
    "RPAR": "')'",
    "NOT": "'!'",
    "LESSTHAN": "'<'",
    "MORETHAN": "'>'",
    "LSQB": "'['",
    "RSQB": "']'",
    "AMPERSAND": "'&'",
    "VBAR": "'|'",
    "PLUS": "'+'",
    "SEMICOLON": "';'",
    "STAR": "'*'",
    "QMARK": "'?'",
    "COMMA": "','",
    "$END": "the end of the formula",
}


class FormulaSyntaxError(RbpError):
    """A formula that does not parse; ``column`` is 1-based, ``str()`` shows the text with a caret."""

    def __init__(self, text: str, column: int, problem: str, width: int = 1):
        self.text, self.column, self.problem = text, column, problem
        caret = " " * (column - 1) + "^" * max(1, width)
        super().__init__(f"{problem} at column {column}\n  {text}\n  {caret}")


class FormulaTooDeepError(FormulaSyntaxError):
    """A formula nested more than :data:`MAX_DEPTH` operators deep."""


@functools.cache
def _parser() -> Lark:
    import gc

    grammar = (Path(__file__).with_name("ltlf.lark")).read_text()
    was_enabled = gc.isenabled()
    gc.disable()  # loading the tables allocates many small objects; full collections would dominate
    try:
        return Lark(
            grammar,
            parser="lalr",
            start=["start", "atom_text"],
            propagate_positions=True,
            maybe_placeholders=False,
            cache=True,
        )
    finally:
        if was_enabled:
            gc.enable()


def _describe(token_type: str, parser: Lark) -> str:
    if token_type in _TOKEN_NAMES:
        return _TOKEN_NAMES[token_type]
    try:
        pattern = parser.get_terminal(token_type).pattern
    except KeyError:
        return token_type
    return f"'{pattern.value}'" if pattern.type == "str" else token_type.lower()


_REGEX_ONLY = frozenset({"PLUS", "SEMICOLON", "STAR", "QMARK"})

# operators on one path from the root; F(a1 & F(a2 & ... F a64)) is 127 deep. Python's recursion limit (1000
# frames) must leave room for the transformer (2 frames a level), the printer and the caller's own frames
MAX_DEPTH = 128


def _expected(names: set[str], parser: Lark) -> str:
    # the regular-expression operators are legal almost everywhere; naming them only confuses
    names = {n for n in names if n not in _REGEX_ONLY} or set(names)
    described = sorted({_describe(n, parser) for n in names})
    if len(described) > 8:  # an operand is expected: say so instead of listing every prefix operator
        if "an atom" in described:
            return "a formula (an atom, true, false, last, '(', '!', X, WX, F, G, '<' or '[')"
        return "an operator or the end of the formula"
    return (
        " or ".join(described) if len(described) <= 2 else ", ".join(described[:-1]) + " or " + described[-1]
    )


def _flat(text: str) -> str:
    return " ".join(text.split("\n"))


def parse(text: str) -> s.Formula:
    """Parse an LTLf/LDLf formula; raise :class:`FormulaSyntaxError` on malformed input."""
    if not isinstance(text, str):
        raise TypeError(f"parse() takes a string, not {type(text).__name__}")
    flat = _flat(text)
    if not flat.strip():
        raise FormulaSyntaxError(flat, 1, "empty formula; expected a formula")
    tree = _lark_parse(flat, "start")
    if len(flat) > MAX_DEPTH:  # every level takes at least one character
        _check_depth(tree, flat)
    result = _as_formula(_transform(tree, flat))
    if isinstance(result, _Re):
        raise FormulaSyntaxError(
            flat, result.column, f"a regular expression ({result.what}) outside <...> or [...]", result.width
        )
    return result


def parse_descriptor_atom(text: str) -> DescriptorAtom:
    """One skill or spatial atom (``at[key::isleftof(red_door)]``), :mod:`rbplatform.logic.descriptors`."""
    flat = _flat(text)
    return _transform(_lark_parse(flat, "atom_text"), flat)


def _transform(tree: lark.Tree, flat: str):
    try:
        return _ToAst(flat).transform(tree)
    except lark.exceptions.VisitError as exc:
        if isinstance(exc.orig_exc, FormulaSyntaxError):
            raise exc.orig_exc from None
        raise


def _lark_parse(flat: str, start: str) -> lark.Tree:
    parser = _parser()
    try:
        return parser.parse(flat, start=start)
    except lark.exceptions.UnexpectedCharacters as exc:
        raise FormulaSyntaxError(
            flat,
            exc.column,
            f"unexpected character {flat[exc.pos_in_stream]!r}; expected {_expected(exc.allowed, parser)}",
        ) from None
    except lark.exceptions.UnexpectedToken as exc:
        tok = exc.token
        if tok.type == "$END":
            col = len(flat.rstrip()) + 1
            raise FormulaSyntaxError(
                flat, col, f"unexpected end of formula; expected {_expected(exc.expected, parser)}"
            ) from None
        raise FormulaSyntaxError(
            flat,
            tok.column,
            f"unexpected {str(tok)!r}; expected {_expected(exc.expected, parser)}",
            width=len(str(tok)),
        ) from None
    except lark.exceptions.UnexpectedEOF as exc:
        col = len(flat.rstrip()) + 1
        raise FormulaSyntaxError(
            flat, col, f"unexpected end of formula; expected {_expected(set(exc.expected), parser)}"
        ) from None


def _check_depth(tree: lark.Tree, text: str) -> None:
    """Raise :class:`FormulaTooDeepError` where the tree gets deeper than :data:`MAX_DEPTH` (no recursion)."""
    stack = [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH and node.data != "name":
            raise FormulaTooDeepError(
                text, _col(node.meta), f"formula nested too deeply: more than {MAX_DEPTH} levels of operators"
            )
        stack.extend((child, depth + 1) for child in reversed(node.children) if isinstance(child, lark.Tree))


def _as_formula(x):
    """A descriptor atom where a formula is expected becomes the atom of its canonical name."""
    return s.Formula(s.ATOM, (), str(x)) if isinstance(x, DescriptorAtom) else x


class _Re:
    """A regular expression while parsing, with where it starts (for errors)."""

    __slots__ = ("column", "regex", "what", "width")

    def __init__(self, regex: s.Regex, column: int, width: int, what: str):
        self.regex, self.column, self.width, self.what = regex, column, width, what


def _col(meta) -> int:
    return getattr(meta, "column", 1)


def _width(meta) -> int:
    start, end = getattr(meta, "start_pos", 0), getattr(meta, "end_pos", 1)
    return max(1, end - start)


@v_args(meta=True)
class _ToAst(Transformer):
    """One method per grammar rule; builds interned formulas and regular expressions."""

    def __init__(self, text: str):
        super().__init__()
        self.text = text

    # -- helpers
    def _formula(self, meta, x) -> s.Formula:
        x = _as_formula(x)
        if isinstance(x, _Re):
            raise FormulaSyntaxError(
                self.text, x.column, f"a regular expression ({x.what}) where a formula is expected", x.width
            )
        return x

    def _regex(self, meta, x) -> s.Regex:
        x = _as_formula(x)
        if isinstance(x, _Re):
            return x.regex
        if not x.is_propositional:
            raise FormulaSyntaxError(
                self.text,
                _col(meta) + 1,
                f"a step of a regular expression must be propositional, not {x}; write ({x})? for a test",
            )
        return s.prop(x)

    def _re(self, meta, regex: s.Regex, what: str) -> _Re:
        return _Re(regex, _col(meta), _width(meta), what)

    # -- primaries
    def name(self, meta, children):
        word = str(children[0])
        if word == "true":
            return s.true
        if word == "false":
            return s.false
        if word == "last":
            return s.last
        if word == "end":
            raise FormulaSyntaxError(
                self.text, _col(meta), "'end' is not supported; use 'last' for the final position", 3
            )
        return s.atom(word)

    # -- composable referent descriptors (descriptors.py); the atom's name is its canonical text
    def _head(self, token) -> str:
        word = str(token)
        if word in s.KEYWORDS:
            raise FormulaSyntaxError(
                self.text, token.column, f"{word!r} is a keyword, not a referent", len(word)
            )
        return word

    def descriptor(self, meta, children):
        return Descriptor(self._head(children[0]), tuple(children[1:]))

    def constraint(self, meta, children):
        token, args = children[0], tuple(children[1:])
        name = str(token)
        arity = COMPARATORS.get(name)
        if arity is None:
            known = ", ".join(COMPARATORS)
            raise FormulaSyntaxError(
                self.text,
                token.column,
                f"unknown comparator {name!r}; the comparators are {known}",
                len(name),
            )
        if len(args) != arity:
            referents = "referent" if arity == 1 else "referents"
            raise FormulaSyntaxError(
                self.text,
                token.column,
                f"{name} takes {arity} {referents} after its subject, not {len(args)}",
                len(name),
            )
        return Constraint(name, args)

    def skill_atom(self, meta, children):
        return DescriptorAtom(self._head(children[0]), tuple(children[1:]))

    def spatial_atom(self, meta, children):
        head, constraints = children[0], tuple(children[1:])
        return DescriptorAtom(None, (Descriptor(self._head(head), constraints),))

    def atom_text(self, meta, children):
        return children[0]

    # -- boolean and temporal operators
    def _binary(op):
        def build(self, meta, children):
            a, b = (self._formula(meta, c) for c in children)
            return s.Formula(op, (a, b))

        return build

    equiv = _binary(s.EQUIV)
    implies = _binary(s.IMPLIES)
    or_ = _binary(s.OR)
    and_ = _binary(s.AND)
    until = _binary(s.UNTIL)
    release = _binary(s.RELEASE)

    def _unary(op):
        def build(self, meta, children):
            return s.Formula(op, (self._formula(meta, children[-1]),))

        return build

    not_ = _unary(s.NOT)
    next = _unary(s.NEXT)
    weak_next = _unary(s.WEAK_NEXT)
    eventually = _unary(s.EVENTUALLY)
    always = _unary(s.ALWAYS)
    del _binary, _unary

    def diamond(self, meta, children):
        rho, body = children
        return s.diamond(self._regex(meta, rho), self._formula(meta, body))

    def box(self, meta, children):
        rho, body = children
        return s.box(self._regex(meta, rho), self._formula(meta, body))

    # -- regular expressions
    def choice(self, meta, children):
        a, b = (self._regex(meta, c) for c in children)
        return self._re(meta, s.choice(a, b), "'+'")

    def seq(self, meta, children):
        a, b = (self._regex(meta, c) for c in children)
        return self._re(meta, s.seq(a, b), "';'")

    def star(self, meta, children):
        return self._re(meta, s.star(self._regex(meta, children[0])), "'*'")

    def test(self, meta, children):
        (x,) = children
        if isinstance(x, _Re):
            raise FormulaSyntaxError(
                self.text,
                x.column,
                f"a test '?' applies to a formula, not to a regular expression ({x.what})",
                x.width,
            )
        return self._re(meta, s.test(_as_formula(x)), "'?'")
