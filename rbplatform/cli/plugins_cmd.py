"""``rbp plugins``: list the installed plugins and whether each one loads."""

from __future__ import annotations

import argparse
import json

from rbplatform import plugins

HELP = "list installed plugins (group, name, distribution, version, status)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--group", choices=plugins.GROUPS, help="only this group")
    parser.add_argument("--json", action="store_true", help="print a JSON list of objects")


def run(args: argparse.Namespace) -> int:
    groups = [args.group] if args.group else list(plugins.GROUPS)
    infos = [info for group in groups for info in plugins.available(group)]
    if args.json:
        print(json.dumps([info.as_dict() for info in infos], indent=2))
        return 0
    rows = [("GROUP", "NAME", "DISTRIBUTION", "VERSION", "STATUS")]
    for i in infos:
        rows.append((i.group.removeprefix(plugins.PREFIX), i.name, i.distribution, i.version, i.status))
    widths = [max(len(r[c]) for r in rows) for c in range(4)]
    for row in rows:
        print("  ".join(cell.ljust(w) for cell, w in zip(row[:4], widths, strict=True)) + "  " + row[4])
    return 0
