"""The ``rbp`` command: one subcommand per module of this package.

Each subcommand module defines ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from rbplatform import __version__
from rbplatform.errors import RbpError

# subcommand -> module; only the module of the command that runs is imported (start-up stays fast)
COMMANDS: dict[str, str] = {
    "plugins": "rbplatform.cli.plugins_cmd",
    "compile": "rbplatform.cli.compile",
    "translate": "rbplatform.cli.translate",
    "eval": "rbplatform.cli.eval",
    "learn-bolt": "rbplatform.cli.learn_bolt",
    "plan": "rbplatform.cli.plan",
}


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    """The parser; with ``selected`` only that subcommand's module is imported."""
    parser = argparse.ArgumentParser(prog="rbp", description="Restraining-bolt experiment platform.")
    parser.add_argument("--version", action="version", version=f"rbp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module_name in COMMANDS.items():
        if selected is not None and name != selected:
            sub.add_parser(name)
            continue
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    # one torch thread (stanza's models, the compiler's tensors) unless the user asks for more: on small
    # machines a second thread makes these small models slower (set before torch is imported)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    argv = sys.argv[1:] if argv is None else argv
    selected = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(selected if selected in COMMANDS else None)
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except RbpError as exc:
        print(f"rbp {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # `rbp ... | head`: the reader left; exit quietly as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
