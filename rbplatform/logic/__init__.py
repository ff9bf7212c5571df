"""LTLf/LDLf: parsing, finite-trace semantics, and compilation to minimal DFAs (see docs/logic.md).

>>> from rbplatform.logic import parse, compile_dfa, evaluate
>>> f = parse("G(a -> F b)")
>>> evaluate(f, [{"a"}, set(), {"b"}])
True
>>> dfa = compile_dfa(f)
>>> dfa.num_states, dfa.atoms, dfa.accepting
(2, ('a', 'b'), (0,))
"""

from .compiler import DEFAULT_MAX_STATES, AtomsError, TooManyStatesError, compile_dfa
from .dfa import DFA, MAX_DENSE_ENTRIES, DenseTableError, DFAFormatError, load_dfa, pack_valuations
from .equivalence import UndecidedError, distinguishing_trace, equivalent, shortest_difference
from .parser import FormulaSyntaxError, FormulaTooDeepError, parse
from .products import DFAStack, common_atoms, product, product_states, stack
from .semantics import evaluate, evaluate_prefixes
from .syntax import Formula, Regex, nnf, simplify

__all__ = [
    "DEFAULT_MAX_STATES",
    "DFA",
    "MAX_DENSE_ENTRIES",
    "AtomsError",
    "DFAFormatError",
    "DFAStack",
    "DenseTableError",
    "Formula",
    "FormulaSyntaxError",
    "FormulaTooDeepError",
    "Regex",
    "TooManyStatesError",
    "UndecidedError",
    "common_atoms",
    "compile_dfa",
    "distinguishing_trace",
    "equivalent",
    "evaluate",
    "evaluate_prefixes",
    "load_dfa",
    "nnf",
    "pack_valuations",
    "parse",
    "product",
    "product_states",
    "shortest_difference",
    "simplify",
    "stack",
]
