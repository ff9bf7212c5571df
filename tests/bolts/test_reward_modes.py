"""Every reward mode on hand-built traces, with returns worked out by hand from the definitions."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rbplatform.bolt_tables import run_trace
from rbplatform.bolts import Bolt, BoltError, Rule
from rbplatform.logic import DFA
from rbplatform.reward_modes import MODES, RuleAutomaton, potential

# F a: 0 --a--> 1 (accepting sink)
EVENTUALLY_A = DFA.from_table(["a"], [[0, 1], [1, 1]], accepting=[1])
# G(a -> X b) over (a, b), valuation bit 0 = a, bit 1 = b: 0 accepting, 1 owes a b, 2 dead
RESPONSE = DFA.from_table(["a", "b"], [[0, 1, 0, 1], [2, 1, 0, 1], [2, 2, 2, 2]], accepting=[0])
# "a holds now": accepting iff the last letter has a (acceptance can be left and re-entered)
A_NOW = DFA.from_table(["a"], [[0, 1], [0, 1]], accepting=[1])

# rule 0 (F a) states: 0 1 1 1 1; rule 1 (G(a -> X b)) states: 0 1 0 1 2(dead)
TRACE = [set(), {"a"}, {"b"}, {"a"}, set()]


def two_rules(mode: str, **options) -> Bolt:
    return Bolt([(EVENTUALLY_A, 0.5), (RESPONSE, 1.0)], mode=mode, violation=-1.0, **options)


def test_states_are_the_mixed_radix_product_of_the_rules() -> None:
    episode = run_trace(two_rules("terminal"), TRACE)
    # state = q0 + 2 * q1
    assert [s[0] for s in episode.states] == [0, 1 + 2, 1 + 0, 1 + 2, 1 + 4]
    assert [s[0] for s in episode.satisfied] == [False, False, True, False, False]
    assert [s[0] for s in episode.violated] == [False, False, False, False, True]


def test_terminal_pays_accepting_rules_at_the_end_only() -> None:
    # the episode ends with F a accepting (0.5) and the response rule dead (violation -1 at step 5)
    episode = run_trace(two_rules("terminal"), TRACE, end="terminated")
    assert [r[0] for r in episode.rewards] == [0.0, 0.0, 0.0, 0.0, -0.5]
    # truncation is an end too; an episode that goes on has not ended
    assert run_trace(two_rules("terminal"), TRACE[:3], end="truncated").returns == (1.5,)
    assert run_trace(two_rules("terminal"), TRACE[:3], end=None).returns == (0.0,)


def test_every_step_is_the_papers_sum_over_accepting_rules() -> None:
    episode = run_trace(two_rules("every_step"), TRACE)
    # step 1: response accepts (1); 2: F a (0.5); 3: both; 4: F a; 5: F a and the violation
    assert [r[0] for r in episode.rewards] == [1.0, 0.5, 1.5, 0.5, -0.5]


def test_on_accept_pays_once_per_rule() -> None:
    episode = run_trace(two_rules("on_accept"), TRACE)
    assert [r[0] for r in episode.rewards] == [1.0, 0.5, 0.0, 0.0, -1.0]
    # acceptance left and re-entered is not paid again
    again = run_trace(Bolt([(A_NOW, 2.0)], mode="on_accept"), [{"a"}, set(), {"a"}, {"a"}])
    assert [r[0] for r in again.rewards] == [2.0, 0.0, 0.0, 0.0]
    assert [s[0] for s in again.satisfied] == [True, False, True, True]
    # the paid bit is part of the rule's state: ("a" now, paid), (not a, paid), (a, paid)
    assert len(set(again.states[1:])) == 2 and again.states[0] == again.states[2]


def test_progress_pays_distance_gained_and_charges_distance_lost() -> None:
    # F a: d = 1, 0 (scale 1); response: d = 0, 1, dead (scale max(d(q0), 1) = 1)
    episode = run_trace(two_rules("progress"), TRACE)
    assert [r[0] for r in episode.rewards] == [0.0, 0.5 - 1.0, 1.0, -1.0, -1.0]
    # a longer distance is normalised by d(q0): F(a & X(b & X c)) needs three steps
    bolt = Bolt([("F(a & X(b & X c))", 3.0)], mode="progress")
    ok = run_trace(bolt, [{"a"}, {"b"}, {"c"}])
    assert [r[0] for r in ok.rewards] == [1.0, 1.0, 1.0]
    undone = run_trace(bolt, [{"a"}, set(), {"a"}, {"b"}, {"c"}])
    assert [r[0] for r in undone.rewards] == [1.0, -1.0, 1.0, 1.0, 1.0]


def test_shaping_adds_the_potential_difference_and_zeroes_it_at_termination() -> None:
    gamma = 0.9
    bolt = two_rules("shaping", gamma=gamma)  # base: terminal
    # F a: d = (1, 0), D = 2, Φ = 0.5 * (1 - d/2) = (0.25, 0.5); response: d = (0, 1, ∞), Φ = (1, 0.5, 0)
    phi0, phi1 = [0.25, 0.5, 0.5, 0.5, 0.5], [1.0, 0.5, 1.0, 0.5, 0.0]
    start0, start1 = 0.25, 1.0
    expected = []
    for t in range(5):
        prev0 = start0 if t == 0 else phi0[t - 1]
        prev1 = start1 if t == 0 else phi1[t - 1]
        expected.append(gamma * (phi0[t] + phi1[t]) - prev0 - prev1)
    expected[-1] = -phi0[3] - phi1[3] + 0.5 - 1.0  # terminated: Φ(q') = 0; terminal 0.5; violation
    got = [r[0] for r in run_trace(bolt, TRACE, end="terminated").rewards]
    assert got == pytest.approx(expected, abs=1e-12)
    # a terminal-paid base ends the trace at a truncation too: the same rewards
    truncated = [r[0] for r in run_trace(bolt, TRACE, end="truncated").rewards]
    assert truncated == pytest.approx(expected, abs=1e-12)
    # with a base paid on transitions, truncation is not termination: the potential of the last state stays
    on_accept = two_rules("shaping", gamma=gamma, shaping_base="on_accept")
    truncated = [r[0] for r in run_trace(on_accept, TRACE, end="truncated").rewards]
    assert truncated[-1] == pytest.approx(gamma * 0.5 - phi0[3] - phi1[3] - 1.0)
    terminated = [r[0] for r in run_trace(on_accept, TRACE, end="terminated").rewards]
    assert terminated[-1] == pytest.approx(-phi0[3] - phi1[3] - 1.0)


def test_potential_matches_its_definition() -> None:
    dist = RuleAutomaton.of(Rule.make(("F(a & X b)", 1.0)).dfa, "terminal", "test").distance()
    assert sorted(dist.tolist()) == [0.0, 1.0, 2.0]
    assert sorted(potential(dist, 3.0).tolist()) == [1.0, 2.0, 3.0]  # Φ = 3 (1 - d/3)
    always = RuleAutomaton.of(Rule.make(("G a", 1.0)).dfa, "terminal", "test").distance()
    assert sorted(always.tolist()) == [0.0, math.inf]
    assert sorted(potential(always, 1.0).tolist()) == [0.0, 1.0]  # dead: 0


letters = st.lists(st.sampled_from([(), ("a",), ("b",), ("a", "b")]), min_size=1, max_size=12)


@settings(max_examples=60, deadline=None)
@given(trace=letters, gamma=st.sampled_from([0.5, 0.9, 1.0]))
def test_shaping_is_policy_invariant(trace, gamma) -> None:
    """Σ γ^t (shaped − base) = −Φ(q0) on every terminated episode (Ng et al.'s telescoping sum)."""
    base = run_trace(two_rules("terminal"), trace, end="terminated").rewards
    shaped = run_trace(two_rules("shaping", gamma=gamma), trace, end="terminated").rewards
    extra = sum(gamma**t * (s[0] - b[0]) for t, (s, b) in enumerate(zip(shaped, base, strict=True)))
    assert extra == pytest.approx(-(0.25 + 1.0), abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(trace=letters)
def test_progress_telescopes(trace) -> None:
    """Without dead states, progress sums to r · (1 − d(q_n)/d(q0)); loops cannot farm it."""
    bolt = Bolt([("F(a & X b)", 4.0)], mode="progress")
    episode = run_trace(bolt, trace, end=None)
    auto = bolt.automata[0]
    dist = auto.distance()
    q = auto.initial
    for letter in trace:
        q = int(auto.table[q, ("a" in letter) | ("b" in letter) << 1])
    assert episode.returns[0] == pytest.approx(4.0 * (1 - dist[q] / dist[auto.initial]))


def test_violation_can_terminate_the_episode() -> None:
    bolt = Bolt([(RESPONSE, 1.0)], mode="every_step", violation=-2.0, terminate_on_violation=True)
    episode = run_trace(bolt, [{"a"}, set(), {"a"}, {"b"}])
    assert episode.stopped and len(episode.rewards) == 2
    assert [r[0] for r in episode.rewards] == [0.0, -2.0]
    # a terminating violation is an episode end for terminal rewards and potentials too
    terminal = Bolt([(EVENTUALLY_A, 1.0), (RESPONSE, 1.0)], mode="terminal", terminate_on_violation=True)
    assert run_trace(terminal, [{"a"}, set()], end=None).returns == (1.0,)


@pytest.mark.parametrize("mode", MODES)
def test_initial_state_and_no_reward_without_transitions(mode) -> None:
    bolt = two_rules(mode)
    assert bolt.initial == 0 and bolt.decode(bolt.initial) == (0, 0)
    assert run_trace(bolt, [], end="terminated").returns == ()


def test_rules_from_formulas_compile_to_minimal_dfas() -> None:
    bolt = Bolt([("F(at_box & X opened_box)", 1.0), ("G(at_box -> X opened_box)", 0.5)])
    assert bolt.atoms == ("at_box", "opened_box")
    assert bolt.radices == (3, 3) and bolt.num_states == 9
    episode = run_trace(bolt, [set(), {"at_box"}, {"opened_box"}], end="terminated")
    assert episode.returns == (1.5,)  # both accept at the end
    assert [s[0] for s in episode.satisfied] == [False, False, True]


def test_bad_bolts_say_what_is_wrong() -> None:
    with pytest.raises(BoltError, match=r"unknown reward mode 'sometimes'.*terminal, on_accept"):
        Bolt([("F a", 1.0)], mode="sometimes")
    with pytest.raises(BoltError, match=r"rule 0: reward 'lots' is not a number"):
        Bolt([("F a", "lots")])
    with pytest.raises(BoltError, match="has no rules"):
        Bolt([])
    with pytest.raises(BoltError, match=r"bolt .bolt., rule 1: unexpected end of formula"):
        Bolt([("F a", 1.0), ("F (a", 1.0)])
    with pytest.raises(BoltError, match=r"gamma 1\.5"):
        Bolt([("F a", 1.0)], gamma=1.5)
    with pytest.raises(BoltError, match="'c' is not one of the bolts"):
        run_trace(Bolt([("F a", 1.0)]), [{"c"}])
