"""A minimal DFA consistent with the sample, by SAT (dfa-identify, with pysat's Glucose).

Exact: no DFA with fewer states fits every word (over the letters the sample shows, completed as
:mod:`rbp_learn.complete` says). The search grows the number of states from a clique lower bound, so its
cost grows quickly with the target's size and the sample's: ``max_states`` bounds it.
"""

from __future__ import annotations

import sys

from rbp_learn.complete import check_completion, complete_dfa
from rbplatform.errors import RbpError
from rbplatform.learning import Sample
from rbplatform.logic import DFA


class SatLearner:
    """dfa-identify's ``find_dfa`` on the sample; at most ``max_states`` states (before completion)."""

    def __init__(self, max_states: int = 16, completion: str = "self_loop"):
        if isinstance(max_states, bool) or not isinstance(max_states, int) or max_states < 1:
            raise RbpError(f"sat: max_states must be a whole number >= 1, not {max_states!r}")
        self.max_states, self.completion = max_states, check_completion(completion)

    def learn(self, sample: Sample, atoms: tuple[str, ...], domain: DFA | None) -> DFA:
        from dfa_identify import find_dfa

        # networkx's clique bound recurses once per node of the prefix tree: give it room
        nodes = sum(len(w) for w, _ in sample.labelled()) + 1
        limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(limit, 2 * nodes + 1000))
        try:
            found = find_dfa(
                accepting=list(sample.positive),
                rejecting=list(sample.negative),
                alphabet=frozenset(sample.letters),
                bounds=(None, self.max_states),
            )
        finally:
            sys.setrecursionlimit(limit)
        if found is None or len(found.states()) > self.max_states:  # the library may start above the bound
            raise RbpError(
                f"sat: no DFA of at most {self.max_states} states fits the traces (raise max_states)"
            )
        return complete_dfa(
            atoms,
            found.start,
            found._label,
            lambda s: ((a, found._transition(s, a)) for a in sorted(found.inputs)),
            self.completion,
        )


def sat(max_states: int = 16, completion: str = "self_loop") -> SatLearner:
    """The minimal consistent DFA by SAT (dfa-identify); ``max_states`` bounds the search."""
    return SatLearner(max_states, completion)
