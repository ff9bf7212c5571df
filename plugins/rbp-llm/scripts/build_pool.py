"""Build the shipped example pool ``rbp_llm/data/babyai_pool.jsonl`` (described in ``rbp_llm/data/POOL.md``).

BabyAI rows: every registered level is reset with seeds ``FIRST_SEED .. FIRST_SEED + SEEDS - 1`` (10000
and up), and its mission is paired with its gold meaning under minigrid's verifier (``rbp_babyai.dataset``).
Translator evaluations draw missions from seeds ``0 .. N-1`` (``python -m rbp_babyai.dataset --seeds N``), so
with N <= 10000 no pool row comes from an evaluation episode. Distinct seeds can still give the same sentence
("go to the red ball"); :meth:`rbp_llm.examples.ExamplePool.nearest` never returns an example whose text is
the query's, so a sentence never retrieves itself.

To keep the pool small, missions are grouped by template (colours and object types abstracted away) and at
most ``PER_TEMPLATE`` of each are kept, preferring different levels; every level keeps at least one mission.

A level none of whose sentences is new (all already kept from other levels) is named in the ``source`` of
the row with its sentence.

Bolt rows: the English bolt sentences of ``docs/`` and ``conf/bolt/``, with their gold; each is checked here
against the ``lambda`` translator (its sentence, or the paraphrase given, must translate to a formula
DFA-equivalent to the gold).

    .venv/bin/python plugins/rbp-llm/scripts/build_pool.py     # rewrites rbp_llm/data/babyai_pool.jsonl
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections import Counter, defaultdict
from pathlib import Path

FIRST_SEED = 10000
SEEDS = 60
PER_TEMPLATE = 2
OUT = Path(__file__).resolve().parents[1] / "rbp_llm" / "data" / "babyai_pool.jsonl"

# (sentence, gold, where the project uses it, a paraphrase the lambda translator parses, or None)
BOLTS = [
    ("go to a box and immediately open it", "F(at_box & X opened_box)", "conf/bolt/open_box.yaml", None),
    (
        "pick up a key and keep it until you reach a box, then drop it",
        "F(picked_up_key & (carrying_key U (at_box & F !carrying_key)))",
        "conf/bolt/pick_place.yaml",
        None,
    ),
    (
        "whenever you face a box, open it at once",
        "G(at_box -> X opened_box)",
        "docs/bolts.md",
        "whenever you go to a box, immediately open it",
    ),
    (
        "go to a grey ball and reach a grey key",
        "F at_grey_ball & F at_grey_key",
        "conf/bolt/ambiguity_nonseq.yaml",
        None,
    ),
    (
        "go to a grey ball and then reach a grey key",
        "F(at_grey_ball & F at_grey_key)",
        "docs/translators.md",
        None,
    ),
    ("pick up a key, then go to a box", "F(picked_up_key & F at_box)", "docs/training.md", None),
    ("open the red door, then go to a ball", "F(opened_red_door & F at_ball)", "docs/translators.md", None),
    ("go to the red door, then pick up a ball", "F(at_red_door & F picked_up_ball)", "docs/fluents.md", None),
    (
        "pick up the key and open the door, then put a ball next to the box",
        "F(picked_up_key & X F put_ball_next_to_box) & F(opened_door & X F put_ball_next_to_box)",
        "docs/fluents.md",
        None,
    ),
    (
        "pick up a ball and go to a box, then open a door",
        "F(picked_up_ball & F opened_door) & F(at_box & F opened_door)",
        "docs/translators.md",
        None,
    ),
]

_COLOURS = r"\b(red|green|blue|purple|yellow|grey)\b"
_TYPES = r"\b(ball|box|key|door|object)\b"


def template(nl: str) -> str:
    """The sentence with its colours and object types abstracted: the unit the pool samples by."""
    return re.sub(_TYPES, "<T>", re.sub(_COLOURS, "<C>", nl))


def babyai_rows(first_seed: int, seeds: int, per_template: int) -> list[dict]:
    """A few missions of each template, every level represented, sorted by id."""
    from rbp_babyai.dataset import babyai_levels, build

    levels = babyai_levels()
    raw = build(levels, seeds, first_seed)
    golds: defaultdict[str, set[str]] = defaultdict(set)
    for row in raw:
        golds[row["nl"]].add(row["ltl"])
    if clash := {nl: g for nl, g in golds.items() if len(g) > 1}:
        raise SystemExit(f"one sentence, several golds across levels: {clash}")
    kept: dict[str, dict] = {}
    count: Counter[str] = Counter()
    levels_of: defaultdict[str, set[str]] = defaultdict(set)
    texts: set[str] = set()
    for prefer_new_level in (True, False):
        for row in raw:
            t = template(row["nl"])
            if row["nl"] in texts or count[t] >= per_template:
                continue
            if prefer_new_level and row["level"] in levels_of[t]:
                continue
            count[t] += 1
            levels_of[t].add(row["level"])
            texts.add(row["nl"])
            kept[_id(row)] = row
    also: defaultdict[str, list[str]] = defaultdict(list)  # text -> other levels it stands for
    for level in levels:  # a level whose templates were all taken by earlier levels keeps one more mission
        if not any(r["level"] == level for r in kept.values()):
            mine = [r for r in raw if r["level"] == level]
            new = [r for r in mine if r["nl"] not in texts]
            if new:
                kept[_id(new[0])] = new[0]
                texts.add(new[0]["nl"])
            else:
                also[mine[0]["nl"]].append(f"{level} seed {mine[0]['seed']}")
    return [
        {"id": i, "nl": r["nl"], "ltl": r["ltl"], "source": _source(r, also[r["nl"]])}
        for i, r in sorted(kept.items())
    ]


def _source(row: dict, also: list[str]) -> str:
    return f"minigrid {row['level']} seed {row['seed']}" + "".join(f"; also {a}" for a in also)


def _id(row: dict) -> str:
    return f"babyai-{row['level'].removeprefix('BabyAI-')}-{row['seed']}"


def bolt_rows() -> list[dict]:
    """The documented bolt sentences, each checked against the lambda translator."""
    from rbplatform import plugins
    from rbplatform.logic import equivalent, parse

    vocab = plugins.load("fluents", "babyai").vocabulary()
    translator = plugins.load("translators", "lambda")()
    rows = []
    for n, (nl, ltl, where, paraphrase) in enumerate(BOLTS, 1):
        got = translator.translate(paraphrase or nl, vocab).formula
        if not equivalent(got, parse(ltl)):
            raise SystemExit(f"bolt {nl!r}: the lambda translator reads {got}, not the gold {ltl}")
        rows.append({"id": f"bolt-{n}", "nl": nl, "ltl": ltl, "source": f"bolt sentence of {where}"})
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--first-seed", type=int, default=FIRST_SEED)
    parser.add_argument("--seeds", type=int, default=SEEDS)
    parser.add_argument("--per-template", type=int, default=PER_TEMPLATE)
    args = parser.parse_args(argv)
    rows = babyai_rows(args.first_seed, args.seeds, args.per_template) + bolt_rows()
    with args.out.open("w") as f:
        for row in rows:
            f.write(json.dumps(row) + "\n")
    levels = set(re.findall(r"BabyAI-[\w-]+", " ".join(r["source"] for r in rows)))
    print(f"wrote {len(rows)} examples ({len(levels)} levels, {len(BOLTS)} bolt sentences) to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
