"""The translator interface: registered plugins, Translation, TranslationError."""

import pytest

from rbplatform import plugins
from rbplatform.logic import parse
from rbplatform.translate import Reading, Translation, TranslationError, Translator


def test_cfg_is_a_registered_translator():
    assert "cfg" in plugins.names("translators")
    info = plugins.describe("translators", "cfg")
    assert info.distribution == "rbp-cfg"
    translator = plugins.load("translators", "cfg")()
    assert isinstance(translator, Translator) and translator.name == "cfg"


def test_cfg_with_the_babyai_fluents_vocabulary():
    vocab = plugins.load("fluents", "babyai").vocabulary()
    t = plugins.load("translators", "cfg")().translate("open the red door, then go to a ball", vocab)
    assert t.formula is parse("F (opened_red_door & F at_ball)")
    vocab.check(t.atoms)  # the BabyAI fluents plugin can ground every atom


def test_translation_json_form():
    f, g = parse("F a & F b"), parse("F (a & F b)")
    t = Translation("do a and b", (Reading(f, 0.6, ("x",)), Reading(g, 0.4)), "demo", {"note": 1})
    assert t.ambiguous and t.formula is f and t.derivation == ("x",)
    assert t.as_dict() == {
        "text": "do a and b",
        "formula": str(f),
        "atoms": ["a", "b"],
        "readings": [{"formula": str(f), "score": 0.6}, {"formula": str(g), "score": 0.4}],
        "translator": "demo",
        "derivation": ["x"],
        "note": 1,
    }
    with pytest.raises(ValueError, match="at least one reading"):
        Translation("x", (), "demo")


def test_translation_error_rendering():
    exc = TranslationError("'fetch' is not a word", "fetch the ball", (0, 5))
    assert exc.word == "fetch"
    assert str(exc) == "'fetch' is not a word (column 1, 'fetch')\n  fetch the ball\n  ^^^^^"
    assert str(TranslationError("too short", "go to", (5, 5))) == (
        "too short (column 6, at the end)\n  go to\n       ^"
    )
    assert str(TranslationError("no idea", "hm")) == "no idea\n  hm"
