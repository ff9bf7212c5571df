"""Bolt factories through the ``rbplatform.bolts`` entry points; the fluent-extractor factory of a bolt."""

from __future__ import annotations

import pickle

import pytest

from rbplatform import plugins
from rbplatform.bolts import Bolt, BoltError, MultiBolt, run_trace
from rbplatform.translate import TranslationError
from rbplatform.vocabulary import UnknownAtomError


def test_the_factories_are_registered() -> None:
    assert {"formula", "sentence"} <= set(plugins.names("bolts"))
    assert all(p.status == "ok" for p in plugins.available("bolts") if p.name in ("formula", "sentence"))


def test_formula_factory() -> None:
    make = plugins.load("bolts", "formula")
    bolt = make(rules=[("F at_red", 1.0), {"formula": "G !at_blue", "reward": 0.5}], fluents="corridor")
    assert [r.formula for r in bolt.rules] == ["F at_red", "G !at_blue"]
    assert [r.reward for r in bolt.rules] == [1.0, 0.5]
    one = make(formula="F at_end", reward=2.0, fluents="corridor", mode="on_accept", name="exit")
    assert (one.name, one.mode, one.atoms) == ("exit", "on_accept", ("at_end",))
    unset = make(formula="F at_end", fluents="corridor", mode=None, violation=None, name="defaults")
    assert (unset.mode, unset.violation, unset.sentences) == ("terminal", 0.0, ())
    with pytest.raises(BoltError, match="either rules="):
        make(rules=[("F at_red", 1.0)], formula="F at_red")


def test_sentence_factory_translates_with_the_named_plugin() -> None:
    make = plugins.load("bolts", "sentence")
    bolt = make(
        ["visit the red cell, then the blue cell", "reach the end"],
        translator="sequence",
        fluents="corridor",
        reward=[1.0, 0.5],
        mode="on_accept",
    )
    assert bolt.sentences == ("visit the red cell, then the blue cell", "reach the end")
    assert bolt.atoms == ("at_blue", "at_end", "at_red")
    assert [t.translator for t in bolt.translations] == ["sequence", "sequence"]
    episode = run_trace(bolt, [{"at_red"}, set(), {"at_blue"}, {"at_end"}], end=None)
    assert [r[0] for r in episode.rewards] == [0.0, 0.0, 1.0, 0.5]
    with pytest.raises(TranslationError, match="the moon"):
        make("visit the red cell, then the moon", translator="sequence", fluents="corridor")
    with pytest.raises(BoltError, match="2 sentences but 3 rewards"):
        make(["reach red", "reach blue"], translator="sequence", fluents="corridor", reward=[1, 2, 3])


def test_from_translation() -> None:
    vocabulary = plugins.load("fluents", "corridor").vocabulary()
    translation = plugins.load("translators", "sequence")().translate("reach red then blue", vocabulary)
    bolt = Bolt.from_translation(translation, 3.0, fluents="corridor", mode="on_accept")
    assert bolt.rules[0].formula == str(translation.formula)
    assert run_trace(bolt, [{"at_red"}, {"at_blue"}]).returns == (3.0,)


def test_unknown_fluents_are_named_with_suggestions() -> None:
    with pytest.raises(UnknownAtomError, match=r"unknown fluent 'at_rd'.*did you mean at_red"):
        Bolt([("F at_rd", 1.0)], fluents="corridor")
    with pytest.raises(BoltError, match="no fluent plugin grounds at_red"):
        Bolt([("F at_red", 1.0)]).fluent_factory()


def test_fluent_factory_builds_the_extractor_of_the_bolts_atoms_in_order() -> None:
    multi = MultiBolt(
        [
            Bolt([("F(at_red & X at_green)", 1.0)], fluents="corridor"),
            Bolt([("F at_end", 1.0)], fluents="corridor"),
        ]
    )
    factory = multi.fluent_factory()
    assert factory.atoms == multi.atoms == ("at_end", "at_green", "at_red")
    extractor = pickle.loads(pickle.dumps(factory))()  # ParallelEnv workers unpickle it
    assert tuple(extractor.atoms) == multi.atoms
    from rbp_example.env import Corridor

    assert extractor.reset(Corridor(length=4)).tolist() == [False, False, True]


def test_atoms_claimed_by_two_plugins_are_refused() -> None:
    pytest.importorskip("rbp_babyai")
    with pytest.raises(BoltError, match=r"atom 'at_red_ball' is grounded by two fluent plugins"):
        MultiBolt([Bolt([("F at_red_ball", 1.0)], fluents="babyai"), Bolt([("F at_red_ball", 1.0)])])
