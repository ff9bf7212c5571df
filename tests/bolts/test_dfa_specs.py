"""Bolt specs that install DFA files (``dfa: FILE``, ``dfas: [FILES]``), e.g. bolts learned from traces."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rbplatform.bolt_specs import BoltContext, build_bolts
from rbplatform.bolt_tables import run_trace
from rbplatform.bolts import BoltError
from rbplatform.logic import compile_dfa, equivalent


def _write(path: Path, formula: str, **extra) -> Path:
    path.write_text(json.dumps({**compile_dfa(formula).as_dict(), **extra}))
    return path


def test_a_dfa_file_is_a_rule_that_remembers_its_file_and_provenance(tmp_path, monkeypatch) -> None:
    provenance = {"algorithm": "rpni", "traces": 30}
    _write(tmp_path / "back.json", "F(at_blue & X at_green)", learn_seconds=0.01, provenance=provenance)
    monkeypatch.chdir(tmp_path)  # a relative path is read from where the program started
    config = {"reward_mode": "on_accept", "specs": [{"name": "back", "dfa": "back.json", "reward": 2.0}]}
    (bolt,) = build_bolts(config, BoltContext("corridor"))
    (rule,) = bolt.rules
    assert rule.source == str(tmp_path / "back.json") and rule.formula == "<dfa from back.json>"
    assert rule.dfa.extra == {"learn_seconds": 0.01, "provenance": provenance}
    assert equivalent(rule.dfa, "F(at_blue & X at_green)")
    assert run_trace(bolt, [{"at_green"}, {"at_blue"}, {"at_green"}, {"at_blue"}]).returns == (2.0,)


def test_a_dfa_file_inside_an_installed_package() -> None:
    """pkg://PACKAGE/PATH: a plugin ships a learned bolt that a preset installs from anywhere."""
    shipped = "pkg://rbp_learn/data/learned_open_box.json"
    (bolt,) = build_bolts({"specs": [{"name": "open_box", "dfa": shipped}]}, BoltContext("babyai"))
    assert bolt.rules[0].source == shipped and bolt.atoms == ("at_box", "opened_box")
    assert run_trace(bolt, [{"at_box"}, {"opened_box"}]).satisfied[-1] == (True,)


def test_several_files_are_one_rule_each_with_a_reward_each(tmp_path) -> None:
    files = [str(_write(tmp_path / "a.json", "F at_red")), str(_write(tmp_path / "b.json", "G !at_yellow"))]
    (bolt,) = build_bolts(
        {"specs": [{"name": "two", "dfas": files, "reward": [1.0, 0.5]}]}, BoltContext("corridor")
    )
    assert [r.source for r in bolt.rules] == files and [r.reward for r in bolt.rules] == [1.0, 0.5]
    assert bolt.atoms == ("at_red", "at_yellow")


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"dfa": "missing.json"}, r"bolt 'b' \(bolt.specs\[0\]\): cannot read the DFA file .*missing.json"),
        ({"dfa": "bad.json"}, r"bolt 'b' \(bolt.specs\[0\]\): .*bad.json: transitions\[0\] must list"),
        ({"dfa": "purple.json"}, "unknown fluent 'at_purple'"),
        (
            {"dfa": "good.json", "formula": "F at_red"},
            r"give either a sentence \(English\) or a formula, or a dfa",
        ),
        ({"dfas": []}, "dfa/dfas must be a non-empty string or list of strings"),
        ({"dfa": "pkg://no_such_package/bolt.json"}, "no installed package 'no_such_package'"),
        ({"dfa": "pkg://rbp_example"}, "a package file is pkg://PACKAGE/PATH"),
        ({"dfa": "pkg://rbp_example/no_such_bolt.json"}, r"cannot read the DFA file .*no_such_bolt.json"),
    ],
)
def test_a_bad_dfa_spec_is_one_message_naming_it(tmp_path, monkeypatch, spec, message) -> None:
    monkeypatch.chdir(tmp_path)
    _write(tmp_path / "good.json", "F at_red")
    _write(tmp_path / "purple.json", "F at_purple")
    (tmp_path / "bad.json").write_text(
        json.dumps({**compile_dfa("F at_red").as_dict(), "transitions": [[0], [1]]})
    )
    with pytest.raises(BoltError, match=message):
        build_bolts({"specs": [{"name": "b", **spec}]}, BoltContext("corridor"))
