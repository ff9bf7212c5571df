"""Passive learners from aalpy: RPNI and EDSM (evidence-driven state merging).

Both build the prefix tree of the sample and merge its states while the sample stays consistent: RPNI
in the canonical order (red-blue, shortest first), EDSM taking the merge with the most agreeing labels.
Both return DFAs consistent with every word; with a characteristic sample RPNI returns the target.
"""

from __future__ import annotations

from typing import Any

from rbp_learn.complete import check_completion, complete_dfa
from rbplatform.errors import RbpError
from rbplatform.learning import Sample
from rbplatform.logic import DFA


def _from_aalpy(model: Any, atoms: tuple[str, ...], completion: str) -> DFA:
    return complete_dfa(
        atoms,
        model.initial_state,
        lambda s: s.is_accepting,
        lambda s: s.transitions.items(),
        completion,
    )


class StateMerging:
    """An aalpy state-merging learner: ``rpni`` (``variant`` gsm or classic) or ``edsm``."""

    def __init__(self, algorithm: str, variant: str = "gsm", completion: str = "self_loop"):
        if algorithm == "rpni" and variant not in ("gsm", "classic"):
            raise RbpError(f"rpni's variant is gsm (generalized state merging) or classic, not {variant!r}")
        self.algorithm, self.variant, self.completion = algorithm, variant, check_completion(completion)

    def learn(self, sample: Sample, atoms: tuple[str, ...], domain: DFA | None) -> DFA:
        from aalpy.learning_algs import run_EDSM, run_RPNI

        data = [(word, label) for word, label in sample.labelled()]
        if self.algorithm == "rpni":
            model = run_RPNI(data, "dfa", algorithm=self.variant, print_info=False)
        else:
            model = run_EDSM(data, "dfa", print_info=False)
        if model is None:  # aalpy's answer to a word with two labels, which prepare() already refuses
            raise RbpError(f"{self.algorithm}: the sample is not deterministic")
        return _from_aalpy(model, atoms, self.completion)


def rpni(variant: str = "gsm", completion: str = "self_loop") -> StateMerging:
    """RPNI (aalpy): ``variant`` gsm (its generalized state merging, fast) or classic; ``completion`` of
    letters a state never read: self_loop or sink."""
    return StateMerging("rpni", variant, completion)


def edsm(completion: str = "self_loop") -> StateMerging:
    """EDSM, evidence-driven state merging (aalpy); ``completion``: self_loop or sink."""
    return StateMerging("edsm", completion=completion)
