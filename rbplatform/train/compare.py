"""Compare groups of MLflow runs (e.g. vanilla vs bolt over seeds): mean and spread curves, final table.

    python -m rbplatform.train.compare --tracking-uri sqlite:///mlruns.db \\
        --group vanilla=vanilla_observed --group bolt=open_box \\
        --metric train/success_rate --metric train/bolt_open_box_satisfaction --out open_box.png

Each ``--group LABEL=EXPERIMENT[:TAG=VALUE][@BOLT]`` selects the finished runs of an MLflow experiment
(optionally filtered by a tag or param); ``{bolt}`` in a metric name stands for the group's ``BOLT`` (the
same bolt may be named differently in two experiments). Per group, each metric's per-batch history is
smoothed over ``--smooth`` batches, put on a common frame grid, and drawn as the mean over runs with a
band from the lowest to the highest run. The table gives, per group and metric, mean ± standard
deviation over runs of the last ``--last`` batches' mean, and of each ``eval*/`` metric
(``rbp-eval --log`` adds ``eval_sampled/``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np
from mlflow.tracking import MlflowClient

EVAL_PREFIXES = ("eval/", "eval_sampled/", "eval_greedy/")


def runs_of(client: MlflowClient, spec: str) -> list:
    experiment, _, filt = spec.partition(":")
    exp = client.get_experiment_by_name(experiment)
    if exp is None:
        raise SystemExit(f"no MLflow experiment {experiment!r}")
    runs = [
        r
        for r in client.search_runs([exp.experiment_id], filter_string="attributes.status = 'FINISHED'")
        if r.data.tags.get("rbp.role") != "sweep"
    ]
    if filt:
        key, _, value = filt.partition("=")
        runs = [r for r in runs if r.data.tags.get(key, r.data.params.get(key)) == value]
    return runs


def curve(client: MlflowClient, run_id: str, metric: str, smooth: int) -> tuple[np.ndarray, np.ndarray]:
    history = sorted(client.get_metric_history(run_id, metric), key=lambda m: m.step)
    steps = np.array([m.step for m in history], dtype=float)
    values = np.array([m.value for m in history], dtype=float)
    if smooth > 1 and len(values) >= smooth:
        kernel = np.ones(smooth) / smooth
        values = np.convolve(values, kernel, mode="valid")
        steps = steps[smooth - 1 :]
    return steps, values


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tracking-uri", default="sqlite:///mlruns.db")
    parser.add_argument("--group", action="append", required=True, help="LABEL=EXPERIMENT[:KEY=VALUE][@BOLT]")
    parser.add_argument("--metric", action="append", required=True)
    parser.add_argument("--smooth", type=int, default=5)
    parser.add_argument("--last", type=int, default=10)
    parser.add_argument("--out", help="PNG of the curves")
    parser.add_argument("--title", default="")
    parser.add_argument("--json", help="write the table as JSON here")
    args = parser.parse_args(argv)
    client = MlflowClient(args.tracking_uri)
    groups, bolts = {}, {}
    for g in args.group:
        label, _, spec = g.partition("=")
        spec, _, bolts[label] = spec.partition("@")
        groups[label] = runs_of(client, spec)

    table: dict[str, dict[str, str]] = {}
    raw: dict[str, dict] = {}
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(args.metric), figsize=(4.6 * len(args.metric), 3.4), squeeze=False)
    for label, runs in groups.items():
        table[label] = {"runs": str(len(runs))}
        raw[label] = {
            "runs": [r.info.run_id for r in runs],
            "seeds": [r.data.params.get("seed") for r in runs],
        }
        for ax, template in zip(axes[0], args.metric, strict=True):
            metric = template.format(bolt=bolts[label])
            curves = [curve(client, r.info.run_id, metric, args.smooth) for r in runs]
            curves = [c for c in curves if len(c[0])]
            finals = [float(np.mean(v[-args.last :])) for _, v in curves]
            if finals:
                spread = statistics.stdev(finals) if len(finals) > 1 else 0.0
                table[label][template] = f"{statistics.mean(finals):.3f} ± {spread:.3f}"
                raw[label][template] = finals
                grid = np.linspace(max(c[0][0] for c in curves), min(c[0][-1] for c in curves), 200)
                ys = np.stack([np.interp(grid, s, v) for s, v in curves])
                line = ax.plot(grid, ys.mean(0), label=f"{label} (n={len(curves)})")[0]
                ax.fill_between(grid, ys.min(0), ys.max(0), color=line.get_color(), alpha=0.2)
            ax.set_title(template.replace("{bolt}", "<bolt>"), fontsize=9)
            ax.set_xlabel("frames")
        eval_keys = sorted(
            {
                k
                for r in runs
                for k in r.data.metrics
                if k.startswith(("eval/", "eval_sampled/", "eval_greedy/")) and "_ci_" not in k
            }
        )
        for key in eval_keys:
            values = [r.data.metrics[key] for r in runs if key in r.data.metrics]
            spread = statistics.stdev(values) if len(values) > 1 else 0.0
            name = key.replace(f"_{bolts[label]}_", "_<bolt>_") if bolts[label] else key
            table[label][name] = f"{statistics.mean(values):.3f} ± {spread:.3f}"
            raw[label][name] = values
    axes[0][0].legend(fontsize=8)
    if args.title:
        fig.suptitle(args.title, fontsize=10)
    fig.tight_layout()
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.out, dpi=110)
    keys = sorted({k for row in table.values() for k in row if k != "runs"})
    print("| group | runs | " + " | ".join(keys) + " |")
    print("|---|---|" + "---|" * len(keys))
    for label, row in table.items():
        print(f"| {label} | {row['runs']} | " + " | ".join(row.get(k, "–") for k in keys) + " |")
    if args.json:
        Path(args.json).write_text(json.dumps(raw, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
