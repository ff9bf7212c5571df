"""The independent reference for the logic core: MONA on ltlf2dfa's encoding of an LTLf formula.

ltlf2dfa (PyPI) supplies the parser and the translation of LTLf into a MONA program (WS1S with a
position set ``$``); Debian's ``mona`` builds the automaton. ``ltlf2dfa.to_dfa()`` itself is not used:
it writes into its own package folder (unsafe in parallel) and hard-codes a 30 s timeout. Here every
call gets its own temporary directory, its own timeout, and MONA's DFA is parsed into a complete,
dense transition table over an explicit atom order (bit ``i`` of a valuation is set iff ``atoms[i]``).

MONA's automaton starts in a dummy state 0 whose only transition (on every letter) goes to the state
that stands for the empty trace; :class:`ReferenceDFA` drops that dummy, so its ``initial`` state is
the empty trace and a trace ``s1 … sn`` is read letter by letter from there.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

MONA = shutil.which("mona")
MONA_FLAGS = ("-q", "-u", "-w")  # quiet, unrestricted (conventional) automaton, print the whole DFA

_FREE_VARS = re.compile(r"^DFA for formula with free variables:(.*)$", re.MULTILINE)
_INITIAL = re.compile(r"^Initial state:\s*(\d+)\s*$", re.MULTILINE)
_ACCEPTING = re.compile(r"^Accepting states:(.*)$", re.MULTILINE)
_NUM_STATES = re.compile(r"^Automaton has (\d+) states?", re.MULTILINE)
_TRANSITION = re.compile(r"^State (\d+): ([01X]*) -> state (\d+)\s*$", re.MULTILINE)


class MonaError(RuntimeError):
    """MONA failed, timed out, or printed something that is not a DFA."""


class MonaTimeout(MonaError):
    """MONA ran past its time limit (its process was killed)."""


@dataclass(frozen=True)
class ReferenceDFA:
    """A complete DFA over ``atoms``; ``initial`` stands for the empty trace."""

    atoms: tuple[str, ...]
    initial: int
    accepting: frozenset[int]
    transitions: tuple[tuple[int, ...], ...]

    @property
    def num_states(self) -> int:
        return len(self.transitions)

    def accepts(self, trace: Sequence[set[str] | frozenset[str]]) -> bool:
        """Whether the DFA accepts ``trace`` (a sequence of sets of true atoms)."""
        state = self.initial
        for letter in trace:
            state = self.transitions[state][valuation_of(letter, self.atoms)]
        return state in self.accepting


def valuation_of(letter: set[str] | frozenset[str], atoms: Sequence[str]) -> int:
    """The valuation index of a set of true atoms (bit ``i`` set iff ``atoms[i]`` is true)."""
    return sum(1 << i for i, atom in enumerate(atoms) if atom in letter)


def letter_of(valuation: int, atoms: Sequence[str]) -> frozenset[str]:
    """The set of true atoms of a valuation index."""
    return frozenset(atom for i, atom in enumerate(atoms) if valuation >> i & 1)


_parser_lock = threading.Lock()
_parser = None


def _ltlf2dfa_parse(text: str):
    global _parser
    with _parser_lock:  # lark's parser objects are not documented as thread safe
        if _parser is None:
            from ltlf2dfa.parser.ltlf import LTLfParser

            _parser = LTLfParser()
        return _parser(text)


def mona_program(ltlf2dfa_text: str) -> str:
    """The MONA program ltlf2dfa writes for an LTLf formula in ltlf2dfa's syntax."""
    from ltlf2dfa.base import MonaProgram

    return MonaProgram(_ltlf2dfa_parse(ltlf2dfa_text)).mona_program()


def ltlf2dfa_atoms(ltlf2dfa_text: str) -> tuple[str, ...]:
    """The atoms of a formula as ltlf2dfa reads it, sorted."""
    return tuple(sorted(set(_ltlf2dfa_parse(ltlf2dfa_text).find_labels())))


def run_mona(program: str, timeout: float = 60.0) -> tuple[str, float]:
    """Run ``mona -q -u -w`` on a program in a private temporary directory.

    Returns MONA's standard output and the wall time of the process (start-up included).
    """
    if MONA is None:
        raise MonaError("the `mona` binary is not installed (Debian: apt-get install mona)")
    with tempfile.TemporaryDirectory(prefix="rbp-mona-") as tmp:
        path = Path(tmp) / "formula.mona"
        path.write_text(program, encoding="utf-8")
        start = time.perf_counter()
        try:
            done = subprocess.run(
                [MONA, *MONA_FLAGS, str(path)], capture_output=True, text=True, timeout=timeout, check=False
            )
        except subprocess.TimeoutExpired as exc:
            raise MonaTimeout(f"mona ran past {timeout:g} s") from exc
        seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise MonaError(f"mona exited with {done.returncode}: {done.stderr.strip() or done.stdout.strip()}")
    return done.stdout, seconds


def parse_mona_dfa(output: str, atoms: Sequence[str]) -> ReferenceDFA:
    """Turn the text of ``mona -u -w`` into a complete dense DFA over ``atoms`` (a superset of its atoms).

    MONA names each free variable after an atom in upper case; a guard has one character per free
    variable, ``0``, ``1`` or ``X`` (either). Atoms MONA does not mention do not matter.
    """
    found = _FREE_VARS.search(output)
    initial = _INITIAL.search(output)
    accepting = _ACCEPTING.search(output)
    num_states = _NUM_STATES.search(output)
    if not (found and initial and accepting and num_states):
        raise MonaError(f"not a MONA DFA:\n{output[:2000]}")
    atoms = tuple(atoms)
    index = {atom.upper(): i for i, atom in enumerate(atoms)}
    free = found.group(1).split()
    unknown = [name for name in free if name not in index]
    if unknown:
        raise MonaError(f"MONA's free variables {unknown} are not among the atoms {atoms}")
    bits = [index[name] for name in free]
    size = int(num_states.group(1))
    table: list[list[int | None]] = [[None] * (1 << len(atoms)) for _ in range(size)]
    for match in _TRANSITION.finditer(output):
        source, guard, target = int(match.group(1)), match.group(2), int(match.group(3))
        if len(guard) != len(bits):
            raise MonaError(f"guard {guard!r} does not have one character per free variable {free}")
        for valuation in _matching_valuations(guard, bits, len(atoms)):
            table[source][valuation] = target
    if any(target is None for row in table for target in row):
        raise MonaError("MONA's DFA is not complete over the atoms")
    mona_initial = int(initial.group(1))
    first = set(table[mona_initial])
    if len(first) != 1:
        raise MonaError(f"MONA's initial state {mona_initial} does not go to one state on every letter")
    return _renumber_from(atoms, first.pop(), {int(s) for s in accepting.group(1).split()}, table)


def _matching_valuations(guard: str, bits: Sequence[int], width: int) -> list[int]:
    fixed = sum(1 << bit for bit, char in zip(bits, guard, strict=True) if char == "1")
    mentioned = set(bits)
    free_bits = [bit for bit, char in zip(bits, guard, strict=True) if char == "X"]
    free_bits += [bit for bit in range(width) if bit not in mentioned]
    valuations = [fixed]
    for bit in free_bits:
        valuations += [v | 1 << bit for v in valuations]
    return valuations


def _renumber_from(atoms, initial, accepting, table) -> ReferenceDFA:
    """Keep the states reachable from ``initial`` (so MONA's dummy goes), numbered breadth first."""
    order = {initial: 0}
    queue = [initial]
    for state in queue:
        for target in table[state]:
            if target not in order:
                order[target] = len(order)
                queue.append(target)
    rows = [()] * len(order)
    for state, new in order.items():
        rows[new] = tuple(order[t] for t in table[state])
    return ReferenceDFA(
        atoms=atoms,
        initial=0,
        accepting=frozenset(order[s] for s in accepting if s in order),
        transitions=tuple(rows),
    )


def reference_dfa(
    ltlf2dfa_text: str, atoms: Sequence[str] | None = None, timeout: float = 60.0
) -> ReferenceDFA:
    """MONA's DFA for an LTLf formula written in ltlf2dfa's syntax, over ``atoms`` (default: its own)."""
    if atoms is None:
        atoms = ltlf2dfa_atoms(ltlf2dfa_text)
    output, _ = run_mona(mona_program(ltlf2dfa_text), timeout=timeout)
    return parse_mona_dfa(output, atoms)
