"""``--option KEY=VALUE`` (repeatable) of ``rbp translate``, ``rbp eval`` and ``rbp learn-bolt``, and
``--translator NAME``.

A value is read as YAML, as Hydra reads overrides: ``--option k=5 --option examples=[babyai,dev.jsonl]``.
"""

from __future__ import annotations

import argparse
from typing import Any

import yaml

from rbplatform import plugins
from rbplatform.errors import RbpError
from rbplatform.translate import Translator


def add_translator_arguments(parser: argparse.ArgumentParser, default: str | None = None) -> None:
    if default is None:
        parser.add_argument("--translator", required=True, help="a plugin of rbplatform.translators")
    else:
        parser.add_argument(
            "--translator", default=default, help=f"a plugin of rbplatform.translators (default: {default})"
        )
    parser.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an option of the translator's factory, value as YAML (repeatable), e.g. --option samples=5",
    )


def parse_options(pairs: list[str]) -> dict[str, Any]:
    """``["k=5", "model=smol"]`` -> ``{"k": 5, "model": "smol"}``."""
    options: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip().isidentifier():
            raise RbpError(f"--option takes KEY=VALUE, not {pair!r}")
        try:
            options[key.strip()] = yaml.safe_load(value) if value.strip() else ""
        except yaml.YAMLError as exc:
            where = getattr(exc, "problem", None) or "not YAML"
            raise RbpError(f"--option {pair!r}: the value is {where}") from None
    return options


def translator_from(args: argparse.Namespace) -> Translator:
    """The translator plugin ``args.translator`` built with ``args.option``."""
    return plugins.build("translators", args.translator, parse_options(args.option))
