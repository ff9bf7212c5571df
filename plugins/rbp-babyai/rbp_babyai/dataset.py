"""Translator evaluation sets from minigrid's BabyAI levels, with the gold meaning of each mission.

Every registered ``BabyAI-*`` level is reset with many seeds; each mission becomes one JSON line
``{"nl", "ltl", "category", "level", "seed"}`` where ``nl`` is the level's mission string, ``ltl`` is the
meaning of the level's own instruction objects (:func:`rbp_babyai.semantics.instr_to_formula`, minigrid's
verifier semantics) and ``category`` is the level name. By default a level's repeated missions are kept once.

    python -m rbp_babyai.dataset --out data/eval/babyai_missions.jsonl --seeds 50
    rbp eval --translator cfg --dataset data/eval/babyai_missions.jsonl
"""

from __future__ import annotations

import argparse
import contextlib
import fnmatch
import io
import json
import sys
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import minigrid  # noqa: F401  (registers the BabyAI levels)

from rbplatform.errors import RbpError


def babyai_levels(pattern: str = "BabyAI-*") -> list[str]:
    """The ids of minigrid's registered BabyAI levels matching the glob ``pattern``, sorted."""
    return sorted(e for e in gym.registry if e.startswith("BabyAI-") and fnmatch.fnmatchcase(e, pattern))


def _parts(instr: Any) -> Iterator[Any]:
    yield instr
    for half in ("instr_a", "instr_b"):
        if hasattr(instr, half):
            yield from _parts(getattr(instr, half))


def sentence_meaning(instr: Any) -> tuple[str, bool]:
    """(the gold formula of the mission sentence, whether the level checks it strictly).

    A debug level's strict verifier also fails on a wrong object, which its mission does not say; the
    sentence means what the same instruction means without strictness, and the row is marked ``strict``.
    """
    from rbp_babyai.semantics import instr_to_formula

    strict = [p for p in _parts(instr) if getattr(p, "strict", False)]
    for p in strict:
        p.strict = False
    try:
        return instr_to_formula(instr), bool(strict)
    finally:
        for p in strict:
            p.strict = True


def level_missions(level: str, seeds: Iterable[int]) -> Iterator[dict[str, Any]]:
    """One example per seed of ``level`` (the level's own rejection-sampling chatter is silenced)."""
    env = gym.make(level)
    try:
        for seed in seeds:
            with contextlib.redirect_stdout(io.StringIO()):
                env.reset(seed=seed)
            base = env.unwrapped
            gold, strict = sentence_meaning(base.instrs)
            row = {"nl": base.mission, "ltl": gold, "category": level, "level": level, "seed": seed}
            if strict:
                row["strict"] = True
            yield row
    finally:
        env.close()


def build(
    levels: Sequence[str], seeds: int, first_seed: int = 0, keep_duplicates: bool = False
) -> list[dict]:
    """Examples of every level in ``levels`` over seeds ``first_seed .. first_seed + seeds - 1``."""
    rows = []
    for level in levels:
        seen: set[str] = set()
        for row in level_missions(level, range(first_seed, first_seed + seeds)):
            if keep_duplicates or row["nl"] not in seen:
                seen.add(row["nl"])
                rows.append(row)
    return rows


def write_jsonl(rows: Iterable[dict], path: str | Path) -> int:
    """Write one JSON object a line; returns how many."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = 0
    with path.open("w") as f:
        for row in rows:
            f.write(json.dumps(row) + "\n")
            n += 1
    return n


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m rbp_babyai.dataset", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--out", required=True, help="the JSONL file to write")
    parser.add_argument("--seeds", type=int, default=20, help="seeds per level (default 20)")
    parser.add_argument("--first-seed", type=int, default=0, help="the first seed (default 0)")
    parser.add_argument(
        "--levels", default="BabyAI-*", help="glob of level ids (default: every BabyAI level)"
    )
    parser.add_argument("--keep-duplicates", action="store_true", help="keep a level's repeated missions")
    args = parser.parse_args(argv)
    try:
        levels = babyai_levels(args.levels)
        if not levels:
            raise RbpError(f"no BabyAI level matches {args.levels!r}")
        if args.seeds < 1:
            raise RbpError(f"--seeds must be at least 1, got {args.seeds}")
        rows = build(levels, args.seeds, args.first_seed, args.keep_duplicates)
    except RbpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    n = write_jsonl(rows, args.out)
    print(f"wrote {n} examples from {len(levels)} levels x {args.seeds} seeds to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
