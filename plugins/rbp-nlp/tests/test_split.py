"""The held-out split of the CleanUp evaluation: fixed, seeded, and by colour-free sentence template."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "nl2ltl_to_eval.py"


def _script():
    spec = importlib.util.spec_from_file_location("nl2ltl_to_eval", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_colour_variants_fall_on_the_same_side():
    split = _script()
    assert split.template("Go to the  RED room") == "go to the COLOUR room"
    for sentence in ("go to the red room then the blue room", "move into the green area"):
        sides = {split.held_out(sentence.replace("red", c).replace("green", c)) for c in ("pink", "yellow")}
        assert len(sides) == 1


def test_the_cleanup_split_is_the_documented_one(tmp_path, cleanup):
    split = _script()
    parts = {}
    for name in ("dev", "heldout", "all"):
        out = tmp_path / f"{name}.jsonl"
        split.main([str(cleanup), "--out", str(out), "--split", name])
        parts[name] = [json.loads(line) for line in out.read_text().splitlines()]
    assert (len(parts["dev"]), len(parts["heldout"]), len(parts["all"])) == (647, 210, 857)
    assert {r["id"] for r in parts["dev"]} | {r["id"] for r in parts["heldout"]} == {
        r["id"] for r in parts["all"]
    }
    assert not {split.template(r["nl"]) for r in parts["dev"]} & {
        split.template(r["nl"]) for r in parts["heldout"]
    }
