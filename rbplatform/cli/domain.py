"""The domain options of ``rbp translate``, ``compile`` and ``eval``: ``--fluents`` or ``--vocabulary``.

A domain is the set of propositions a formula may use, with their English: the vocabulary of an installed
``rbplatform.fluents`` plugin (``--fluents babyai``) or a JSON file (``--vocabulary FILE``).
"""

from __future__ import annotations

import argparse

from rbplatform import plugins
from rbplatform.errors import RbpError
from rbplatform.vocabulary import Vocabulary


def add_domain_arguments(parser: argparse.ArgumentParser, default: str) -> None:
    """``--fluents NAME`` and ``--vocabulary FILE``, exclusive; ``default`` says what neither means."""
    domain = parser.add_mutually_exclusive_group()
    domain.add_argument(
        "--fluents",
        metavar="NAME",
        help=f"the vocabulary of this rbplatform.fluents plugin (e.g. babyai); default: {default}",
    )
    domain.add_argument(
        "--vocabulary", metavar="FILE", help="a JSON object mapping each proposition to its English name(s)"
    )


def chosen_vocabulary(args: argparse.Namespace) -> Vocabulary | None:
    """The vocabulary ``--fluents`` or ``--vocabulary`` names, or None when neither is given."""
    if args.vocabulary:
        return Vocabulary.from_file(args.vocabulary)
    if args.fluents:
        return plugins.load("fluents", args.fluents).vocabulary()
    return None


def sole_fluents_vocabulary() -> Vocabulary:
    """The one installed fluents plugin's vocabulary; with none or several, an error saying what to pass."""
    installed = plugins.names("fluents")
    if len(installed) == 1:
        return plugins.load("fluents", installed[0]).vocabulary()
    which = (
        f"several fluents plugins are installed ({', '.join(installed)})"
        if installed
        else ("no fluents plugin is installed")
    )
    raise RbpError(f"{which}: name the domain with --fluents NAME or --vocabulary FILE")
