"""A CI-sized evaluation through the harness: BabyAI missions of every level, and a fixed CleanUp sample."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rbplatform.translator_eval import Example, evaluate_translator


def test_babyai_missions_of_every_level(translator, babyai):
    from rbp_babyai.dataset import babyai_levels, build

    rows = build(babyai_levels(), seeds=2)
    examples = [Example(r["nl"], r["ltl"], r["category"]) for r in rows]
    report = evaluate_translator(translator, examples, babyai, dataset="babyai x 2 seeds")
    assert len({e.category for e in examples}) == len(babyai_levels())
    failures = [(o.example.nl, o.formula or o.error) for o in report.failures]
    assert report.accuracy == 1.0, failures


def test_bolt_sentences_that_name_babyai_fluents(translator, babyai):
    bolt = Path(__file__).resolve().parents[3] / "data" / "eval" / "bolt_sentences.jsonl"
    if not bolt.is_file():
        pytest.skip("data/eval/bolt_sentences.jsonl is not there")
    rows = [json.loads(line) for line in bolt.read_text().splitlines() if line.strip()]
    examples = [Example(r["nl"], r["ltl"], r.get("category", "")) for r in rows]
    report = evaluate_translator(translator, examples, babyai)
    assert report.accuracy == 1.0, [(o.example.nl, o.formula or o.error) for o in report.failures]


CLEANUP_VOCABULARY = Path(__file__).resolve().parents[1] / "eval" / "cleanup_vocabulary.json"


def test_cleanup_world_sample(translator, cleanup):
    from rbplatform.vocabulary import Vocabulary

    rows = [json.loads(line) for line in cleanup.read_text().splitlines() if line.strip()]
    sample = rows[::12]  # 72 human-written commands, every gold pattern; no training on any of them
    examples = [Example(r["nl"], r["ltl_std"]) for r in sample]
    report = evaluate_translator(translator, examples, Vocabulary.from_file(CLEANUP_VOCABULARY))
    # 69/72 when written (the full set's numbers, the held-out split and the failure analysis:
    # docs/translators-nlp.md)
    assert report.accuracy >= 0.9, [(o.example.nl, o.formula or o.error) for o in report.failures]
