"""Composable referent descriptors in the formula language: parsing, printing, errors, and the atoms they
make everywhere an atom name is read (DFA files, trace files), plus the comparators' geometry."""

from __future__ import annotations

import json

import pytest

from rbplatform.errors import RbpError
from rbplatform.learning import read_traces
from rbplatform.logic import DFA, FormulaSyntaxError, compile_dfa, evaluate, parse
from rbplatform.logic.descriptors import Constraint, Descriptor, DescriptorAtom, read
from rbplatform.logic.syntax import atom, is_atom_name
from rbplatform.spatial import Point, holds, thresholds


def test_descriptor_atoms_parse_into_canonical_atoms_that_print_back():
    f = parse("F ( near_x & at[ key :: isleftof( red_door ) ] ) & G !agent::isbetween(door , door)")
    assert f.atoms == {"near_x", "at[key::isleftof(red_door)]", "agent::isbetween(door,door)"}
    assert str(f) == "F(near_x & at[key::isleftof(red_door)]) & G !agent::isbetween(door,door)"
    assert parse(str(f)) is f
    nested = "put_next_to[key::isleftof(door::isnextto(box)),box::isbetween(ball,ball)::isbehind(agent)]"
    assert parse(nested) is atom(nested)
    assert read(nested) == DescriptorAtom(
        "put_next_to",
        (
            Descriptor(
                "key",
                (
                    Constraint(
                        "isleftof", (Descriptor("door", (Constraint("isnextto", (Descriptor("box"),)),)),)
                    ),
                ),
            ),
            Descriptor(
                "box",
                (
                    Constraint("isbetween", (Descriptor("ball"), Descriptor("ball"))),
                    Constraint("isbehind", (Descriptor("agent"),)),
                ),
            ),
        ),
    )


def test_descriptor_atoms_are_atoms_to_the_semantics_and_the_compiler():
    f = parse("!at[key::isnextto(box)] U picked_up[key::isnextto(box)]")
    a, b = "at[key::isnextto(box)]", "picked_up[key::isnextto(box)]"
    assert evaluate(f, [set(), {b}]) and not evaluate(f, [{a}, {b}])
    dfa = compile_dfa(f)
    assert dfa.atoms == (a, b) and dfa.num_states == 3
    again = DFA.from_dict(json.loads(json.dumps(dfa.as_dict())))
    assert again.atoms == dfa.atoms and again.transitions == dfa.transitions


@pytest.mark.parametrize(
    ("text", "column", "message"),
    [
        ("F at[key::isnear(box)]", 11, "unknown comparator 'isnear'; the comparators are isbetween"),
        ("at[box::isbetween(ball)]", 9, "isbetween takes 2 referents after its subject, not 1"),
        ("agent::isleftof(door, box)", 8, "isleftof takes 1 referent after its subject, not 2"),
        ("at[true]", 4, "'true' is a keyword, not a referent"),
        ("at[key", 7, "unexpected end of formula"),
        ("at[]", 4, "unexpected ']'"),
        ("key::(box)", 6, "unexpected '('"),
    ],
)
def test_malformed_descriptors_say_what_and_where(text, column, message):
    with pytest.raises(FormulaSyntaxError) as info:
        parse(text)
    assert info.value.column == column
    assert message in str(info.value)


def test_atom_names_accept_descriptor_atoms_only_in_canonical_form():
    assert is_atom_name("at[key::isleftof(red_door)]") and is_atom_name("agent::isnextto(box)")
    for bad in ("at[key, box]", "at[key::isnear(box)]", "at[", "key::", "true", "A", 3):
        assert not is_atom_name(bad), bad
    with pytest.raises(ValueError, match="not an atom name"):
        atom("at[ key ]")


def test_trace_files_and_dfa_files_read_descriptor_atoms(tmp_path):
    path = tmp_path / "traces.jsonl"
    path.write_text(json.dumps({"trace": [["agent::isnextto(box)"], []], "label": True}) + "\n")
    (trace,) = read_traces(path)
    assert trace.steps[0] == {"agent::isnextto(box)"}
    path.write_text(json.dumps({"trace": [["agent:: isnextto(box)"]]}) + "\n")
    with pytest.raises(RbpError, match="is not an atom name"):
        read_traces(path)


def test_the_comparators_geometry():
    a, b = Point(3, 0), Point(5, 2)
    assert holds("isinfrontof", a, [b]) and not holds("isbehind", a, [b])
    assert holds("isrightof", a, [b]) and not holds("isleftof", a, [b])
    assert not holds("isabove", Point(0, 0, 1), [Point(0, 0, 0.5)])  # by less than the threshold
    assert holds("isabove", Point(0, 0, 1), [Point(0, 0, 0.5)], thresholds({"isabove": 0.5}))
    assert holds("isnextto", Point(0, 0), [Point(1, 1)]) and not holds("isnextto", Point(0, 0), [Point(2, 0)])
    ends = [Point(0, 0), Point(4, 4)]
    assert holds("isbetween", Point(2, 3), ends)  # 0.71 from the segment
    assert not holds("isbetween", Point(2, 4), ends)  # 1.41 from it
    assert not holds("isbetween", Point(5, 5), ends)  # on the line, beyond its end
    assert not holds("isbetween", Point(0, 0), [Point(1, 1), Point(1, 1)])  # no segment
    with pytest.raises(RbpError, match="a number >= 0"):
        thresholds({"isnextto": "near"})


def test_atom_lists_split_only_between_atoms():
    from rbplatform.logic.descriptors import split_atoms

    assert split_atoms(" a, put_next_to[key,box::isbetween(ball,ball)] ,agent::isnextto(door),") == [
        "a",
        "put_next_to[key,box::isbetween(ball,ball)]",
        "agent::isnextto(door)",
    ]


def test_rbp_compile_takes_descriptor_atoms_in_its_alphabet(capsys):
    from rbplatform.cli import main

    code = main(
        [
            "compile",
            "F at[key::isleftof(red_door)]",
            "--atoms",
            "at[key::isleftof(red_door)],put_next_to[key,box]",
            "--format",
            "json",
        ]
    )
    assert code == 0
    assert json.loads(capsys.readouterr().out)["atoms"] == [
        "at[key::isleftof(red_door)]",
        "put_next_to[key,box]",
    ]
