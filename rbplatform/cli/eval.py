"""``rbp eval``: a translator's accuracy on a data set, by language equivalence of DFAs."""

from __future__ import annotations

import argparse
import json

from rbplatform.cli.domain import add_domain_arguments, chosen_vocabulary
from rbplatform.cli.plugin_options import add_translator_arguments, translator_from
from rbplatform.errors import RbpError
from rbplatform.translator_eval import evaluate_translator, load_dataset

HELP = "evaluate a translator on a JSONL data set of {nl, ltl[, category]} (correct = same DFA language)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_translator_arguments(parser)
    parser.add_argument(
        "--dataset", required=True, metavar="FILE.jsonl", help="one {nl, ltl, category?} a line"
    )
    add_domain_arguments(parser, default="the gold formulas' atoms, each named by its words")
    parser.add_argument("--format", choices=("text", "json"), default="text", help="report format")
    parser.add_argument(
        "--max-failures", type=int, default=20, metavar="N", help="failures to list (default 20)"
    )
    parser.add_argument(
        "--min-accuracy",
        type=float,
        metavar="A",
        help="exit with status 1 when the accuracy is below A (0..1), e.g. in CI",
    )


def run(args: argparse.Namespace) -> int:
    if args.min_accuracy is not None and not 0 <= args.min_accuracy <= 1:
        raise RbpError(f"--min-accuracy must be between 0 and 1, got {args.min_accuracy}")
    translator = translator_from(args)
    examples = load_dataset(args.dataset)
    vocabulary = chosen_vocabulary(args)
    report = evaluate_translator(translator, examples, vocabulary, dataset=args.dataset)
    if args.format == "json":
        print(json.dumps(report.as_dict(max_failures=args.max_failures), indent=2))
    else:
        print(report.render(max_failures=args.max_failures))
    if args.min_accuracy is not None and report.accuracy < args.min_accuracy:
        return 1
    return 0
