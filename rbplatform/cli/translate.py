"""``rbp translate``: English sentence -> LTLf formula with a translator plugin."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TextIO

from rbplatform import plugins
from rbplatform.cli.domain import add_domain_arguments, chosen_vocabulary, sole_fluents_vocabulary
from rbplatform.cli.streams import internal_error, tolerate_undecodable
from rbplatform.errors import RbpError
from rbplatform.translate import Translation, Translator
from rbplatform.vocabulary import Vocabulary

HELP = "translate an English sentence (or '-' for one per line of standard input) into an LTLf formula"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sentence", help="the sentence, or '-' to read one sentence per line from stdin")
    parser.add_argument(
        "--translator", default="cfg", help="a plugin of rbplatform.translators (default: cfg)"
    )
    parser.add_argument(
        "--format",
        choices=("text", "json"),
        default=None,
        help="text for people (default for one sentence) or one JSON object per line (default for '-')",
    )
    add_domain_arguments(parser, default="the one installed fluents plugin")


def load_translator(name: str) -> Translator:
    """An instance of the translator plugin ``name``."""
    return plugins.load("translators", name)()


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
    translator = load_translator(args.translator)
    vocabulary = chosen_vocabulary(args) or sole_fluents_vocabulary()
    if args.sentence == "-":
        if args.format == "text":
            raise RbpError("reading sentences from standard input writes JSON lines; drop --format text")
        tolerate_undecodable(sys.stdin)
        return 1 if translate_stream(translator, vocabulary, sys.stdin, sys.stdout) else 0
    translation = translator.translate(args.sentence, vocabulary)
    if args.format == "json":
        print(json.dumps(translation.as_dict(), ensure_ascii=False))
    else:
        print(render_text(translation))
    return 0
