"""Seeded LTLf formulas for the differential tests and the benchmark: random ones and growing families.

A formula is a small tuple tree, independent of both implementations under comparison:
``("ap", name)``, ``("true",)``, ``("false",)``, ``("last",)``, ``(op, f)`` for the unary operators
``! X WX F G``, and ``(op, f, g)`` for the binary operators ``& | -> <-> U R``. :func:`to_ours` prints it
in rbplatform's syntax, :func:`to_ltlf2dfa` in ltlf2dfa's. Both printers parenthesize every binary
operator, so neither implementation's precedence rules can change the meaning.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass

Tree = tuple

UNARY = ("!", "X", "WX", "F", "G")
BINARY = ("&", "|", "->", "<->", "U", "R")
CONSTANTS = ("true", "false", "last")


def ap(name: str) -> Tree:
    return ("ap", name)


def _print(tree: Tree) -> str:
    head = tree[0]
    if head == "ap":
        return tree[1]
    if head in CONSTANTS:
        return head
    if head in UNARY:
        inner = _print(tree[1])  # a binary operand prints its own parentheses
        return f"!{inner}" if head == "!" else f"{head} {inner}"
    if head in BINARY:
        return f"({_print(tree[1])} {head} {_print(tree[2])})"
    raise ValueError(f"not a formula tree: {tree!r}")


def to_ours(tree: Tree) -> str:
    """The formula in rbplatform's LTLf syntax."""
    return _print(tree)


def to_ltlf2dfa(tree: Tree) -> str:
    """The formula in ltlf2dfa's LTLf syntax (the same operators; binary ones parenthesized)."""
    return _print(tree)


def atoms_of(tree: Tree) -> frozenset[str]:
    if tree[0] == "ap":
        return frozenset((tree[1],))
    return frozenset().union(*(atoms_of(child) for child in tree[1:]))


def size_of(tree: Tree) -> int:
    """The number of operators in the tree."""
    if tree[0] == "ap" or tree[0] in CONSTANTS:
        return 0
    return 1 + sum(size_of(child) for child in tree[1:])


def random_formula(rng: random.Random, atoms: Sequence[str], size: int) -> Tree:
    """A random formula with exactly ``size`` operators, all operators and constants possible."""
    if size == 0:
        roll = rng.random()
        if roll < 0.06:
            return (rng.choice(CONSTANTS),)
        return ap(rng.choice(atoms))
    if size == 1 or rng.random() < 0.3:
        return (rng.choice(UNARY), random_formula(rng, atoms, size - 1))
    left = rng.randint(0, size - 1)
    return (rng.choice(BINARY), random_formula(rng, atoms, left), random_formula(rng, atoms, size - 1 - left))


def random_formulas(
    seed: int, count: int, max_atoms: int = 5, max_size: int = 8, min_size: int = 1
) -> list[Tree]:
    """``count`` random formulas from one seed: 1 to ``max_atoms`` atoms, ``min_size`` to ``max_size``
    operators (at least one fewer than atoms)."""
    rng = random.Random(seed)
    pool = "abcde"[:max_atoms] if max_atoms <= 5 else [f"p{i}" for i in range(max_atoms)]
    formulas = []
    for _ in range(count):
        atoms = pool[: rng.randint(1, max_atoms)]
        tree = random_formula(rng, atoms, rng.randint(max(min_size, len(atoms) - 1), max_size))
        formulas.append(_spread_atoms(tree, atoms, rng))
    return formulas


def _spread_atoms(tree: Tree, atoms: Sequence[str], rng: random.Random) -> Tree:
    """Relabel the atom leaves so that as many distinct atoms as there are leaves occur."""
    leaves = sum(1 for t in _walk(tree) if t[0] == "ap")
    labels = list(atoms[:leaves]) + [rng.choice(atoms) for _ in range(leaves - len(atoms))]
    rng.shuffle(labels)
    return _relabel(tree, iter(labels))


def _walk(tree: Tree):
    yield tree
    if tree[0] != "ap":
        for child in tree[1:]:
            yield from _walk(child)


def _relabel(tree: Tree, labels) -> Tree:
    if tree[0] == "ap":
        return ap(next(labels))
    return (tree[0], *(_relabel(child, labels) for child in tree[1:]))


# ---------------------------------------------------------------------------------------------------
# Families that grow with n (the benchmark's, and the differential test's for small n)


def _conj(parts: Sequence[Tree]) -> Tree:
    tree = parts[0]
    for part in parts[1:]:
        tree = ("&", tree, part)
    return tree


def nested_eventualities(n: int) -> Tree:
    """F(a1 & F(a2 & ... F an)): minimal DFA with n + 1 states."""
    tree = ("F", ap(f"a{n}"))
    for i in range(n - 1, 0, -1):
        tree = ("F", ("&", ap(f"a{i}"), tree))
    return tree


def eventuality_conjunction(n: int) -> Tree:
    """F a1 & ... & F an: 2**n states."""
    return _conj([("F", ap(f"a{i}")) for i in range(1, n + 1)])


def until_chain(n: int) -> Tree:
    """a1 U (a2 U (... U an)), right nested: n states."""
    tree = ap(f"a{n}")
    for i in range(n - 1, 0, -1):
        tree = ("U", ap(f"a{i}"), tree)
    return tree


def response_conjunction(n: int) -> Tree:
    """G(a1 -> F b1) & ... & G(an -> F bn) over distinct atom pairs: 2**n states."""
    return _conj([("G", ("->", ap(f"a{i}"), ("F", ap(f"b{i}")))) for i in range(1, n + 1)])


def bounded_response(n: int) -> Tree:
    """G(a -> X^n b): remembers the last n steps, about 2**n states."""
    tree = ap("b")
    for _ in range(n):
        tree = ("X", tree)
    return ("G", ("->", ap("a"), tree))


def _dwyer(kind: int, p: Tree, s: Tree) -> Tree:
    """Dwyer, Avrunin and Corbett's (ICSE 1999) specification patterns, global scope."""
    return [
        ("G", ("!", p)),  # absence
        ("F", p),  # existence
        ("G", p),  # universality
        ("G", ("->", p, ("F", s))),  # response: s responds to p
        ("|", ("U", ("!", p), s), ("G", ("!", p))),  # precedence: s precedes p
    ][kind % 5]


def dwyer_conjunction(n: int) -> Tree:
    """The conjunction of n Dwyer patterns (cycling through five kinds), pattern i over atoms pi, si."""
    return _conj([_dwyer(i, ap(f"p{i}"), ap(f"s{i}")) for i in range(1, n + 1)])


def random_of_size(n: int, count: int = 5) -> list[Tree]:
    """``count`` seeded random formulas with n operators over the five atoms a..e."""
    rng = random.Random(1000 + n)
    return [random_formula(rng, "abcde", n) for _ in range(count)]


@dataclass(frozen=True)
class Family:
    name: str
    build: Callable[[int], Tree]
    sizes: tuple[int, ...]  # the benchmark's n
    test_sizes: tuple[int, ...]  # the differential test's n (MONA must be quick on them)
    linear: bool  # minimal DFA linear in n


LINEAR_SIZES = (2, 4, 8, 12, 14, 16, 20, 32, 64)

FAMILIES: tuple[Family, ...] = (
    Family("nested eventualities", nested_eventualities, LINEAR_SIZES, (1, 2, 3, 4, 5), True),
    Family("eventuality conjunction", eventuality_conjunction, (2, 4, 6, 8, 10, 12), (1, 2, 3, 4, 5), False),
    Family("until chain", until_chain, LINEAR_SIZES, (1, 2, 3, 4, 5, 6), True),
    Family("response conjunction", response_conjunction, (1, 2, 3, 4, 5, 6, 7, 8), (1, 2, 3), False),
    Family("bounded response", bounded_response, (2, 4, 6, 8, 10, 12), (1, 2, 3, 4, 5, 6), False),
    Family("dwyer conjunction", dwyer_conjunction, (2, 4, 6, 8, 10, 12), (1, 2, 3, 4, 5), False),
)


def family(name: str) -> Family:
    return next(f for f in FAMILIES if f.name == name)
