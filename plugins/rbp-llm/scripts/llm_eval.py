"""The LLM translator's accuracy and latency on the three evaluation sets, with a packaged model or any
endpoint: ``make llm-eval`` (docs/translators-llm.md).

    python plugins/rbp-llm/scripts/llm_eval.py [--model smollm2 | --model M.gguf | --base-url URL --name N]
        [--split heldout|dev] [--limit 100] [--samples 3] [--out llm_eval.json]

The sets, fixed before any prompt was written (``--split heldout``, the default, is only counted; failures
are read on ``--split dev``):
- ``babyai``: BabyAI missions, held-out seeds 0..19, dev seeds 100..119 (``rbp_babyai.dataset``); examples
  from the shipped ``babyai`` pool (seeds from 10000; a sentence never retrieves itself);
- ``cleanup`` and ``drone``: the held-out or dev part of ``plugins/rbp-nlp/scripts/nl2ltl_to_eval.py``'s fixed
  split of ``../shared/data/nl2ltl`` (by sentence template); examples always from the dev part (on the dev
  split that is leave-one-out: a sentence never retrieves itself).
Each set is cut to its first ``--limit`` rows after a seeded shuffle (seed 0), the same rows every run.
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
import tempfile
from pathlib import Path

from rbplatform.logic import parse

ROOT = Path(__file__).resolve().parents[3]
SHARED = ROOT.parent / "shared" / "data" / "nl2ltl"
SPLIT = ROOT / "plugins" / "rbp-nlp" / "scripts" / "nl2ltl_to_eval.py"
CLEANUP_VOCABULARY = ROOT / "plugins" / "rbp-nlp" / "eval" / "cleanup_vocabulary.json"
NL2LTL = {"cleanup": "gopalan18_cleanup_human.jsonl", "drone": "wang21_drone_planning.jsonl"}


def _rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _write(rows: list[dict], path: Path) -> Path:
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return path


def _limited(rows: list[dict], limit: int) -> list[dict]:
    rows = list(rows)
    random.Random(0).shuffle(rows)
    return rows[:limit]


def datasets(folder: Path, limit: int, split: str) -> dict[str, tuple[Path, list[str], str | None]]:
    """name -> (evaluation rows, example pools, vocabulary file or None for the BabyAI fluents)."""
    out: dict[str, tuple[Path, list[str], str | None]] = {}
    babyai = folder / "babyai_all.jsonl"
    first = "0" if split == "heldout" else "100"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "rbp_babyai.dataset",
            "--out",
            str(babyai),
            "--seeds",
            "20",
            "--first-seed",
            first,
        ],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    out["babyai"] = (_write(_limited(_rows(babyai), limit), folder / "babyai.jsonl"), ["babyai"], None)
    for name, source in NL2LTL.items():
        parts = {}
        for split in ("dev", "heldout"):
            parts[split] = folder / f"{name}_{split}.jsonl"
            subprocess.run(
                [
                    sys.executable,
                    str(SPLIT),
                    str(SHARED / source),
                    "--out",
                    str(parts[split]),
                    "--split",
                    split,
                ],
                check=True,
                stdout=subprocess.DEVNULL,
            )
        rows = _write(_limited(_rows(parts[split]), limit), folder / f"{name}.jsonl")
        vocabulary = CLEANUP_VOCABULARY
        if name != "cleanup":  # the places of the whole map: every atom of both parts, named by its words
            atoms = sorted({a for part in parts.values() for r in _rows(part) for a in parse(r["ltl"]).atoms})
            vocabulary = folder / f"{name}_vocabulary.json"
            vocabulary.write_text(json.dumps({a: a.replace("_", " ") for a in atoms}))
        out[name] = (rows, [str(parts["dev"])], str(vocabulary))
    return out


def evaluate(base_url: str, name: str, sets: dict, options: dict, failures: int = 0) -> dict[str, dict]:
    """Each set's report; ``options`` are the llm translator's (samples, k, min_agreement)."""
    from rbplatform import plugins
    from rbplatform.translator_eval import evaluate_translator, load_dataset
    from rbplatform.vocabulary import Vocabulary

    results = {}
    for set_name, (path, pools, vocabulary_file) in sets.items():
        examples = load_dataset(path)
        if vocabulary_file:
            vocabulary = Vocabulary.from_file(vocabulary_file)
        else:
            vocabulary = plugins.load("fluents", "babyai").vocabulary()
        settings = {"base_url": base_url, "model": name, "examples": pools, **options}
        translator = plugins.build("translators", "llm", settings)
        report = evaluate_translator(translator, examples, vocabulary, dataset=str(path))
        print(report.render(max_failures=failures), flush=True)
        results[set_name] = {
            "rows": report.total,
            "accuracy": report.accuracy,
            "coverage": report.coverage,
            "precision": report.precision,
            "latency_ms": report.latency_ms(),
        }
    return results


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--model", default="smollm2", help="a packaged model's name or a GGUF file (started here)"
    )
    ap.add_argument("--base-url", help="use this running OpenAI-compatible endpoint instead of starting one")
    ap.add_argument("--name", default=None, help="the model name to send to --base-url")
    ap.add_argument("--split", choices=("heldout", "dev"), default="heldout")
    ap.add_argument("--sets", default="babyai,cleanup,drone", help="comma-separated (default: all three)")
    ap.add_argument("--failures", type=int, default=0, help="failures to list (dev split only)")
    ap.add_argument("--limit", type=int, default=100, help="rows per set (default 100)")
    ap.add_argument("--samples", type=int, default=3)
    ap.add_argument("--k", type=int, default=5)
    ap.add_argument("--min-agreement", type=float, default=0.0, help="the translator's min_agreement")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("llm_eval.json"))
    args = ap.parse_args(argv)

    import torch

    torch.set_num_threads(1)
    from rbp_llm.models import PACKAGED, packaged_model
    from rbp_llm.serve import LlamaServer

    options = {"samples": args.samples, "k": args.k, "min_agreement": args.min_agreement}
    with tempfile.TemporaryDirectory() as tmp:
        if args.failures and args.split != "dev":
            ap.error("failures are listed on --split dev only (the held-out split is counted, not read)")
        sets = {
            k: v for k, v in datasets(Path(tmp), args.limit, args.split).items() if k in args.sets.split(",")
        }
        if args.base_url:
            results = evaluate(args.base_url, args.name or "default", sets, options, args.failures)
            model = args.name or args.base_url
        else:
            path = packaged_model(args.model) if args.model in PACKAGED else Path(args.model)
            with LlamaServer(path, threads=args.threads) as server:
                results = evaluate(server.base_url, path.stem, sets, options, args.failures)
            model = path.name
    record = {"model": model, "split": args.split, "limit": args.limit, **options}
    record["sets"] = results
    args.out.write_text(json.dumps(record, indent=2) + "\n")
    print(json.dumps(record, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
