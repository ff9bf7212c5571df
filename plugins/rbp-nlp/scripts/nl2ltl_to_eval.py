"""Turn a ``../shared/data/nl2ltl`` file into an ``rbp eval`` data set (gold in the logic core's syntax).

Each row keeps ``nl``, takes ``ltl`` from the file's ``ltl_std`` and gets a ``category``: the gold's shape
with its atoms abstracted (``F (A & F B)``, ``F A & G !B``, ...), so that the report breaks accuracy down by
temporal pattern.

``--split dev|heldout`` keeps one part of a fixed, seeded held-out split (``--split all``, the default, keeps
every row). The split is by *sentence template*: a sentence with its colour words replaced by one
placeholder, because the CleanUp set repeats many commands with the rooms' colours swapped (857 rows, 592
distinct sentences, 484 distinct templates); a template and all its colour variants fall on the same side.
A template is held out when the first 8 hex digits of ``sha256(SEED + template)`` are below
``HELD_OUT_FRACTION`` of 2**32. Rules are developed on the dev part only; the held-out part is measured, not
read (``--max-failures 0``).

    python plugins/rbp-nlp/scripts/nl2ltl_to_eval.py ../shared/data/nl2ltl/gopalan18_cleanup_human.jsonl \
        --out /tmp/cleanup.jsonl [--split dev|heldout]
    rbp eval --translator nlp --dataset /tmp/cleanup.jsonl [--vocabulary VOCABULARY.json]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
from pathlib import Path

SEED = "rbp-nlp held-out split v1|"
HELD_OUT_FRACTION = 0.30
COLOUR_WORDS = re.compile(
    r"\b(red|blue|green|yellow|purple|violet|pink|orange|black|white|grey|gray|brown)\b"
)


def template(sentence: str) -> str:
    """The sentence lower-cased, whitespace collapsed, every colour word replaced by ``COLOUR``."""
    return COLOUR_WORDS.sub("COLOUR", " ".join(sentence.lower().split()))


def held_out(sentence: str) -> bool:
    """Whether a sentence belongs to the held-out part (deterministic: a hash of its template)."""
    digest = hashlib.sha256((SEED + template(sentence)).encode()).hexdigest()
    return int(digest[:8], 16) < HELD_OUT_FRACTION * 2**32


def shape(formula: str, atoms: list[str]) -> str:
    names = {}
    for atom in sorted(atoms, key=formula.find):
        names.setdefault(atom, "ABCDEFGH"[len(names)])
    out = re.sub(r"[a-z][a-z0-9_]*", lambda m: names.get(m.group(0), m.group(0)), formula)
    return out + (" [object moved]" if any("_with_" in a for a in atoms) else "")


def convert(path: Path, split: str = "all") -> list[dict]:
    rows = []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        row = json.loads(line)
        if split != "all" and held_out(row["nl"]) != (split == "heldout"):
            continue
        rows.append(
            {
                "nl": row["nl"],
                "ltl": row["ltl_std"],
                "category": shape(row["ltl_std"], row["atoms"]),
                "source": row.get("source", ""),
                "id": number,
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dataset", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--split", choices=("all", "dev", "heldout"), default="all")
    args = ap.parse_args(argv)
    rows = convert(args.dataset, args.split)
    args.out.write_text("".join(json.dumps(r) + "\n" for r in rows))
    print(f"wrote {len(rows)} examples ({args.split}) to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
