"""Compare groups of MLflow runs (e.g. vanilla vs bolt over seeds): mean and spread curves, final table.

    python -m rbplatform.train.compare --tracking-uri sqlite:///mlruns.db \\
        --group vanilla=vanilla_observed --group bolt=open_box:bolt.reward_mode=shaping@open_box \\
        --metric train/success_rate --metric 'train/bolt_{bolt}_satisfaction' --out open_box.png

Each ``--group LABEL=EXPERIMENT[:KEY=VALUE]...[@BOLT]`` selects the finished runs of an MLflow experiment
(sweep parents left out) that pass every ``:KEY=VALUE`` filter: the run's tag ``KEY``, or else its param
``KEY``, equals ``VALUE`` — as text, or as numbers (``bolt.reward=1`` matches ``1.0``). Filters are
separated by ``:``, so a value cannot hold one; ``@BOLT``, after the last ``@``, is an identifier, and
``{bolt}`` in a metric name stands for it (the same bolt may be named differently in two experiments).
E.g. ``--group shaping=open_box:seed=1:bolt.reward_mode=shaping@box``.

Per group, each metric's per-batch history is smoothed over ``--smooth`` batches, put on a common frame
grid, and drawn (``--out``) as the mean over runs with a band from the lowest to the highest run. The table
gives, per group and metric, mean ± standard deviation (over runs; 0 for one run) of each run's mean over
its last ``--last`` (smoothed) batches, and of each ``eval*/`` metric (``rbp-eval --log`` adds
``eval_sampled/``); ``--json`` writes the per-run values.

A malformed ``--group``, an unknown experiment, a group that selects no run, and a metric that none of a
group's runs logged are one line ``compare: error: ...`` and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mlflow.entities import Run
from mlflow.tracking import MlflowClient

from rbplatform.errors import RbpError

EVAL_PREFIXES = ("eval/", "eval_sampled/", "eval_greedy/")
GROUP_SYNTAX = "LABEL=EXPERIMENT[:KEY=VALUE]...[@BOLT]"


@dataclass(frozen=True)
class Group:
    """One ``--group``: a label, an experiment, ``(key, value)`` filters and the bolt ``{bolt}`` names."""

    label: str
    experiment: str
    filters: tuple[tuple[str, str], ...] = ()
    bolt: str = ""


def parse_group(text: str) -> Group:
    """``LABEL=EXPERIMENT[:KEY=VALUE]...[@BOLT]`` as a :class:`Group` (an RbpError if malformed)."""
    label, eq, rest = text.partition("=")
    bolt = ""
    if "@" in rest:
        rest, _, bolt = rest.rpartition("@")
        if not bolt.isidentifier():
            raise RbpError(f"--group {text!r}: the bolt after '@' must be a bolt name, got {bolt!r}")
    experiment, *parts = rest.split(":")
    if not eq or not label.strip() or not experiment.strip():
        raise RbpError(f"--group {text!r}: expected {GROUP_SYNTAX}, e.g. bolt=open_box:seed=1@open_box")
    filters = []
    for part in parts:
        key, eq, value = part.partition("=")
        if not eq or not key.strip():
            raise RbpError(f"--group {text!r}: filter {part!r} is not KEY=VALUE (expected {GROUP_SYNTAX})")
        filters.append((key.strip(), value))
    return Group(label.strip(), experiment.strip(), tuple(filters), bolt)


def _matches(actual: str | None, wanted: str) -> bool:
    if actual is None:
        return False
    if actual == wanted:
        return True
    try:
        return float(actual) == float(wanted)
    except ValueError:
        return False


def _field(run: Run, key: str) -> str | None:
    """The run's tag ``key``, else its param ``key``, else None."""
    return run.data.tags.get(key, run.data.params.get(key))


def _listing(values: Sequence[str], most: int = 12) -> str:
    values = list(values)
    shown = ", ".join(values[:most])
    return shown + (f", ... ({len(values)} in all)" if len(values) > most else "")


def _all_runs(client: MlflowClient, experiment_id: str) -> list[Run]:
    runs: list[Run] = []
    token = None
    while True:
        page = client.search_runs([experiment_id], max_results=1000, page_token=token)
        runs += list(page)
        token = page.token
        if not token:
            return runs


def runs_of(client: MlflowClient, group: Group) -> list[Run]:
    """The group's finished runs that pass its filters; an RbpError naming what exists when there are none."""
    where = f"group {group.label!r}"
    exp = client.get_experiment_by_name(group.experiment)
    if exp is None:
        names = sorted(e.name for e in client.search_experiments())
        raise RbpError(f"{where}: no MLflow experiment {group.experiment!r} (there are: {_listing(names)})")
    every = _all_runs(client, exp.experiment_id)
    runs = [r for r in every if r.info.status == "FINISHED" and r.data.tags.get("rbp.role") != "sweep"]
    if not runs:
        statuses = Counter(r.info.status for r in every if r.data.tags.get("rbp.role") != "sweep")
        held = ", ".join(f"{n} {s}" for s, n in sorted(statuses.items())) or "none"
        raise RbpError(f"{where}: experiment {group.experiment!r} has no finished run (runs: {held})")
    for i, (key, value) in enumerate(group.filters):
        kept = [r for r in runs if _matches(_field(r, key), value)]
        if not kept:
            n = f"{len(runs)} finished run{'s' if len(runs) > 1 else ''}"
            before = f"{group.experiment!r} has {n}"
            if i:
                passed = ":".join(f"{k}={v}" for k, v in group.filters[:i])
                before = f"{n} of {group.experiment!r} with {passed}"
            values = sorted({v for r in runs if (v := _field(r, key)) is not None})
            if not values:
                raise RbpError(f"{where}: no run has a tag or param {key!r} for {key}={value} ({before})")
            raise RbpError(f"{where}: no run matches {key}={value} ({before}; {key} is {_listing(values)})")
        runs = kept
    return runs


def metric_name(template: str, group: Group) -> str:
    """``template`` with ``{bolt}`` replaced by the group's bolt."""
    if "{bolt}" in template and not group.bolt:
        raise RbpError(
            f"group {group.label!r}: metric {template!r} names {{bolt}} but the group has no @BOLT "
            f"(e.g. --group {group.label}={group.experiment}@<bolt name>)"
        )
    try:
        return template.format(bolt=group.bolt)
    except (KeyError, IndexError, ValueError) as exc:
        raise RbpError(f"metric {template!r}: only {{bolt}} may stand in braces ({exc!r})") from None


def curve(client: MlflowClient, run_id: str, metric: str, smooth: int) -> tuple[np.ndarray, np.ndarray]:
    """A run's metric history ``(steps, values)``, smoothed by a moving mean over ``smooth`` points."""
    history = sorted(client.get_metric_history(run_id, metric), key=lambda m: m.step)
    steps = np.array([m.step for m in history], dtype=float)
    values = np.array([m.value for m in history], dtype=float)
    if smooth > 1 and len(values) >= smooth:
        kernel = np.ones(smooth) / smooth
        values = np.convolve(values, kernel, mode="valid")
        steps = steps[smooth - 1 :]
    return steps, values


def _mean_spread(values: Sequence[float]) -> str:
    spread = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{statistics.mean(values):.3f} ± {spread:.3f}"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="compare", description=__doc__.splitlines()[0])
    parser.add_argument("--tracking-uri", default="sqlite:///mlruns.db")
    parser.add_argument("--group", action="append", required=True, help=GROUP_SYNTAX + " (repeatable)")
    parser.add_argument("--metric", action="append", required=True, help="may name {bolt}; repeatable")
    parser.add_argument("--smooth", type=int, default=5, help="moving mean over this many batches")
    parser.add_argument("--last", type=int, default=10, help="the table's final value: mean of these batches")
    parser.add_argument("--out", help="PNG of the curves")
    parser.add_argument("--title", default="")
    parser.add_argument("--json", help="write the per-run values as JSON here")
    return parser


def compare(args: argparse.Namespace) -> None:
    """Select the groups' runs, print the table, and write the figure and the JSON if asked."""
    if args.smooth < 1 or args.last < 1:
        raise RbpError(f"--smooth and --last must be at least 1 (got {args.smooth} and {args.last})")
    groups = [parse_group(g) for g in args.group]
    labels = [g.label for g in groups]
    if len(set(labels)) < len(labels):
        twice = sorted(k for k, n in Counter(labels).items() if n > 1)
        raise RbpError(f"two groups have the same label: {', '.join(twice)}")
    for g in groups:
        for template in args.metric:
            metric_name(template, g)
    uri = args.tracking_uri
    if uri.startswith("sqlite:///") and not Path(uri.removeprefix("sqlite:///")).is_file():
        raise RbpError(f"no MLflow store at {uri} (no such file)")
    client = MlflowClient(uri)
    selected = [(g, runs_of(client, g)) for g in groups]

    axes = None
    if args.out:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        n = len(args.metric)
        fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 3.4), squeeze=False)
    table: dict[str, dict[str, str]] = {}
    raw: dict[str, dict] = {}
    for g, runs in selected:
        table[g.label] = {"runs": str(len(runs))}
        raw[g.label] = {
            "runs": [r.info.run_id for r in runs],
            "seeds": [r.data.params.get("seed") for r in runs],
        }
        for i, template in enumerate(args.metric):
            metric = metric_name(template, g)
            if not any(metric in r.data.metrics for r in runs):
                logged = sorted({k for r in runs for k in r.data.metrics if "_ci_" not in k})
                raise RbpError(
                    f"group {g.label!r}: none of its {len(runs)} runs has metric {metric!r} "
                    f"(they have: {_listing(logged, 20) or 'no metrics'})"
                )
            curves = [curve(client, r.info.run_id, metric, args.smooth) for r in runs]
            curves = [c for c in curves if len(c[0])]
            finals = [float(np.mean(v[-args.last :])) for _, v in curves]
            table[g.label][template] = _mean_spread(finals)
            raw[g.label][template] = finals
            if axes is not None:
                ax = axes[0][i]
                grid = np.linspace(max(c[0][0] for c in curves), min(c[0][-1] for c in curves), 200)
                ys = np.stack([np.interp(grid, s, v) for s, v in curves])
                line = ax.plot(grid, ys.mean(0), label=f"{g.label} (n={len(curves)})")[0]
                ax.fill_between(grid, ys.min(0), ys.max(0), color=line.get_color(), alpha=0.2)
                ax.set_title(template.replace("{bolt}", "<bolt>"), fontsize=9)
                ax.set_xlabel("frames")
        eval_keys = sorted(
            {k for r in runs for k in r.data.metrics if k.startswith(EVAL_PREFIXES) and "_ci_" not in k}
        )
        for key in eval_keys:
            values = [r.data.metrics[key] for r in runs if key in r.data.metrics]
            name = key.replace(f"_{g.bolt}_", "_<bolt>_") if g.bolt else key
            table[g.label][name] = _mean_spread(values)
            raw[g.label][name] = values
    if axes is not None:
        axes[0][0].legend(fontsize=8)
        if args.title:
            fig.suptitle(args.title, fontsize=10)
        fig.tight_layout()
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.out, dpi=110)
    keys = sorted({k for row in table.values() for k in row if k != "runs"})
    print("| group | runs | " + " | ".join(keys) + " |")
    print("|---|---|" + "---|" * len(keys))
    for label, row in table.items():
        print(f"| {label} | {row['runs']} | " + " | ".join(row.get(k, "–") for k in keys) + " |")
    if args.json:
        Path(args.json).write_text(json.dumps(raw, indent=2))


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        compare(args)
    except RbpError as exc:
        print(f"compare: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
