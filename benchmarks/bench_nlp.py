"""Latency of the ``nlp`` translator after load, and its load time, against stanza's own parse.

    RBP_STANZA_DIR=../shared/models/stanza-en .venv/bin/python benchmarks/bench_nlp.py [--passes 3]

Sentences: BabyAI missions of every level (2 seeds) and 120 CleanUp World commands (when ../shared is
there). Reported per sentence: median and p95 of ``translate`` (the reference, measured in the same run, is
stanza's pipeline alone on the same text: what any stanza-based translator pays), and the ratio.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import torch

torch.set_num_threads(1)

ROOT = Path(__file__).resolve().parents[1]
CLEANUP = ROOT / ".." / "shared" / "data" / "nl2ltl" / "gopalan18_cleanup_human.jsonl"
CLEANUP_VOCABULARY = ROOT / "plugins" / "rbp-nlp" / "eval" / "cleanup_vocabulary.json"

LOAD = (
    "import time, torch; torch.set_num_threads(1); t0 = time.perf_counter(); "
    "from rbp_nlp.translator import NLPTranslator; t = NLPTranslator(); t.load(); "
    "t1 = time.perf_counter(); print(t1 - t0, t.load_seconds)"
)


def sentences() -> list[tuple[str, object]]:
    from rbp_babyai.dataset import babyai_levels, build
    from rbp_babyai.vocabulary import VOCABULARY
    from rbplatform.translator_eval import Example, dataset_vocabulary
    from rbplatform.vocabulary import Vocabulary

    out: list[tuple[str, object]] = [(r["nl"], VOCABULARY) for r in build(babyai_levels(), seeds=2)]
    if CLEANUP.is_file():
        rows = [json.loads(x) for x in CLEANUP.read_text().splitlines() if x.strip()][::7]
        vocab = (
            Vocabulary.from_file(CLEANUP_VOCABULARY)
            if CLEANUP_VOCABULARY.is_file()
            else dataset_vocabulary([Example(r["nl"], r["ltl_std"]) for r in rows])
        )
        out += [(r["nl"], vocab) for r in rows]
    return out


def percentile(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--passes", type=int, default=3)
    args = ap.parse_args()
    loads = [
        tuple(
            map(
                float,
                subprocess.run(
                    [sys.executable, "-c", LOAD], capture_output=True, text=True, check=True
                ).stdout.split(),
            )
        )
        for _ in range(3)
    ]
    from rbp_nlp.translator import NLPTranslator
    from rbplatform.translate import TranslationError

    t = NLPTranslator()
    pipeline = t.load().pipeline
    items = sentences()
    t.translate(items[0][0], items[0][1])  # warm-up
    ours: list[float] = []
    ref: list[float] = []
    for _ in range(args.passes):
        for text, vocab in items:
            s = time.perf_counter()
            pipeline(text)
            ref.append(time.perf_counter() - s)
            s = time.perf_counter()
            with contextlib.suppress(TranslationError):
                t.translate(text, vocab)
            ours.append(time.perf_counter() - s)
    med, p95 = statistics.median(ours) * 1e3, percentile(ours, 0.95) * 1e3
    rmed = statistics.median(ref) * 1e3
    print(f"sentences: {len(items)} x {args.passes} passes")
    print(
        f"load, fresh process (import + models): median {statistics.median(x[0] for x in loads):.2f} s; "
        f"models alone {statistics.median(x[1] for x in loads):.2f} s"
    )
    print(f"translate: median {med:.1f} ms, p95 {p95:.1f} ms, max {max(ours) * 1e3:.1f} ms")
    print(f"reference (stanza pipeline alone): median {rmed:.1f} ms; ratio {med / rmed:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
