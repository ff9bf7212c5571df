"""Composable referent descriptors (LIMP's CRDs) inside atoms: ``at[key::isleftof(red_door)]``.

A *descriptor* is a word naming things of the domain (``key``, ``red_door``, ``agent``) followed by
comparators ``::c(d, ...)`` whose arguments are descriptors again: ``box::isbetween(ball, ball)``,
``key::isleftof(door::isnextto(box))``. Two kinds of atom carry them:

- a **skill atom** ``NAME[d, ...]`` applies a predicate of the domain to descriptors
  (``picked_up[key::isleftof(red_door)]``, ``put_next_to[key, box::isbetween(ball, ball)]``);
- a **spatial atom** is a descriptor with at least one comparator, standing alone: it holds while its
  subject stands where the comparators say (``agent::isbetween(door, door)``: "the agent is between two
  doors").

The atom's name is its canonical text — no spaces, ``,`` between arguments — so the DFA, the fluents, trace
files and MLflow all see one string; ``str(parse(text))`` prints it and parses back to the same atom. The
syntax is the logic's; what the words and comparators mean is the domain's (see ``docs/logic.md`` and, for
BabyAI, ``docs/fluents.md``).

>>> atom = read("put_next_to[key, box::isbetween(ball, ball)]")
>>> atom.skill, [str(d) for d in atom.args]
('put_next_to', ['key', 'box::isbetween(ball,ball)'])
>>> str(atom)
'put_next_to[key,box::isbetween(ball,ball)]'
>>> read("at_red_ball") is None
True
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

# LIMP's eight spatial comparators with the number of referents each takes after its subject
COMPARATORS: dict[str, int] = {
    "isbetween": 2,
    "isabove": 1,
    "isbelow": 1,
    "isleftof": 1,
    "isrightof": 1,
    "isnextto": 1,
    "isinfrontof": 1,
    "isbehind": 1,
}


@dataclass(frozen=True)
class Constraint:
    """One comparator applied to its referents: ``::isleftof(red_door)``."""

    comparator: str
    args: tuple[Descriptor, ...]

    def __str__(self) -> str:
        return f"::{self.comparator}({','.join(map(str, self.args))})"


@dataclass(frozen=True)
class Descriptor:
    """A word of the domain narrowed by comparators: ``key::isleftof(red_door)``."""

    head: str
    constraints: tuple[Constraint, ...] = ()

    def __str__(self) -> str:
        return self.head + "".join(map(str, self.constraints))

    @property
    def words(self) -> frozenset[str]:
        """Every head word in the descriptor, its referents' included."""
        found = {self.head}
        for c in self.constraints:
            for arg in c.args:
                found |= arg.words
        return frozenset(found)


@dataclass(frozen=True)
class DescriptorAtom:
    """A skill applied to descriptors (``skill`` set), or a spatial atom (``skill`` None, one argument)."""

    skill: str | None
    args: tuple[Descriptor, ...]

    def __str__(self) -> str:
        if self.skill is None:
            return str(self.args[0])
        return f"{self.skill}[{','.join(map(str, self.args))}]"


def split_atoms(text: str) -> list[str]:
    """A comma-separated list of atoms, split only at commas outside brackets and parentheses, so that
    descriptor atoms keep theirs: ``"a, put_next_to[key,box]"`` -> ``["a", "put_next_to[key,box]"]``."""
    out, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch in "[(":
            depth += 1
        elif ch in "])":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append(text[start:i])
            start = i + 1
    out.append(text[start:])
    return [a.strip() for a in out if a.strip()]


def might_be_descriptor_atom(name: str) -> bool:
    """Whether ``name`` has the brackets or ``::`` of a descriptor atom (a cheap test before :func:`read`)."""
    return "[" in name or "::" in name


@functools.cache
def read(name: str) -> DescriptorAtom | None:
    """The descriptor atom ``name`` spells (spaces allowed), or None for a plain atom name.

    Raises :class:`~rbplatform.logic.FormulaSyntaxError` when ``name`` looks like a descriptor atom but
    is malformed (an unknown comparator, a wrong number of referents, an unclosed bracket).
    """
    if not might_be_descriptor_atom(name):
        return None
    from .parser import parse_descriptor_atom

    return parse_descriptor_atom(name)


def is_canonical(name: str) -> bool:
    """Whether ``name`` is a descriptor atom written exactly as the printer writes it."""
    from .parser import FormulaSyntaxError

    try:
        atom = read(name)
    except FormulaSyntaxError:
        return False
    return atom is not None and str(atom) == name
