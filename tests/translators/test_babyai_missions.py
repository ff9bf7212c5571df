"""The harness on missions of EVERY BabyAI level: generated, translated by cfg, checked by DFA equivalence."""

import json

import pytest

from rbp_babyai import dataset
from rbplatform import plugins
from rbplatform.cli import main
from rbplatform.logic import parse
from rbplatform.translate import Reading, Translation
from rbplatform.translator_eval import Example, evaluate_translator, load_dataset

SEEDS = 10


@pytest.fixture(scope="module")
def missions(tmp_path_factory):
    """A data set of every level x SEEDS seeds, written by the generator's command line."""
    path = tmp_path_factory.mktemp("eval") / "babyai.jsonl"
    assert dataset.main(["--out", str(path), "--seeds", str(SEEDS)]) == 0
    return path


def test_generator_covers_every_level(missions):
    rows = [json.loads(line) for line in missions.read_text().splitlines()]
    levels = dataset.babyai_levels()
    assert len(levels) >= 90  # minigrid 3.x ships 96
    assert {r["category"] for r in rows} == set(levels)
    for r in rows:
        assert r["level"] == r["category"] and 0 <= r["seed"] < SEEDS
        parse(r["ltl"])
    # a level's repeated missions are kept once
    assert len({(r["level"], r["nl"]) for r in rows}) == len(rows)
    # the debug levels' strict verifiers are marked; their sentences mean what they say
    strict = {r["level"] for r in rows if r.get("strict")}
    assert strict == {
        "BabyAI-OpenDoorDebug-v0",
        "BabyAI-OpenDoorsOrderN2Debug-v0",
        "BabyAI-OpenDoorsOrderN4Debug-v0",
        "BabyAI-OpenRedBlueDoorsDebug-v0",
        "BabyAI-PickupDistDebug-v0",
    }


def test_cfg_is_right_on_every_level(missions, capsys):
    assert main(["eval", "--translator", "cfg", "--dataset", str(missions), "--format", "json",
                 "--min-accuracy", "1"]) == 0  # fmt: skip
    report = json.loads(capsys.readouterr().out)
    assert report["failures"] == []
    assert report["accuracy"] == 1.0 and report["errors"] == 0
    assert set(report["categories"]) == set(dataset.babyai_levels())
    assert all(c["accuracy"] == 1.0 for c in report["categories"].values())


def test_cfg_with_the_babyai_fluents_vocabulary(missions):
    vocab = plugins.load("fluents", "babyai").vocabulary()
    report = evaluate_translator(plugins.load("translators", "cfg")(), load_dataset(missions), vocab)
    assert report.accuracy == 1.0


class BagOfGoals:
    """A naive reading: every clause eventually, no order, no verifier subtleties."""

    name = "bag"

    def __init__(self):
        self.cfg = plugins.load("translators", "cfg")()

    def translate(self, text, vocabulary):
        atoms = sorted(self.cfg.translate(text, vocabulary).formula.atoms)
        return Translation(text, (Reading(parse(" & ".join(f"F {a}" for a in atoms))),), self.name)


def test_the_harness_catches_a_naive_reading(missions):
    examples = load_dataset(missions)
    report = evaluate_translator(BagOfGoals(), examples)
    for outcome in report.outcomes:
        nl = outcome.example.nl
        naive_is_right = not any(w in nl for w in (", then ", " after you ", "put "))
        assert outcome.correct == naive_is_right, nl
        if not outcome.correct:  # the trace really separates the two
            from rbplatform.logic import evaluate as holds

            trace = [set(step) for step in outcome.trace]
            gold_accepts = holds(parse(outcome.example.ltl), trace)
            assert gold_accepts == (outcome.accepted_by == "gold")
            assert gold_accepts != holds(parse(outcome.formula), trace)
    assert 0 < report.accuracy < 1


def test_harness_on_a_hand_made_example():
    report = evaluate_translator(
        BagOfGoals(), [Example("open the red door, then go to a ball", "F (opened_red_door & F at_ball)")]
    )
    (failure,) = report.failures
    assert failure.trace == [["at_ball"], ["opened_red_door"]] and failure.accepted_by == "translation"


def test_cfg_on_random_sentences_of_bosslevels_generator():
    """BabyAI's level generator "attempts to produce every possible sentence in the baby language": draw
    many more instructions from it than the levels' seeds give (every kind, locations included)."""
    import contextlib
    import io

    import gymnasium as gym

    from rbp_babyai.semantics import instr_to_formula
    from rbplatform.translator_eval import compare

    cfg = plugins.load("translators", "cfg")()
    vocab = plugins.load("fluents", "babyai").vocabulary()
    env = gym.make("BabyAI-BossLevel-v0")
    with contextlib.redirect_stdout(io.StringIO()):
        env.reset(seed=7)
    base = env.unwrapped
    seen: set[str] = set()
    kinds = set()
    for _ in range(400):
        try:
            instr = base.rand_instr(action_kinds=base.action_kinds, instr_kinds=base.instr_kinds)
        except RecursionError:  # the generator found no object for a description; it retries the same way
            continue
        text = instr.surface(base)
        if text in seen:
            continue
        seen.add(text)
        kinds.add(type(instr).__name__)
        gold = instr_to_formula(instr)
        got = str(cfg.translate(text, vocab).formula)
        assert compare(gold, got)[0], (text, gold, got)
    assert len(seen) >= 300
    assert kinds == {
        "GoToInstr",
        "PickupInstr",
        "OpenInstr",
        "PutNextInstr",
        "AndInstr",
        "BeforeInstr",
        "AfterInstr",
    }
    assert any(" on your " in t or " in front of you" in t or " behind you" in t for t in seen)
