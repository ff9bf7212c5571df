"""Active learning: Angluin's L* (aalpy) asking an oracle that stands in for the teacher.

The oracle is a DFA over the atoms (``rbp learn-bolt --oracle`` compiles a formula or reads a DFA file):
the expert's goal, as a person or simulator would answer it. A *membership query* asks whether a trace is
accepted: the oracle's answer on a trace the domain allows, and *rejected* on one it does not (it cannot
happen). An *equivalence query* asks whether the hypothesis is right: the shortest trace within the domain
on which it and the oracle disagree (:func:`rbplatform.logic.distinguishing_trace`), or none. So L*
returns the minimal DFA of the oracle's language within the domain; the traces of the sample are only
checked against the oracle.
"""

from __future__ import annotations

from typing import Any

from aalpy.base import SUL, Oracle

from rbp_learn.complete import complete_dfa
from rbplatform.errors import RbpError
from rbplatform.learning import Sample, decode, encode
from rbplatform.logic import DFA, distinguishing_trace


class _Teacher(SUL):
    """Membership queries: the oracle DFA within the domain, stepped letter by letter."""

    def __init__(self, oracle: DFA, domain: DFA | None):
        super().__init__()
        self.oracle, self.domain = oracle, domain
        self.pre()

    def pre(self) -> None:
        self.q = self.oracle.initial
        self.d = self.domain.initial if self.domain is not None else None

    def post(self) -> None:
        pass

    def step(self, letter: Any) -> bool:
        if letter is not None:
            self.q = self.oracle.next_state(self.q, int(letter))
            if self.domain is not None:
                self.d = self.domain.next_state(self.d, int(letter))
        in_domain = self.domain is None or self.d in self.domain.accepting
        return in_domain and self.q in self.oracle.accepting


class _Equivalence(Oracle):
    """Equivalence queries: the shortest trace within the domain telling the hypothesis from the oracle."""

    def __init__(
        self, alphabet: list[int], sul: SUL, oracle: DFA, domain: DFA | None, atoms: tuple[str, ...]
    ):
        super().__init__(alphabet, sul)
        self.oracle, self.domain, self.atoms = oracle, domain, atoms

    def find_cex(self, hypothesis: Any) -> tuple[int, ...] | None:
        self.num_queries += 1
        trace = distinguishing_trace(_from_aalpy(hypothesis, self.atoms), self.oracle, self.domain)
        return None if trace is None else encode(trace, self.atoms)


def _from_aalpy(model: Any, atoms: tuple[str, ...]) -> DFA:
    return complete_dfa(atoms, model.initial_state, lambda s: s.is_accepting, lambda s: s.transitions.items())


def domain_letters(atoms: tuple[str, ...], domain: DFA | None) -> list[int]:
    """The valuations some trace of the domain can read (all ``2**k`` without a domain)."""
    letters = range(1 << len(atoms))
    if domain is None:
        return list(letters)
    dead = set(domain.dead)
    live = [q for q in _reachable(domain) if q not in dead]
    return sorted({v for q in live for v in letters if domain.next_state(q, v) not in dead})


def _reachable(dfa: DFA) -> list[int]:
    seen, order = {dfa.initial}, [dfa.initial]
    for q in order:
        for t in dfa.successors(q):
            if t not in seen:
                seen.add(t)
                order.append(t)
    return order


class LStar:
    """L* with the oracle as teacher; ``stats`` holds the last run's query counts."""

    def __init__(self, oracle: DFA | None = None):
        if oracle is None:
            raise RbpError("lstar is an active learner: it needs an oracle (--oracle FORMULA or DFA file)")
        if not isinstance(oracle, DFA):
            raise RbpError(f"lstar: the oracle must be a DFA, not {type(oracle).__name__}")
        self.oracle = oracle
        self.stats: dict[str, int] = {}

    def learn(self, sample: Sample, atoms: tuple[str, ...], domain: DFA | None) -> DFA:
        from aalpy.learning_algs import run_Lstar

        oracle = self._over(atoms)
        for word, label in sample.labelled():
            if oracle.accepts(word) != label:
                verb = "rejects" if label else "accepts"
                raise RbpError(
                    f"lstar: the oracle {verb} the trace at {sample.where.get(word, '?')} "
                    f"({decode(word, atoms)}), which is labelled {'accepted' if label else 'rejected'}"
                )
        alphabet = domain_letters(atoms, domain)
        teacher = _Teacher(oracle, domain)
        equivalence = _Equivalence(alphabet, teacher, oracle, domain, atoms)
        model, info = run_Lstar(alphabet, teacher, equivalence, "dfa", print_level=0, return_data=True)
        self.stats = {
            "membership_queries": int(info["queries_learning"]),
            "equivalence_queries": int(info["learning_rounds"]),
        }
        return _from_aalpy(model, atoms)

    def _over(self, atoms: tuple[str, ...]) -> DFA:
        outside = sorted(set(self.oracle.atoms) - set(atoms))
        if outside:
            raise RbpError(
                f"lstar: the oracle mentions {outside}, which are not in the alphabet {list(atoms)}"
            )
        return self.oracle.with_atoms(atoms)


def lstar(oracle: DFA | None = None) -> LStar:
    """Angluin's L* (aalpy) with ``oracle`` (a DFA) answering membership and equivalence queries."""
    return LStar(oracle)
