"""``rbp-eval``: evaluate a ``rbp-train`` checkpoint's policy (``rbp eval`` scores translators instead).

    rbp-eval outputs/2026-01-01/12-00-00 --episodes 200            # sampled actions
    rbp-eval path/to/last.pt --greedy --gif eval.gif --log          # argmax; log eval_greedy/* to the run
    rbp-eval RUN --observe '{name: nonseq, sentence: go to a grey ball and reach a grey key, reading: 0}'
    rbp-eval RUN --episodes 500 --record traces.jsonl   # each episode's fluent trace, labelled by success

``--observe`` adds a bolt the policy was not trained with (a spec as in ``conf/bolt``, paying nothing and
ending no episode) and reports its satisfaction too (:mod:`rbplatform.train.policy_eval`). ``--record``
writes every episode's fluent trace over the bolts' atoms (the run's and the observed ones), labelled by the
level's success: a trace file for ``rbp learn-bolt`` (:mod:`rbplatform.learning`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import torch
import yaml

from rbplatform.errors import RbpError
from rbplatform.train import checkpoint as ckpt
from rbplatform.train.artifacts import log_evaluation
from rbplatform.train.policy_eval import evaluate_checkpoint
from rbplatform.train.recording import save_gif
from rbplatform.train.tracking import Tracker


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rbp-eval", description="Evaluate a rbp-train checkpoint's policy.")
    parser.add_argument("checkpoint", help="a checkpoint .pt file, its folder, or the run's output folder")
    parser.add_argument("--episodes", type=int, default=100)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--greedy", dest="greedy", action="store_true", default=False, help="argmax actions")
    mode.add_argument("--sampled", dest="greedy", action="store_false", help="sample actions (default)")
    parser.add_argument("--seed", type=int, default=12345)
    parser.add_argument("--gif", help="save the first --gif-episodes episodes of one env as this GIF")
    parser.add_argument("--gif-episodes", type=int, default=3)
    parser.add_argument("--log", action="store_true", help="log eval/* metrics and the GIF to the MLflow run")
    parser.add_argument("--json", action="store_true", help="print the metrics as JSON")
    parser.add_argument(
        "--observe",
        action="append",
        default=[],
        metavar="SPEC",
        help="also report a bolt the policy was not trained with: a YAML mapping as in conf/bolt, e.g. "
        "'{name: nonseq, sentence: go to a grey ball and reach a grey key, reading: 0}' (repeatable)",
    )
    parser.add_argument(
        "--record",
        metavar="FILE.jsonl",
        help="write each episode's fluent trace over the bolts' atoms, labelled by success (rbp learn-bolt)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Console entry point of ``rbp-eval``."""
    args = build_parser().parse_args(argv)
    torch.set_num_threads(1)
    try:
        if args.episodes < 1:
            raise RbpError(f"--episodes must be at least 1, got {args.episodes}")
        if args.gif and args.gif_episodes < 1:
            raise RbpError(f"--gif-episodes must be at least 1, got {args.gif_episodes}")
        observe = [_parse_spec(text) for text in args.observe]
        if args.record:
            _write(args.record, "")  # a path that cannot be written fails now, not after the episodes
        state = ckpt.load(args.checkpoint)
        tracker = _run_of(state) if args.log else None  # a run that cannot be reached fails here, first
        ev = evaluate_checkpoint(
            state,
            args.episodes,
            args.greedy,
            args.seed,
            args.gif_episodes if args.gif else 0,
            observe,
            gif_required=bool(args.gif),
            traces=bool(args.record),
        )
        gif = save_gif(ev.frames, args.gif) if args.gif else None
        if args.record:
            _write(args.record, "".join(line + "\n" for line in ev.traces))
        if tracker is not None:
            prefix = "eval_greedy/" if ev.greedy else "eval_sampled/"
            log_evaluation(tracker, ev.metrics(prefix), state.frames, gif, folder="eval")
            tracker.end("FINISHED")
    except RbpError as exc:
        print(f"rbp-eval: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(ev.metrics(), indent=2) if args.json else ev.report())
    if gif:
        print(f"GIF: {gif}")
    if args.record:
        print(f"traces: {args.record} ({len(ev.traces)} episodes)")
    return 0


def _write(path: str, text: str) -> None:
    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise RbpError(f"cannot write {path}: {exc.strerror or exc}") from None


def _run_of(state: ckpt.Checkpoint) -> Tracker:
    if not state.run_id:
        raise RbpError("this checkpoint has no MLflow run to log to")
    logger = state.config["logger"]
    return Tracker(logger["tracking_uri"], logger["experiment_name"], run_id=state.run_id)


def _parse_spec(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise RbpError(f"--observe {text!r} is not YAML: {exc}".splitlines()[0]) from None


if __name__ == "__main__":
    sys.exit(main())
