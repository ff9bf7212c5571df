"""``rbp learn-bolt``: a bolt's DFA learned from labelled traces (JSON lines), by an ``rbplatform.learners``
plugin, written like ``rbp compile`` writes one (json, dot, svg or text).

    rbp learn-bolt traces.jsonl --algorithm rpni --prefix-closed-negatives --out learned.json
    rbp learn-bolt expert.jsonl --goal-at-end --domain 'G(!(a & b))' --compare 'F(a & F b)' --format text
    rbp learn-bolt - --algorithm lstar --oracle 'F(a & F b)' < traces.jsonl

The JSON answer is the ``rbp compile --format json`` shape (without ``formula``) plus ``learn_seconds`` and
``provenance``; bad input answers ``{"error": ...}`` with exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from rbplatform.cli.domain import add_domain_arguments, chosen_vocabulary
from rbplatform.cli.plugin_options import parse_options
from rbplatform.cli.streams import write_answer
from rbplatform.errors import RbpError

HELP = "learn a bolt's DFA from labelled traces (JSON lines), written like rbp compile's"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "traces", help='a JSON-lines file of {"trace": [[atoms], ...], "label": true|false}, or - for stdin'
    )
    parser.add_argument("--algorithm", default="rpni", help="an rbplatform.learners plugin (default rpni)")
    parser.add_argument(
        "--atoms", help="comma-separated alphabet in bit order (default: the atoms used, sorted)"
    )
    parser.add_argument(
        "--domain",
        metavar="FORMULA",
        help="the traces the environment can produce (a formula or a DFA .json file): traces outside it are "
        "an error, learning and --compare ignore them",
    )
    parser.add_argument(
        "--prefix-closed-negatives",
        action="store_true",
        help="every prefix of a rejected trace is rejected too (a co-safety goal: once met, it stays met)",
    )
    parser.add_argument(
        "--goal-at-end",
        action="store_true",
        help="each accepted trace meets its goal only at its last step (an expert that stops when done): "
        "its proper prefixes are rejected, and the learned DFA accepts every extension of an accepted trace "
        "(a goal once met stays met)",
    )
    parser.add_argument(
        "--oracle", metavar="FORMULA", help="an active learner's teacher (formula or DFA .json)"
    )
    parser.add_argument(
        "--option", action="append", default=[], metavar="KEY=VALUE", help="a learner option (repeatable)"
    )
    parser.add_argument(
        "--compare",
        metavar="FORMULA",
        help="report whether the learned DFA is equivalent to this one (within --domain) and, if not, the "
        "shortest trace that tells them apart, in English",
    )
    parser.add_argument("--format", choices=("json", "dot", "svg", "text"), default="json")
    parser.add_argument("--out", type=Path, help="write here instead of standard output")
    add_domain_arguments(parser, default="none: any atom, read as its words")


def run(args: argparse.Namespace) -> int:
    try:
        out = _answer(args)
    except RbpError as exc:
        if args.format != "json":
            raise
        print(json.dumps({"error": str(exc)}))
        return 2
    write_answer(out, args.out)
    return 0


def _answer(args: argparse.Namespace) -> str:
    from rbplatform import learning
    from rbplatform.logic import render

    vocabulary = chosen_vocabulary(args)
    traces = (
        learning.parse_traces(sys.stdin, "<stdin>")
        if args.traces == "-"
        else learning.read_traces(args.traces)
    )
    domain = learning.as_dfa(args.domain, role="domain") if args.domain else None
    oracle = learning.as_dfa(args.oracle, role="oracle") if args.oracle else None
    atoms = _atoms(args, traces, domain, oracle)
    if vocabulary is not None:
        vocabulary.check(atoms)
    sample = learning.prepare(
        traces,
        atoms,
        domain,
        prefix_closed_negatives=args.prefix_closed_negatives,
        goal_at_end=args.goal_at_end,
        both_labels=oracle is None,  # a teacher answers what the traces do not say
    )
    options = parse_options(args.option)
    if oracle is not None:
        options["oracle"] = oracle.with_atoms(sample.atoms)
    provenance = {
        "source": args.traces if args.traces == "-" else str(Path(args.traces).resolve()),
        "domain": args.domain,
        "prefix_closed_negatives": args.prefix_closed_negatives,
        "goal_at_end": args.goal_at_end,
        **({"oracle": args.oracle} if args.oracle else {}),
    }
    learned = learning.learn(args.algorithm, sample, domain, options, provenance)
    if oracle is not None:
        learned.provenance["options"]["oracle"] = args.oracle
    describe = vocabulary.describe if vocabulary is not None else render.plain_words
    comparison = _compare(learned.dfa, args.compare, domain, describe) if args.compare else None
    if args.format == "json":
        record = learned.as_dict()
        if comparison is not None:
            record["comparison"] = comparison
        return json.dumps(record) + "\n"
    if args.format == "text":
        text = render.to_text(learned.dfa, describe)
        if comparison is not None:
            text += _comparison_text(comparison)
        return text
    return {"dot": render.to_dot, "svg": render.to_svg}[args.format](learned.dfa)


def _atoms(args: argparse.Namespace, traces, domain, oracle) -> list[str] | None:
    if args.atoms:
        from rbplatform.logic.descriptors import split_atoms

        return split_atoms(args.atoms)
    used = set().union(*(t.atoms for t in traces))
    for extra in (domain, oracle):
        if extra is not None:
            used |= set(extra.atoms)
    return sorted(used)


def _compare(dfa, target: str, domain, describe) -> dict[str, Any]:
    from rbplatform.learning import as_dfa, describe_trace
    from rbplatform.logic import shortest_difference

    reference = as_dfa(target, role="--compare target")
    trace = shortest_difference(dfa, reference, domain)
    if trace is None:
        return {"target": target, "equivalent": True, "trace": None}
    accepted_by = "learned" if dfa.accepts(trace) else "target"
    return {
        "target": target,
        "equivalent": False,
        "trace": trace,
        "accepted_by": accepted_by,
        "english": describe_trace(trace, describe),
    }


def _comparison_text(comparison: dict[str, Any]) -> str:
    if comparison["equivalent"]:
        return f"Equivalent to {comparison['target']}.\n"
    other = "the target" if comparison["accepted_by"] == "learned" else "the learned bolt"
    who = "the learned bolt" if comparison["accepted_by"] == "learned" else "the target"
    return (
        f"Not equivalent to {comparison['target']}: {who} accepts and {other} rejects the shortest trace "
        f"that tells them apart, {comparison['english']}.\n"
    )
