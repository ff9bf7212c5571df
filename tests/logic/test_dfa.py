"""DFA tensors, batched steps, hand-built DFAs, re-indexing, products and rendering."""

from __future__ import annotations

import random

import pytest
import torch

from rbplatform.logic import DFA, compile_dfa, pack_valuations, product, product_states, render, stack
from rbplatform.vocabulary import Vocabulary


def test_tensor_views_of_a_compiled_dfa():
    dfa = compile_dfa("a U b")  # 0: a U b, 1: dead, 2: done
    assert dfa.table.dtype == torch.int64 and dfa.table.tolist() == [[1, 0, 2, 2], [1, 1, 1, 1], [2, 2, 2, 2]]
    assert dfa.accepting_mask.tolist() == [False, False, True]
    assert dfa.dead_mask.tolist() == [False, True, False]
    assert dfa.distance.tolist() == [1, 3, 0]  # dead states: num_states, more than any distance


def test_step_is_one_gather_for_any_batch_shape():
    dfa = compile_dfa("G(a -> X b)")
    rng = torch.Generator().manual_seed(0)
    states = torch.randint(0, dfa.num_states, (5, 7), generator=rng)
    vals = torch.randint(0, 4, (5, 7), generator=rng)
    expected = torch.tensor(
        [
            [dfa.transitions[s][v] for s, v in zip(r, w, strict=True)]
            for r, w in zip(states.tolist(), vals.tolist(), strict=True)
        ]
    )
    assert torch.equal(dfa.step(states, vals), expected)


def test_pack_valuations_sets_bit_i_for_atom_i():
    bools = torch.tensor([[True, False, True], [False, True, False]])
    assert pack_valuations(bools).tolist() == [5, 2]
    assert pack_valuations([[True] * 64]).tolist() == [-1]  # all 64 bits (two's complement)


def test_symbolic_step_with_64_atoms_matches_next_state():
    n = 64
    text = " U ".join(f"a{i}" for i in range(1, n + 1))
    dfa = compile_dfa(text)
    assert not dfa.is_dense
    rng = random.Random(1)
    bools = torch.tensor([[rng.random() < 0.7 for _ in range(n)] for _ in range(200)])
    vals = pack_valuations(bools)
    states = torch.tensor([rng.randrange(dfa.num_states) for _ in range(200)])
    got = dfa.step(states, vals).tolist()
    for s, row, g in zip(states.tolist(), bools.tolist(), got, strict=True):
        true_atoms = {dfa.atoms[i] for i in range(n) if row[i]}
        assert g == dfa.next_state(s, true_atoms)


def test_from_table_and_minimized():
    dfa = DFA.from_table(["a"], [[1, 2], [1, 1], [2, 2], [3, 3]], accepting=[2, 3])
    assert dfa.num_states == 4 and dfa.dead == (1,)
    small = dfa.minimized()  # state 3 is unreachable
    assert small.num_states == 3 and small.transitions == compile_dfa("a").transitions
    assert small.accepting == compile_dfa("a").accepting
    with pytest.raises(ValueError, match="2\\*\\*1"):
        DFA.from_table(["a"], [[0, 0, 0]], accepting=[])
    with pytest.raises(ValueError, match="name states"):
        DFA.from_table(["a"], [[0, 5]], accepting=[])


def test_with_atoms_reorders_and_extends_the_alphabet():
    dfa = compile_dfa("F(b & X a)")
    wide = dfa.with_atoms(["c", "b", "a"])
    assert wide.transitions == compile_dfa("F(b & X a)", atoms=["c", "b", "a"]).transitions
    for trace in ([{"b"}, {"a", "c"}], [{"a"}, {"b"}], [{"c"}]):
        assert wide.accepts(trace) == dfa.accepts(trace)


def test_guards_cover_each_letter_once():
    dfa = compile_dfa("G(a -> F b)")
    for q in range(dfa.num_states):
        covered = []
        for target, cubes in dfa.guards(q):
            for cube in cubes:
                for v in range(4):
                    letter = {"a": bool(v & 1), "b": bool(v & 2)}
                    if all(letter[x] == val for x, val in cube.items()):
                        covered.append(v)
                        assert dfa.transitions[q][v] == target
        assert sorted(covered) == [0, 1, 2, 3]


def test_stack_steps_independent_automata_together():
    bolts = [compile_dfa("F a"), compile_dfa("G !b"), compile_dfa("a U c")]
    s = stack(bolts)
    assert s.atoms == ("a", "b", "c") and s.table.shape == (3, 3, 8)
    states = s.initial.expand(4, 3).clone()
    trace = torch.tensor([[0, 1, 0], [1, 0, 0], [0, 0, 1], [1, 1, 1]], dtype=torch.bool)
    got = s.step(states, s.pack(trace))
    for i, d in enumerate(bolts):
        wide = d.with_atoms(s.atoms)
        assert got[:, i].tolist() == [wide.next_state(wide.initial, int(v)) for v in s.pack(trace)]
    assert s.accepting_mask.shape == (3, 3) and s.num_states.tolist() == [2, 2, 3]


def test_explicit_product_is_the_dfa_of_the_conjunction_or_disjunction():
    x, y = compile_dfa("F a"), compile_dfa("G(b -> X c)")
    both = product([x, y])
    assert both.atoms == ("a", "b", "c")
    assert both.transitions == compile_dfa("F a & G(b -> X c)").transitions
    assert both.accepting == compile_dfa("F a & G(b -> X c)").accepting
    either = product([x, y], accept="any")
    assert either.transitions == compile_dfa("F a | G(b -> X c)").transitions
    raw = product([x, y], minimize=False)
    assert product_states(raw)[0] == (x.initial, y.initial)
    assert raw.minimized().num_states == both.num_states


def test_render_dot_svg_text_and_english():
    dfa = compile_dfa("F(at_blue_box & !carrying_key & X F picked_up_key)")
    dot = render.to_dot(dfa)
    assert dot.startswith("digraph DFA {") and "doublecircle" in dot and "__start -> 0;" in dot
    assert '0 -> 1 [label="at_blue_box & !carrying_key"];' in dot
    assert "<svg" in render.to_svg(dfa)
    english = {"at_blue_box": "be at the blue box", "carrying_key": "be carrying the key"}
    vocabulary = Vocabulary.from_atoms(dfa.atoms, english=english)
    assert render.explain(dfa, vocabulary.describe) == (
        "I should be at the blue box and not be carrying the key, then make picked up key true."
    )
    text = render.to_text(dfa)
    assert text.splitlines()[0] == (
        "3 states over atoms at_blue_box, carrying_key, picked_up_key; initial 0; accepting [2]; dead []"
    )
    assert render.explain(compile_dfa("G !at_lava")).startswith("Nothing to do")
    assert render.explain(compile_dfa("a & !a")) == "This task can never be satisfied."
    assert render.explain(compile_dfa("F(a1 & F(a2 & F a3))")) == (
        "I should make a1 true, then make a2 true, then make a3 true."
    )


def test_guard_formula_merges_cubes():
    assert render.guard_formula([{"a": True, "b": True}, {"a": True, "b": False}]) == "a"
    assert render.guard_formula([{}]) == "true"
    assert render.guard_formula([]) == "false"
