"""The learners through the registry: exact languages from fixed samples, L* with an oracle, bad options."""

from __future__ import annotations

import itertools

import pytest

from rbp_learn.active import domain_letters
from rbplatform import plugins
from rbplatform.errors import RbpError
from rbplatform.learning import LabelledTrace, LearningError, learn, prepare
from rbplatform.logic import compile_dfa, equivalent, shortest_difference

TARGET = "F(a & X F b)"  # "a, and later b": 3 states


def _all_traces(formula: str, atoms: tuple[str, ...], length: int) -> list[LabelledTrace]:
    """Every trace up to ``length`` steps over ``atoms``, labelled by ``formula``: a characteristic sample."""
    dfa = compile_dfa(formula, atoms=list(atoms))
    letters = [frozenset(a for i, a in enumerate(atoms) if v >> i & 1) for v in range(1 << len(atoms))]
    return [
        LabelledTrace(steps, dfa.accepts(steps), f"all:{n}")
        for n, steps in enumerate(
            tuple(w) for k in range(length + 1) for w in itertools.product(letters, repeat=k)
        )
    ]


def test_the_learners_are_registered() -> None:
    assert {"rpni", "edsm", "sat", "lstar"} <= set(plugins.names("learners"))
    assert plugins.describe("learners", "rpni").distribution == "rbp-learn"


@pytest.mark.parametrize("algorithm", ["rpni", "edsm", "sat"])
def test_a_three_state_bolt_is_recovered_exactly_from_every_short_trace(algorithm: str) -> None:
    sample = prepare(_all_traces(TARGET, ("a", "b"), 3))
    learned = learn(algorithm, sample)
    assert learned.dfa.num_states == 3
    assert shortest_difference(learned.dfa, TARGET) is None
    assert learned.provenance["algorithm"] == algorithm and learned.provenance["traces"] == 85


def test_rpni_classic_and_sink_completion_are_options() -> None:
    sample = prepare(_all_traces(TARGET, ("a", "b"), 3))
    assert equivalent(learn("rpni", sample, options={"variant": "classic"}).dfa, TARGET)
    # a letter never read goes to a rejecting sink: both letters with b, unseen after "a", now reject
    few = prepare(
        [LabelledTrace((frozenset("a"), frozenset("b")), True), LabelledTrace((frozenset("b"),), False)]
    )
    sunk = learn("rpni", few, options={"completion": "sink"}).dfa
    looped = learn("rpni", few).dfa
    assert not sunk.accepts([{"a"}, {"a"}, {"b"}]) and looped.accepts([{"a"}, {"a"}, {"b"}])
    with pytest.raises(RbpError, match="completion must be one of self_loop, sink, not 'loop'"):
        learn("edsm", few, options={"completion": "loop"})
    with pytest.raises(LearningError, match=r"learner 'edsm' does not take the option\(s\) \['variant'\]"):
        learn("edsm", few, options={"variant": "classic"})


def test_sat_returns_a_minimal_consistent_dfa_and_says_when_none_fits_the_bound() -> None:
    sample = prepare(_all_traces(TARGET, ("a", "b"), 2))
    assert learn("sat", sample).dfa.num_states == 3  # no 2-state DFA fits the traces of up to 2 steps
    with pytest.raises(
        RbpError, match=r"sat: no DFA of at most 2 states fits the traces \(raise max_states\)"
    ):
        learn("sat", sample, options={"max_states": 2})
    with pytest.raises(RbpError, match="sat: max_states must be a whole number >= 1, not 0"):
        learn("sat", sample, options={"max_states": 0})


def test_lstar_learns_the_oracle_within_the_domain() -> None:
    sample = prepare(
        [LabelledTrace((frozenset("a"), frozenset("b")), True), LabelledTrace((frozenset("b"),), False)]
    )
    oracle = compile_dfa(TARGET)
    learned = learn("lstar", sample, options={"oracle": oracle})
    assert shortest_difference(learned.dfa, TARGET) is None
    assert learned.provenance["learner"]["equivalence_queries"] >= 1
    # within "never a and b at once", what L* learns is the oracle on the domain, out of it it rejects
    domain = compile_dfa("G !(a & b)")
    within = learn("lstar", sample, domain, options={"oracle": oracle})
    assert shortest_difference(within.dfa, TARGET, domain) is None
    assert not within.dfa.accepts([{"a"}, {"a", "b"}])
    assert domain_letters(("a", "b"), domain) == [0, 1, 2]


def test_lstar_needs_an_oracle_that_agrees_with_the_traces() -> None:
    sample = prepare([LabelledTrace((frozenset("a"),), True), LabelledTrace((frozenset("b"),), False)])
    with pytest.raises(RbpError, match="lstar is an active learner: it needs an oracle"):
        learn("lstar", sample)
    with pytest.raises(
        RbpError,
        match=r"lstar: the oracle rejects the trace at trace \(\[\['a'\]\]\), which is labelled accepted",
    ):
        learn("lstar", sample, options={"oracle": compile_dfa("F b")})


@pytest.mark.parametrize("algorithm", ["rpni", "edsm", "sat"])
def test_an_experts_goal_once_met_stays_met(algorithm: str) -> None:
    # an expert that stops as soon as a holds: the traces never show what follows, and the minimal DFA of
    # the sample alone is "a holds at the last step"; --goal-at-end closes it to "a held once"
    expert = [
        LabelledTrace(tuple(frozenset(s) for s in steps), True, f"e:{i}")
        for i, steps in enumerate([[{"a"}], [set(), {"a"}], [{"b"}, {"a", "b"}], [{"b"}, set(), {"a"}]])
    ]
    learned = learn(algorithm, prepare(expert, goal_at_end=True))
    assert shortest_difference(learned.dfa, "F a") is None
    assert learned.dfa.accepts([{"a"}, {"b"}, set()])
