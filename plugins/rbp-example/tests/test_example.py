"""The template plugin works end to end through the registry, like any third-party plugin."""

from __future__ import annotations

import functools

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from rbplatform import plugins
from rbplatform.errors import BoltError
from rbplatform.translate import TranslationError
from rbplatform.vocabulary import UnknownAtomError


def test_env_specs_and_episode() -> None:
    make = plugins.load("envs", "corridor")
    fluents = plugins.load("fluents", "corridor")
    env = make("corridor-4", num_envs=3, seed=0, fluents=functools.partial(fluents, ["at_red", "at_end"]))
    check_env_specs(env)
    td = env.reset()
    assert td["fluents"].tolist() == [[True, False]] * 3  # cell 0 is red
    td["action"] = torch.tensor([1, 1, 0])
    out = env.step(td)["next"]
    assert out["position"].tolist() == [1, 1, 0]
    assert out["fluents"].tolist() == [[False, False], [False, False], [True, False]]
    for _ in range(2):
        td = out.clone()
        td["action"] = torch.tensor([1, 1, 0])
        out = env.step(td)["next"]
    assert out["done"].squeeze(-1).tolist() == [True, True, False]
    assert out["reward"].squeeze(-1).tolist() == [1.0, 1.0, 0.0]
    assert out["fluents"][:, 1].tolist() == [True, True, False]


def test_partial_reset_restarts_only_the_masked_corridors() -> None:
    env = plugins.load("envs", "corridor")("corridor-4", num_envs=2)
    td = env.reset()
    for _ in range(2):
        td["action"] = torch.tensor([1, 1])
        td = env.step(td)["next"]
    td = env.reset(td.set("_reset", torch.tensor([[True], [False]])))
    assert td["position"].tolist() == [0, 2]
    td["action"] = torch.tensor([1, 1])  # the kept corridor goes on from cell 2: it reaches the end
    out = env.step(td)["next"]
    assert out["position"].tolist() == [1, 3] and out["done"].squeeze(-1).tolist() == [False, True]


def test_unknown_fluent_suggests_the_nearest() -> None:
    with pytest.raises(UnknownAtomError, match=r"unknown fluent 'at_rd'.*did you mean at_red"):
        plugins.load("fluents", "corridor")(["at_rd"])


def test_sequence_translator() -> None:
    translator = plugins.load("translators", "sequence")()
    vocabulary = plugins.load("fluents", "corridor").vocabulary()
    translation = translator.translate("visit the red cell, then the blue cell", vocabulary)
    assert str(translation.formula) == str(translator.translate("reach red then blue", vocabulary).formula)
    assert translation.atoms == ["at_blue", "at_red"]
    with pytest.raises(TranslationError) as err:
        translator.translate("visit the red cell, then the moon", vocabulary)
    assert err.value.word == "moon"


def test_the_tour_bolt_plugin_is_selected_by_configuration() -> None:
    """A spec's ``plugin`` (or ``bolt.plugin``) picks an ``rbplatform.bolts`` entry point: this one."""
    from rbplatform.bolt_specs import BoltContext, build_bolts
    from rbplatform.bolt_tables import run_trace

    config = {
        "plugin": "tour",
        "reward_mode": "on_accept",
        "specs": [{"name": "t", "visit": ["blue", "red"]}],
    }
    (bolt,) = build_bolts(config, BoltContext("corridor"))
    assert bolt.name == "t" and bolt.mode == "on_accept" and bolt.atoms == ("at_blue", "at_red")
    assert run_trace(bolt, [{"at_red"}, {"at_blue"}, set(), {"at_red"}]).returns == (1.0,)
    assert run_trace(bolt, [{"at_red"}, {"at_blue"}]).returns == (0.0,)
    with pytest.raises(BoltError, match=r"bolt 't' \(bolt.specs\[0\]\): visit must be a non-empty list"):
        build_bolts({"specs": [{"name": "t", "plugin": "tour", "visit": "red"}]}, BoltContext("corridor"))
