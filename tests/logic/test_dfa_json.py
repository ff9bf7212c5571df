"""DFAs read back from their JSON form, and language equivalence restricted to a domain."""

from __future__ import annotations

import json

import pytest

from rbplatform.logic import (
    DFA,
    DFAFormatError,
    compile_dfa,
    distinguishing_trace,
    equivalent,
    load_dfa,
    shortest_difference,
)


def _good() -> dict:
    return {**compile_dfa("F(a & X b)").as_dict(), "learn_seconds": 0.5, "provenance": {"algorithm": "rpni"}}


def test_the_compile_json_reads_back_to_the_same_automaton_with_extras_kept_aside() -> None:
    original = compile_dfa("F(a & X b)")
    dfa = DFA.from_dict(_good())
    assert dfa.as_dict() == original.as_dict()
    assert dfa.extra == {"learn_seconds": 0.5, "provenance": {"algorithm": "rpni"}}
    assert equivalent(dfa, "F(a & X b)")
    assert dfa.minimized().extra == dfa.extra and dfa.with_atoms(["b", "a"]).extra == dfa.extra


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"transitions": None}, "transitions must be a list of num_states = 3 rows, not NoneType None"),
        (
            {"transitions": [[0, 1, 0, 1]] * 2},
            "transitions must be a list of num_states = 3 rows, not 2 rows",
        ),
        (
            {"transitions": [[0, 1, 0], [0] * 4, [0] * 4]},
            r"transitions\[0\] must list .* 2\*\*2 = 4 .*not 3 entries",
        ),
        (
            {"transitions": [[0, 1, 0, 3], [0] * 4, [0] * 4]},
            r"transitions\[0\]\[3\]: 3 is not a state \(0..2\)",
        ),
        ({"transitions": [[0, 1, 0, True], [0] * 4, [0] * 4]}, r"transitions\[0\]\[3\]: True is not a state"),
        ({"atoms": ["a", "A"]}, "atoms: 'A' is not an atom name"),
        ({"atoms": ["a", "a"]}, r"atoms repeat: \['a', 'a'\]"),
        ({"atoms": "ab"}, "atoms must be a list of atom names, not str 'ab'"),
        ({"num_states": 0}, "num_states must be a whole number >= 1, not 0"),
        ({"initial": 7}, r"initial: 7 is not a state \(0..2\)"),
        ({"accepting": [1, "2"]}, r"accepting\[1\]: '2' is not a state"),
        ({"dead": [2]}, r"dead lists \[2\], but the states that cannot reach an accepting one are \[\]"),
    ],
)
def test_a_malformed_dfa_names_what_is_wrong(change: dict, message: str) -> None:
    with pytest.raises(DFAFormatError, match=message):
        DFA.from_dict({**_good(), **change})


def test_missing_keys_and_error_objects_are_named() -> None:
    data = _good()
    del data["dead"], data["initial"]
    with pytest.raises(
        DFAFormatError, match=r"missing key\(s\) 'initial', 'dead' \(a DFA has atoms, num_states"
    ):
        DFA.from_dict(data)
    with pytest.raises(DFAFormatError, match=r"this holds an error, not a DFA: tr\.jsonl:3: bad"):
        DFA.from_dict({"error": "tr.jsonl:3: bad"})
    with pytest.raises(DFAFormatError, match="a DFA is a JSON object"):
        DFA.from_dict([1, 2])


def test_load_dfa_names_the_file(tmp_path) -> None:
    good = tmp_path / "good.json"
    good.write_text(json.dumps(_good()))
    assert load_dfa(good).as_dict() == compile_dfa("F(a & X b)").as_dict()
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(DFAFormatError, match=rf"{bad}: not JSON: Expecting property name"):
        load_dfa(bad)
    (tmp_path / "short.json").write_text(json.dumps({**_good(), "initial": -1}))
    with pytest.raises(DFAFormatError, match=r"short.json: initial: -1 is not a state"):
        load_dfa(tmp_path / "short.json")
    with pytest.raises(DFAFormatError, match=r"cannot read the DFA file .*missing.json: No such file"):
        load_dfa(tmp_path / "missing.json")


def test_a_domain_restricts_equivalence_to_the_traces_it_accepts() -> None:
    # b never holds without a: "eventually b" and "a, then eventually b" cannot be told apart
    assert shortest_difference("F b", "F(a & F b)") == [["b"]]
    assert shortest_difference("F b", "F(a & F b)", domain="G(b -> a)") is None
    assert equivalent("F b", "F(a & F b)", domain="G(b -> a)")
    # within "a never holds", the shortest difference of F a | F b and F b is gone, of F a and F b it moves
    assert shortest_difference("F a | F b", "F b", domain="G !a") is None
    assert shortest_difference("F a", "F b", domain="G !a") == [["b"]]
    assert shortest_difference("F a", "F b") == [["a"]]


def test_restricted_difference_of_dfas_and_formulas_over_different_atoms() -> None:
    learned = compile_dfa("F(a & X F b)", atoms=["a", "b", "c"])
    assert shortest_difference(learned, "F(a & X F b)") is None  # c makes no difference
    # "b only after a" still lets both hold at once; a (DFA) domain that forbids that too leaves no difference
    assert shortest_difference(learned, "F b", domain="!b U a") == [["a", "b"]]
    assert shortest_difference(learned, "F b", domain=compile_dfa("(!b U a) & G !(a & b)")) is None
    domain = compile_dfa("G !(a & b)", atoms=["a", "b"])
    target = compile_dfa("F(a & X F b)", atoms=["a", "b"])
    wrong = compile_dfa("F(a & F b)", atoms=["a", "b"])
    assert distinguishing_trace(wrong, target) == [["a", "b"]]
    assert distinguishing_trace(wrong, target, domain) is None
    with pytest.raises(ValueError, match=r"the domain's atoms \['z'\] are not atoms of the DFAs"):
        distinguishing_trace(wrong, target, compile_dfa("G !z"))
