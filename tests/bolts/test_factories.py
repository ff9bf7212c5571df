"""Bolts from specs through the ``rbplatform.bolts`` entry points; the fluent-extractor factory of a bolt."""

from __future__ import annotations

import pickle

import pytest

from rbplatform import plugins
from rbplatform.bolt_specs import BoltContext, build_bolts, observed
from rbplatform.bolt_tables import run_trace
from rbplatform.bolts import Bolt, BoltError, MultiBolt
from rbplatform.translate import TranslationError
from rbplatform.vocabulary import UnknownAtomError


def corridor(gamma: float = 0.99) -> BoltContext:
    """The template plugin's corridor fluents, English read by its ``sequence`` translator."""
    return BoltContext("corridor", gamma, lambda: plugins.load("translators", "sequence")())


def test_the_rules_plugin_is_registered() -> None:
    assert "rules" in plugins.names("bolts")
    assert all(p.status == "ok" for p in plugins.available("bolts") if p.name == "rules")


def test_formulas_with_defaults_a_spec_may_override() -> None:
    config = {
        "reward_mode": "on_accept",
        "violation": -1.0,
        "specs": [
            {"name": "two", "formulas": ["F at_red", "G !at_blue"], "reward": [1.0, 0.5]},
            {"name": "exit", "formula": "F at_end", "reward": 2.0, "reward_mode": "terminal"},
        ],
    }
    two, exit_ = build_bolts(config, corridor(gamma=0.9))
    assert [r.formula for r in two.rules] == ["F at_red", "G !at_blue"]
    assert [r.reward for r in two.rules] == [1.0, 0.5]
    assert (two.mode, two.reward_mode.violation, two.reward_mode.gamma) == ("on_accept", -1.0, 0.9)
    assert (exit_.name, exit_.mode, exit_.atoms, exit_.sentences) == ("exit", "terminal", ("at_end",), ())


def test_sentences_are_translated_by_the_configured_translator() -> None:
    spec = {"name": "tour", "sentences": ["visit the red cell, then the blue cell", "reach the end"]}
    (bolt,) = build_bolts({"reward_mode": "on_accept", "reward": [1.0, 0.5], "specs": [spec]}, corridor())
    assert bolt.sentences == ("visit the red cell, then the blue cell", "reach the end")
    assert bolt.atoms == ("at_blue", "at_end", "at_red")
    assert [t.translator for t in bolt.translations] == ["sequence", "sequence"]
    episode = run_trace(bolt, [{"at_red"}, set(), {"at_blue"}, {"at_end"}], end=None)
    assert [r[0] for r in episode.rewards] == [0.0, 0.0, 1.0, 0.5]


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"name": "b"}, "bolt 'b' (bolt.specs[0]): give either a sentence (English) or a formula"),
        ({"name": "b", "formula": "F a", "colour": "red"}, "unknown keys ['colour']"),
        ({"name": "b", "formula": "F at_rd"}, "unknown fluent 'at_rd'"),
        ({"name": "b", "formula": "F(at_red"}, "bolt 'b' (bolt.specs[0]): formula 'F(at_red'"),
        ({"name": "b", "formulas": ["F at_red", "F at_end"], "reward": [1, 2, 3]}, "2 rules but 3 rewards"),
        ({"name": "b", "sentence": "visit the red cell, then the moon"}, "'moon' names nothing"),
        ({"name": "b", "sentence": "reach red", "reading": 1}, "reading 1 asked, but 'reach red' has 1"),
        ({"name": "b", "formula": "F at_red", "plugin": "nope"}, "no plugin named 'nope' in group"),
        ({"name": "not an identifier", "formula": "F at_red"}, "'name' must be an identifier"),
        ("F at_red", "bolt.specs[0] must be a mapping"),
    ],
)
def test_a_bad_spec_is_one_message_naming_it(spec, message) -> None:
    with pytest.raises(BoltError) as err:
        build_bolts({"specs": [spec]}, corridor())
    assert message in str(err.value)


def test_the_translators_own_error_is_kept_as_its_cause_in_the_message() -> None:
    with pytest.raises(BoltError, match="the moon") as err:
        build_bolts({"specs": [{"name": "b", "sentence": "visit the red cell, then the moon"}]}, corridor())
    assert not isinstance(err.value, TranslationError)


def test_two_bolts_may_not_share_a_name() -> None:
    specs = [{"name": "b", "formula": "F at_red"}, {"name": "b", "formula": "F at_end"}]
    with pytest.raises(BoltError, match="two bolts are named 'b'"):
        build_bolts({"specs": specs}, corridor())


def test_observed_specs_pay_nothing_and_may_not_say_otherwise() -> None:
    (spec,) = observed([{"name": "seen", "formula": "F at_end"}])
    (bolt,) = build_bolts({"reward_mode": "shaping", "reward": 5.0, "specs": [spec]}, corridor())
    assert bolt.mode == "on_accept" and [r.reward for r in bolt.rules] == [0.0]
    assert run_trace(bolt, [{"at_end"}]).returns == (0.0,)
    with pytest.raises(BoltError, match="an observed bolt pays nothing"):
        observed([{"name": "x", "formula": "F at_end", "reward": 1}])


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
