"""Instructions with composable referent descriptors, translated and then executed by the planner on real
BabyAI levels whose objects the descriptors resolve to.

For each instruction of a ``{nl, ltl}`` data set (``data/eval/crd_dev.jsonl``): the translator's formula (or,
with ``--gold``, the gold one); the first ``--levels`` seeds of ``--level`` on which every descriptor of the
formula matches some object (``BabyAIFluents.unresolved``) and the objects it names exist; on each, the
planner (``rbplatform.planning.follow``: planned on the full grid, executed through gymnasium's own step,
the level's mission ending the episode) and the formula's DFA on the fluents minigrid produced. Prints one
line per instruction and the totals: translated right, levels found, plans found, executed plans that
satisfied the formula.

    python plugins/rbp-babyai/scripts/crd_plans.py --dataset data/eval/crd_dev.jsonl [--gold] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from typing import Any

from rbp_babyai.fluents import BabyAIFluents
from rbp_babyai.planner import BabyAIEpisode
from rbp_babyai.vocabulary import VOCABULARY
from rbplatform.logic import compile_dfa, equivalent, parse
from rbplatform.planning import follow
from rbplatform.translate import TranslationError
from rbplatform.translator_eval import load_dataset


def levels_for(formula: str, level: str, wanted: int, search: int) -> list[BabyAIEpisode]:
    """The first ``wanted`` episodes among seeds ``0..search-1`` whose objects the formula's atoms name."""
    atoms = sorted(compile_dfa(formula).atoms)
    holds = BabyAIFluents.can_satisfy(atoms)
    found = []
    for seed in range(search):
        episode = BabyAIEpisode(level, seed=seed, atoms=atoms)
        if not episode.reader.unresolved() and (holds is None or holds(episode.level)):
            found.append(episode)
            if len(found) == wanted:
                break
    return found


def run(args: argparse.Namespace) -> dict[str, Any]:
    examples = load_dataset(args.dataset)
    translator = None
    if not args.gold:
        from rbplatform import plugins

        translator = plugins.build("translators", args.translator, {})
    rows = []
    for ex in examples:
        row: dict[str, Any] = {"nl": ex.nl, "gold": ex.ltl}
        formula = ex.ltl
        if translator is not None:
            try:
                formula = str(translator.translate(ex.nl, VOCABULARY).formula)
            except TranslationError as exc:
                row.update(translated=False, error=str(exc))
                rows.append(row)
                continue
        row.update(formula=formula, translated=equivalent(parse(formula), parse(ex.ltl)))
        goal = compile_dfa(formula)
        outcomes = []
        for episode in levels_for(formula, args.level, args.levels, args.search_seeds):
            ends = compile_dfa(episode.mission) if episode.mission is not None else None
            start = time.perf_counter()
            done = follow(episode, [goal], ends=ends, max_nodes=args.max_nodes, strategy=args.strategy)
            outcomes.append(
                {
                    "seed": episode.seed,
                    "status": done.status,
                    "satisfied": bool(done.satisfied and done.status == "done"),
                    "steps": len(done.actions),
                    "seconds": round(time.perf_counter() - start, 3),
                }
            )
        row["levels"] = outcomes
        rows.append(row)
        if not args.json:
            marks = " ".join(f"{o['seed']}:{'ok' if o['satisfied'] else o['status']}" for o in outcomes)
            print(f"{'✓' if row['translated'] else '✗'} {ex.nl}  [{marks or 'no level'}]", flush=True)
    levels = [o for r in rows for o in r.get("levels", [])]
    summary = {
        "instructions": len(rows),
        "translated_right": sum(bool(r.get("translated")) for r in rows),
        "with_levels": sum(bool(r.get("levels")) for r in rows),
        "levels": len(levels),
        "planned": sum(o["status"] == "done" for o in levels),
        "satisfied": sum(o["satisfied"] for o in levels),
        "median_seconds": round(statistics.median(o["seconds"] for o in levels), 3) if levels else None,
        "level": args.level,
        "source": "gold" if args.gold else args.translator,
    }
    return {"summary": summary, "rows": rows}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--translator", default="nlp")
    parser.add_argument("--gold", action="store_true", help="plan the gold formulas instead of translating")
    parser.add_argument("--level", default="BabyAI-GoTo-v0")
    parser.add_argument("--levels", type=int, default=2, help="levels per instruction")
    parser.add_argument("--search-seeds", type=int, default=300, help="seeds searched for such levels")
    parser.add_argument("--max-nodes", type=int, default=50_000)
    parser.add_argument("--strategy", default="progressive", choices=("bfs", "astar", "progressive"))
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    out = run(args)
    print(json.dumps(out if args.json else out["summary"], indent=None if args.json else 1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
