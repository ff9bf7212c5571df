"""Grounding clauses in a domain: object vocabularies by template, plain ones by atom id or English name."""

import pytest

from rbplatform.logic import parse
from rbplatform.translate import TranslationError
from rbplatform.vocabulary import ObjectVocabulary, Vocabulary


def test_plain_vocabulary_by_atom_id(cfg):
    vocab = Vocabulary.from_atoms(["at_red_ball", "picked_up_key"])
    assert cfg.translate("go to the red ball, then pick up a key", vocab).formula is parse(
        "F (at_red_ball & F picked_up_key)"
    )


def test_plain_vocabulary_by_english_name(cfg):
    vocab = Vocabulary.from_mapping({"goal_reached": ["at red ball", "the goal"], "got_key": "picked up key"})
    assert cfg.translate("pick up a key, then go to the red ball", vocab).formula is parse(
        "F (got_key & F goal_reached)"
    )


def test_missing_proposition_points_at_the_clause(cfg):
    vocab = Vocabulary.from_atoms(["at_red_ball", "picked_up_key"], name="my domain")
    with pytest.raises(TranslationError) as info:
        cfg.translate("pick up a key and go to the blue ball", vocab)
    exc = info.value
    assert exc.span == (18, 37) and exc.word == "go to the blue ball"
    assert (
        exc.reason
        == "my domain has no proposition 'at_blue_ball' for 'go to the blue ball'; did you mean at_red_ball?"
    )


def test_object_vocabulary_without_the_event_template(cfg):
    vocab = ObjectVocabulary(name="states only", colors=("red",), types=("ball",), templates={"at": "at_{0}"})
    assert cfg.translate("go to the red ball", vocab).formula is parse("F at_red_ball")
    with pytest.raises(TranslationError, match="states only has no proposition 'picked_up_red_ball'"):
        cfg.translate("pick up the red ball", vocab)


def test_object_vocabulary_checks_colours(cfg):
    vocab = ObjectVocabulary(
        name="red world", colors=("red",), types=("ball", "door"), templates={"at": "at_{0}"}
    )
    with pytest.raises(TranslationError, match="red world has no proposition 'at_blue_ball'"):
        cfg.translate("go to the blue ball", vocab)
