"""scripts/crd_plans.py: descriptor instructions planned and executed on BabyAI levels their referents fit."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "crd_plans.py"


def test_gold_descriptor_formulas_are_executed_on_levels_where_they_resolve(tmp_path):
    data = tmp_path / "crd.jsonl"
    rows = [
        {
            "nl": "pick up the ball on the right of the blue box",
            "ltl": "F picked_up[ball::isrightof(blue_box)]",
        },
        {"nl": "go to the ball between the two boxes", "ltl": "F at[ball::isbetween(box,box)]"},
        {
            "nl": "go to the key ahead of and behind you",
            "ltl": "F at[key::isinfrontof(agent)::isbehind(agent)]",
        },
    ]
    data.write_text("".join(json.dumps(r) + "\n" for r in rows))
    args = ["--dataset", str(data), "--gold", "--levels", "1", "--search-seeds", "12", "--json"]
    out = subprocess.run(
        [sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=600, check=True
    )
    result = json.loads(out.stdout)
    first, second, never = result["rows"]
    for row in (first, second):
        (level,) = row["levels"]
        assert level["status"] == "done" and level["satisfied"] and level["steps"] > 0, row
    assert never["levels"] == []  # no key is both ahead of the agent and behind it
    assert result["summary"] | {"median_seconds": None} == {
        "instructions": 3, "translated_right": 3, "with_levels": 2, "levels": 2, "planned": 2, "satisfied": 2,
        "median_seconds": None, "level": "BabyAI-GoTo-v0", "source": "gold",
    }  # fmt: skip
