"""Turn a ``../shared/data/nl2ltl`` file into an ``rbp eval`` data set (gold in the logic core's syntax).

Each row keeps ``nl``, takes ``ltl`` from the file's ``ltl_std`` and gets a ``category``: the gold's shape
with its atoms abstracted (``F (A & F B)``, ``F A & G !B``, ...), so that the report breaks accuracy down by
temporal pattern.

    python plugins/rbp-nlp/scripts/nl2ltl_to_eval.py ../shared/data/nl2ltl/gopalan18_cleanup_human.jsonl \
        --out /tmp/cleanup.jsonl
    rbp eval --translator nlp --dataset /tmp/cleanup.jsonl
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path


def shape(formula: str, atoms: list[str]) -> str:
    names = {}
    for atom in sorted(atoms, key=formula.find):
        names.setdefault(atom, "ABCDEFGH"[len(names)])
    out = re.sub(r"[a-z][a-z0-9_]*", lambda m: names.get(m.group(0), m.group(0)), formula)
    return out + (" [object moved]" if any("_with_" in a for a in atoms) else "")


def convert(path: Path) -> list[dict]:
    rows = []
    for line in path.read_text().splitlines():
        if line.strip():
            row = json.loads(line)
            rows.append(
                {
                    "nl": row["nl"],
                    "ltl": row["ltl_std"],
                    "category": shape(row["ltl_std"], row["atoms"]),
                    "source": row.get("source", ""),
                }
            )
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dataset", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    rows = convert(args.dataset)
    args.out.write_text("".join(json.dumps(r) + "\n" for r in rows))
    print(f"wrote {len(rows)} examples to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
