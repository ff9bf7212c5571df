"""``rbp compile``: a formula to its minimal DFA, as JSON, DOT, SVG or text.

``rbp compile -`` reads one formula per line from standard input and writes one JSON object per line; a
line that fails gives ``{"formula": ..., "error": ...}`` and the others go on (exit status 1 if any failed).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from rbplatform.cli.domain import add_domain_arguments, chosen_vocabulary
from rbplatform.cli.streams import internal_error, tolerate_undecodable, write_answer
from rbplatform.errors import RbpError

HELP = "compile an LTLf/LDLf formula to its minimal DFA (json, dot, svg or text)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("formula", help="the formula, or '-' to read one formula per line from stdin")
    parser.add_argument("--format", choices=("json", "dot", "svg", "text"), default="json")
    parser.add_argument("--out", type=Path, help="write here instead of standard output")
    parser.add_argument(
        "--atoms", help="comma-separated alphabet in bit order (a superset of the formula's atoms)"
    )
    parser.add_argument(
        "--max-states", type=int, default=None, help="stop with an error beyond this many states"
    )
    add_domain_arguments(parser, default="none: any atom, read as its words in --format text")


def _compile(text: str, args: argparse.Namespace):
    from rbplatform.logic import DEFAULT_MAX_STATES, compile_dfa, parse
    from rbplatform.logic.descriptors import split_atoms

    formula = parse(text)
    if args.domain is not None:
        args.domain.check(sorted(formula.atoms))
    atoms = split_atoms(args.atoms) if args.atoms else None
    start = time.perf_counter()
    dfa = compile_dfa(formula, atoms=atoms, max_states=args.max_states or DEFAULT_MAX_STATES)
    return dfa, time.perf_counter() - start


def _record(text: str, args: argparse.Namespace) -> dict:
    from rbplatform.logic import DenseTableError

    dfa, seconds = _compile(text, args)
    try:
        table = dfa.as_dict()
    except DenseTableError as exc:
        raise RbpError(f"{exc.args[0].split(';')[0]}: too big for JSON; use --format text or dot") from None
    return {"formula": str(dfa.formula), **table, "compile_seconds": round(seconds, 6)}


def run(args: argparse.Namespace) -> int:
    args.domain = chosen_vocabulary(args)
    if args.formula == "-":
        if args.format != "json":
            raise RbpError("reading formulas from standard input (-) writes JSON lines; drop --format")
        return _run_lines(args)
    if args.format == "json":
        out = json.dumps(_record(args.formula, args)) + "\n"
    else:
        from rbplatform.logic import render

        dfa, _ = _compile(args.formula, args)
        if args.format == "text":
            out = render.to_text(dfa, args.domain.describe if args.domain else render.plain_words)
        else:
            out = {"dot": render.to_dot, "svg": render.to_svg}[args.format](dfa)
    write_answer(out, args.out)
    return 0


def _run_lines(args: argparse.Namespace) -> int:
    sink = args.out.open("w") if args.out else sys.stdout
    failed = 0
    tolerate_undecodable(sys.stdin)
    try:
        for line in sys.stdin:
            text = line.strip()
            if not text:
                continue
            try:
                record = _record(text, args)
            except RbpError as exc:
                failed += 1
                record = {"formula": text, "error": str(exc)}
            except Exception as exc:  # a bug: report it on this line and go on with the next
                failed += 1
                record = {"formula": text, "error": internal_error(exc)}
            sink.write(json.dumps(record) + "\n")
            sink.flush()
    finally:
        if args.out:
            sink.close()
    return 1 if failed else 0
