"""MultiBolt mixed-radix states and the batched tables, checked against each rule's DFA stepped on its own."""

from __future__ import annotations

import pickle

import pytest
import torch

from rbplatform.bolt_tables import BoltTables, run_trace
from rbplatform.bolts import Bolt, BoltError, MultiBolt
from rbplatform.logic import DFA, pack_valuations

FORMULAS = {
    "seq": "F(a & X F b)",
    "resp": "G(a -> X b)",
    "until": "!c U b",
    "now": "a",
}


def bolts() -> list[Bolt]:
    return [
        Bolt([(FORMULAS["seq"], 1.0), (FORMULAS["resp"], 0.25)], mode="every_step", name="first"),
        Bolt([(FORMULAS["until"], 2.0)], mode="on_accept", violation=-1.0, name="second"),
        Bolt([(FORMULAS["now"], 1.0), (FORMULAS["resp"], 1.0), ("F c", 1.0)], mode="terminal", name="third"),
    ]


def reference_rule_states(bolt: Bolt, trace: list[set[str]]) -> list[tuple[int, ...]]:
    """Each rule's automaton stepped alone with ``DFA.step`` — independent of the stacked tables."""
    out, states = [], [auto.initial for auto in bolt.automata]
    for letter in trace:
        next_states = []
        for auto, q in zip(bolt.automata, states, strict=True):
            bits = torch.tensor([atom in letter for atom in auto.atoms])
            dfa = DFA.from_table(auto.atoms, auto.table, accepting=auto.accepting.nonzero()[0])
            next_states.append(int(dfa.step(torch.tensor(q), pack_valuations(bits))))
        states = next_states
        out.append(tuple(states))
    return out


def test_atoms_names_and_radices() -> None:
    multi = MultiBolt(bolts())
    assert multi.atoms == ("a", "b", "c")
    assert multi.names == ("first", "second", "third")
    first, second, third = multi.bolts
    assert first.radices == (3, 3) and first.num_states == 9
    assert multi.radices == (9, second.num_states, third.num_states)
    assert multi.num_states == 9 * second.num_states * third.num_states


def test_encode_decode_are_inverse_mixed_radix() -> None:
    multi = MultiBolt(bolts())
    for state in range(multi.num_states):
        digits = multi.decode(state)
        assert multi.encode(digits) == state
        assert all(0 <= d < r for d, r in zip(digits, multi.radices, strict=True))
    assert multi.encode([1, 0, 0]) == 1 and multi.encode([0, 1, 0]) == 9
    with pytest.raises(BoltError, match="out of range"):
        multi.encode([9, 0, 0])


TRACES = [
    [{"a"}, {"b"}, {"a", "c"}, set(), {"b"}],
    [set(), {"c"}, {"a"}, {"a"}, {"a", "b"}, {"b"}],
    [{"b"}, {"a", "b", "c"}],
]


@pytest.mark.parametrize("trace", TRACES)
def test_bolt_states_are_the_product_of_independently_stepped_rules(trace) -> None:
    multi = MultiBolt(bolts())
    episode = run_trace(multi, trace, end=None)
    for b, bolt in enumerate(multi.bolts):
        expected = [bolt.encode(qs) for qs in reference_rule_states(bolt, trace)]
        assert [s[b] for s in episode.states] == expected
        accepting = [
            all(auto.accepting[q] for auto, q in zip(bolt.automata, qs, strict=True))
            for qs in reference_rule_states(bolt, trace)
        ]
        assert [s[b] for s in episode.satisfied] == accepting


def test_bolts_side_by_side_reward_independently() -> None:
    trace = TRACES[0]
    together = run_trace(MultiBolt(bolts()), trace, end="terminated")
    for b, bolt in enumerate(bolts()):
        alone = run_trace(bolt, [letter & set(bolt.atoms) for letter in trace], end="terminated")
        assert [r[b] for r in together.rewards] == [r[0] for r in alone.rewards]


@pytest.mark.parametrize("stop", [False, True])
def test_the_three_stepping_paths_agree_on_a_batch(stop) -> None:
    """Tabulated bolt steps (CPU fast path), rule tables in numpy, rule tables in torch (other devices)."""
    group = bolts()
    if stop:
        group[1] = Bolt(
            [(FORMULAS["until"], 2.0)], violation=-1.0, terminate_on_violation=True, name="second"
        )
    tables = BoltTables(MultiBolt(group))
    assert tables._product is not None
    gen = torch.Generator().manual_seed(0)
    batch = (4, 5)
    state = tables.initial.expand(*batch, 3).clone()
    stopped = 0
    for step in range(30):
        fluents = torch.rand(*batch, 3, generator=gen) > 0.5
        done = torch.rand(*batch, 1, generator=gen) > 0.8
        terminated = done & (torch.rand(*batch, 1, generator=gen) > 0.5)
        product = tables._step_product(state, fluents, done, terminated, torch.float32)
        rules = tables._step_numpy(state, fluents, done, terminated, torch.float32)
        on_device = tables._step_torch(state, fluents, done, terminated, torch.float32)
        for name in ("state", "onehot", "reward", "total", "satisfied", "violated", "stop"):
            assert torch.equal(getattr(product, name), getattr(rules, name)), (step, name)
            assert torch.equal(getattr(rules, name), getattr(on_device, name)), (step, name)
        assert product.onehot.sum(-1).eq(3).all()
        stopped += int(product.stop.sum())
        state = torch.where(done | product.stop, tables.initial, product.state)
    assert (stopped > 0) == stop


def test_onehot_concatenates_the_bolts_one_hots() -> None:
    multi = MultiBolt(bolts())
    tables = BoltTables(multi)
    state = torch.tensor([[4, 1, 2]])
    onehot = tables.onehot(state)[0]
    sizes = multi.radices
    assert onehot.shape == (sum(sizes),)
    assert onehot.nonzero().flatten().tolist() == [4, sizes[0] + 1, sizes[0] + sizes[1] + 2]


def test_duplicate_names_are_made_unique() -> None:
    one = Bolt([("F a", 1.0)])
    multi = MultiBolt([one, one])
    assert multi.names == ("bolt0", "bolt1")
    assert one.name == "bolt"


def test_tables_and_bolts_pickle_for_worker_processes() -> None:
    multi = MultiBolt(bolts())
    clone = pickle.loads(pickle.dumps(multi))
    assert run_trace(clone, TRACES[1]).rewards == run_trace(multi, TRACES[1]).rewards


def test_too_many_states_is_refused_with_advice() -> None:
    rules = [(f"F(a{i} & X a{i})", 1.0) for i in range(11)]  # 3**11 > 65536 product states
    with pytest.raises(BoltError, match=r"product states.*split its rules into several bolts"):
        Bolt(rules)
