"""``rbp eval`` on the hand-written bolt sentences (a set the Baby Language grammar mostly cannot parse)."""

import json
from pathlib import Path

from rbplatform.cli import main
from rbplatform.logic import parse
from rbplatform.translator_eval import load_dataset

BOLTS = Path(__file__).parents[2] / "data" / "eval" / "bolt_sentences.jsonl"

# the bolt sentences that are also Baby Language sentences
BABY_LANGUAGE = {
    "go to the red ball",
    "open the purple door, then open the red door",
    "pick up a ball and go to a box, then open a door",
    "put the red ball next to the blue key after you open a door",
    "pick up a key and open a door",
}


def test_bolt_sentences_are_valid():
    from rbp_babyai.vocabulary import VOCABULARY

    examples = load_dataset(BOLTS)
    assert len(examples) >= 20
    must = {
        "go to a box and immediately open it",
        "pick up a key and keep it until you reach a box, then drop it",
        "go to a grey ball and then reach a grey key",
        "go to a grey ball and reach a grey key",
    }
    assert must <= {e.nl for e in examples}
    for ex in examples:
        VOCABULARY.check(parse(ex.ltl).atoms)
        for alt in ex.fields.get("alternatives", ()):
            assert parse(alt) is not parse(ex.ltl)


def test_eval_json(capsys):
    assert main(["eval", "--translator", "cfg", "--dataset", str(BOLTS), "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["translator"] == "cfg" and report["total"] == len(load_dataset(BOLTS))
    assert report["correct"] == len(BABY_LANGUAGE)
    assert report["categories"]["baby-language"] == {
        "total": 4,
        "correct": 4,
        "accuracy": 1.0,
        "answered": 4,
        "precision": 1.0,
    }
    failed = {f["nl"] for f in report["failures"]}
    assert failed.isdisjoint(BABY_LANGUAGE)
    assert all("error" in f for f in report["failures"])  # cfg refuses what it cannot parse; never guesses
    immediately = next(f for f in report["failures"] if f["nl"] == "go to a box and immediately open it")
    assert immediately["error"].startswith("'immediately' is not a word of the Baby Language")


def test_eval_text_and_min_accuracy(capsys):
    assert main(["eval", "--translator", "cfg", "--dataset", str(BOLTS), "--min-accuracy", "0.9"]) == 1
    out = capsys.readouterr().out.splitlines()
    n = len(load_dataset(BOLTS))
    assert out[0] == (
        f"translator cfg on {BOLTS}: {len(BABY_LANGUAGE)}/{n} correct "
        f"({100 * len(BABY_LANGUAGE) / n:.1f}%), {n - len(BABY_LANGUAGE)} untranslatable"
    )
    answered = len(BABY_LANGUAGE)  # cfg refuses what is not Baby Language, and is right on the rest
    assert (
        out[1] == f"answered {answered}/{n} (coverage {100 * answered / n:.1f}%), of which {answered} right "
        "(precision 100.0%)"
    )
    assert out[2].startswith("speed: ")
    assert "per category:" in out


def test_eval_with_a_vocabulary_file(tmp_path, capsys):
    data = tmp_path / "set.jsonl"
    data.write_text(json.dumps({"nl": "go to the red ball", "ltl": "F goal"}) + "\n")
    vocab = tmp_path / "vocab.json"
    vocab.write_text(json.dumps({"goal": "at red ball"}))
    args = ["eval", "--translator", "cfg", "--dataset", str(data), "--format", "json"]
    assert main([*args, "--vocabulary", str(vocab)]) == 0
    assert json.loads(capsys.readouterr().out)["accuracy"] == 1.0
    assert main(args) == 0  # without the file, "goal" is the only proposition and nothing names the ball
    assert "has no proposition 'at_red_ball'" in json.loads(capsys.readouterr().out)["failures"][0]["error"]


def test_eval_with_a_fluents_plugin_vocabulary(tmp_path, capsys):
    data = tmp_path / "set.jsonl"
    data.write_text(json.dumps({"nl": "go to the red ball", "ltl": "F at_red_ball"}) + "\n")
    args = ["eval", "--translator", "cfg", "--dataset", str(data), "--format", "json", "--fluents", "babyai"]
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["accuracy"] == 1.0
    assert main([*args[:-2], "--fluents", "nope"]) == 2
    assert "no plugin named 'nope' in group 'rbplatform.fluents'" in capsys.readouterr().err


def test_eval_errors(tmp_path, capsys):
    assert main(["eval", "--translator", "cfg", "--dataset", str(tmp_path / "none.jsonl")]) == 2
    assert "cannot read data set" in capsys.readouterr().err
    assert main(["eval", "--translator", "cfg", "--dataset", str(BOLTS), "--min-accuracy", "2"]) == 2
    assert "--min-accuracy must be between 0 and 1" in capsys.readouterr().err
