"""Translators on BabyAI missions of every level: accuracy (DFA equivalence) and latency per sentence.

    .venv/bin/python benchmarks/bench_translators.py [--seeds 20] [--repeats 5] [--translators cfg,lambda]

The data set is ``rbp_babyai.dataset.build`` over every registered BabyAI level (a level's repeated missions
kept once). For each translator it runs the harness once
(``rbplatform.translator_eval.evaluate_translator``: accuracy, untranslatable sentences) and then times
``translate`` on every sentence ``--repeats`` times, one sentence after another in this process, after
one warm-up pass; the per-sentence latency is the median over the
repeats. As a reference measured in the same run it times ``rbplatform.logic.parse`` of each gold formula
(what reading the answer alone costs). It prints a markdown table and writes the raw numbers to
``benchmarks/results/bench_translators.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "bench_translators.json"


def _time_each(fn, items, repeats: int) -> list[float]:
    """Median seconds of ``fn(item)`` per item over ``repeats`` passes (after one untimed pass)."""
    for item in items:
        fn(item)
    runs = []
    for _ in range(repeats):
        times = []
        for item in items:
            t0 = time.perf_counter()
            fn(item)
            times.append(time.perf_counter() - t0)
        runs.append(times)
    return [statistics.median(r[i] for r in runs) for i in range(len(items))]


def _summary(seconds: list[float]) -> dict[str, float]:
    ms = sorted(s * 1e3 for s in seconds)
    return {
        "median_ms": statistics.median(ms),
        "p95_ms": ms[min(len(ms) - 1, int(0.95 * len(ms)))],
        "max_ms": ms[-1],
        "sentences_per_second": len(ms) / (sum(ms) / 1e3),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--translators", default="cfg")
    args = parser.parse_args(argv)

    import torch

    torch.set_num_threads(1)
    from rbp_babyai.dataset import babyai_levels, build
    from rbplatform import plugins
    from rbplatform.errors import RbpError
    from rbplatform.logic import parse
    from rbplatform.translator_eval import Example, evaluate_translator

    rows = build(babyai_levels(), args.seeds)
    examples = [Example(r["nl"], r["ltl"], r["category"], i + 1) for i, r in enumerate(rows)]
    vocab = plugins.load("fluents", "babyai").vocabulary()
    golds = [e.ltl for e in examples]
    sentences = [e.nl for e in examples]
    reference = _summary(_time_each(parse, golds, args.repeats))
    out = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}",
        "examples": len(examples),
        "levels": len({e.category for e in examples}),
        "seeds": args.seeds,
        "reference_logic_parse": reference,
        "translators": {},
    }
    for name in args.translators.split(","):
        try:
            translator = plugins.load("translators", name)()
        except RbpError as exc:
            print(f"skipping {name}: {exc}", file=sys.stderr)
            continue
        report = evaluate_translator(translator, examples, vocab, dataset="BabyAI missions")

        def once(text, translator=translator):
            with contextlib.suppress(RbpError):
                translator.translate(text, vocab)

        latency = _summary(_time_each(once, sentences, args.repeats))
        out["translators"][name] = {
            "accuracy": report.accuracy,
            "correct": report.correct,
            "untranslatable": sum(o.error is not None for o in report.outcomes),
            **latency,
            "median_ratio_to_logic_parse": latency["median_ms"] / reference["median_ms"],
        }

    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=2) + "\n")
    print(f"{out['examples']} missions from {out['levels']} levels x {args.seeds} seeds; {out['machine']}")
    print("| translator | accuracy | median ms | p95 ms | max ms | sentences/s | median / logic.parse |")
    print("|---|---|---|---|---|---|---|")
    for name, r in out["translators"].items():
        accuracy = f"{r['correct']}/{out['examples']} ({100 * r['accuracy']:.1f}%)"
        print(
            f"| {name} | {accuracy} | {r['median_ms']:.3f} | {r['p95_ms']:.3f} | {r['max_ms']:.3f} "
            f"| {r['sentences_per_second']:.0f} | {r['median_ratio_to_logic_parse']:.2f} |"
        )
    ref = reference
    print(
        f"| (reference: logic.parse of the gold) | | {ref['median_ms']:.3f} | {ref['p95_ms']:.3f} "
        f"| {ref['max_ms']:.3f} | {ref['sentences_per_second']:.0f} | 1.00 |"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
