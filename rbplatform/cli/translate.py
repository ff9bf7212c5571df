"""``rbp translate``: English sentence -> LTLf formula with a translator plugin."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TextIO

from rbplatform.cli.domain import add_domain_arguments, chosen_vocabulary, sole_fluents_vocabulary
from rbplatform.cli.plugin_options import add_translator_arguments, translator_from
from rbplatform.cli.streams import internal_error, tolerate_undecodable
from rbplatform.errors import RbpError
from rbplatform.translate import Translation, Translator
from rbplatform.vocabulary import Vocabulary

HELP = "translate an English sentence (or '-' for one per line of standard input) into an LTLf formula"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sentence", help="the sentence, or '-' to read one sentence per line from stdin")
    add_translator_arguments(parser, default="cfg")
    parser.add_argument(
        "--format",
        choices=("text", "json"),
        default=None,
        help="text for people (default for one sentence) or one JSON object per line (default for '-')",
    )
    parser.add_argument(
        "--interactive",
        action="store_true",
        help="show the translation (referents, subgoals, readings) on stderr and ask for a yes or a "
        "correction on stdin; only the accepted translation goes to stdout (exit 1 if none is)",
    )
    parser.add_argument(
        "--max-rounds",
        type=_positive,
        default=5,
        metavar="N",
        help="with --interactive: questions asked before giving up (default: 5)",
    )
    add_domain_arguments(parser, default="the one installed fluents plugin")


def _positive(value: str) -> int:
    if not value.isdigit() or int(value) < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {value!r}")
    return int(value)


def render_text(t: Translation) -> str:
    lines = [f"formula: {t.formula}", f"atoms: {', '.join(t.atoms)}"]
    if t.ambiguous:
        lines.append(f"readings ({len(t.readings)}):")
        lines += [f"  {r.score:.3f}  {r.formula}" for r in t.readings]
    if t.derivation:
        lines.append("derivation:")
        lines += [f"  {line}" for line in t.derivation]
    return "\n".join(lines)


def translate_stream(translator: Translator, vocabulary: Vocabulary, lines: TextIO, out: TextIO) -> int:
    """One JSON object per non-blank input line; a sentence that fails gives ``{"text", "error"}`` and the
    stream goes on. Returns how many failed."""
    failed = 0
    for raw in lines:
        text = raw.rstrip("\n")
        if not text.strip():
            continue
        try:
            row = translator.translate(text, vocabulary).as_dict()
        except RbpError as exc:
            failed += 1
            row = {"text": text, "error": str(exc)}
        except Exception as exc:  # a bug in the translator: report it on this line and go on with the next
            failed += 1
            row = {"text": text, "error": internal_error(exc)}
        out.write(_json_line(row, getattr(out, "encoding", None) or "utf-8") + "\n")
        out.flush()
    return failed


# characters that str.splitlines() and many JSON-lines readers take for line breaks; json.dumps escapes the
# others (control characters) and writes these raw, inside strings, where their escapes mean the same
_LINE_BREAKS = str.maketrans({"\x85": "\\u0085", "\u2028": "\\u2028", "\u2029": "\\u2029"})


def _json_line(row: dict, encoding: str) -> str:
    """``row`` as one line of JSON, readable text where ``encoding`` can write it."""
    line = json.dumps(row, ensure_ascii=False).translate(_LINE_BREAKS)
    try:
        line.encode(encoding)
    except UnicodeEncodeError:  # e.g. lone surrogates from undecodable input bytes: write them escaped
        line = json.dumps(row)
    return line


def run(args: argparse.Namespace) -> int:
    translator = translator_from(args)
    vocabulary = chosen_vocabulary(args) or sole_fluents_vocabulary()
    if args.sentence == "-":
        if args.interactive:
            raise RbpError(
                "--interactive reads its answers from standard input: give the sentence as an argument, "
                "not '-'"
            )
        if args.format == "text":
            raise RbpError("reading sentences from standard input writes JSON lines; drop --format text")
        tolerate_undecodable(sys.stdin)
        return 1 if translate_stream(translator, vocabulary, sys.stdin, sys.stdout) else 0
    if args.interactive:
        return run_interactive(translator, vocabulary, args)
    translation = translator.translate(args.sentence, vocabulary)
    if args.format == "json":
        print(json.dumps(translation.as_dict(), ensure_ascii=False))
    else:
        print(render_text(translation))
    return 0


def _ask(prompt: str) -> str | None:
    """``prompt`` on stderr, a line from stdin (None at its end); an answer from a pipe or file is echoed
    after the prompt, as a terminal would, so that stderr reads as a transcript."""
    sys.stderr.write(prompt)
    sys.stderr.flush()
    line = sys.stdin.readline()
    if not line or not sys.stdin.isatty():
        sys.stderr.write(line.rstrip("\n") + "\n")
    return line.rstrip("\n") if line else None


def run_interactive(translator: Translator, vocabulary: Vocabulary, args: argparse.Namespace) -> int:
    """The dialogue of :mod:`rbplatform.cli.interactive` on stderr/stdin; the accepted translation on
    stdout (status 0), or nothing there and status 1 when none was confirmed."""
    from rbplatform.cli.interactive import NOT_CONFIRMED, dialogue

    tolerate_undecodable(sys.stdin)
    result = dialogue(
        translator,
        vocabulary,
        args.sentence,
        _ask,
        lambda text: print(text, file=sys.stderr, flush=True),
        args.max_rounds,
    )
    if result is None:
        print(f"rbp translate: {NOT_CONFIRMED}", file=sys.stderr)
        return 1
    translation, interaction = result
    if args.format == "json":
        row = {**translation.as_dict(), "interaction": interaction}
        print(_json_line(row, getattr(sys.stdout, "encoding", None) or "utf-8"))
    else:
        print(render_text(translation))
    return 0
