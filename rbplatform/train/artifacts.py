"""What a run records besides its per-batch metrics: the resolved config, each bolt's translation and DFA
(SVG), the learning curve (PNG), and evaluations (metrics at the run's last step, the GIF)."""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from rbplatform.bolts import Bolt
from rbplatform.logic.render import RenderError, render_graphviz, to_dot
from rbplatform.train.tracking import Tracker


def log_config(tracker: Tracker, data: dict[str, Any]) -> None:
    tracker.log_text(yaml.safe_dump(data, sort_keys=False), "config.yaml")


def log_bolts(tracker: Tracker, bolts: Sequence[Bolt]) -> None:
    """Per bolt: ``bolts/<name>/translation.json`` (sentences, readings, chosen formulas, derivations,
    reward settings; for a rule read from a DFA file, the file and the provenance it holds) and, per rule,
    its minimal DFA as ``rule<i>_dfa.dot`` and ``rule<i>_dfa.svg``."""
    for bolt in bolts:
        how = bolt.reward_mode
        record: dict[str, Any] = {
            "name": bolt.name,
            "sentences": list(bolt.sentences),
            "reward_mode": how.mode,
            "shaping_base": how.shaping_base,
            "violation": how.violation,
            "terminate_on_violation": how.terminate_on_violation,
            "rules": [],
        }
        for i, rule in enumerate(bolt.rules):
            entry: dict[str, Any] = {
                "formula": rule.formula,
                "reward": rule.reward,
                "dfa_states": rule.dfa.num_states,
                "atoms": list(rule.dfa.atoms),
            }
            if rule.translation is not None:
                entry["sentence"] = rule.sentence
                entry["reading"] = rule.reading
                entry["translation"] = rule.translation.as_dict()
                entry["derivation"] = list(rule.translation.readings[rule.reading].derivation)
            if rule.source is not None:
                entry["source"] = rule.source
                entry["provenance"] = dict(rule.dfa.extra)
            record["rules"].append(entry)
            title = f"{rule.sentence}  ⟶  {rule.formula}" if rule.sentence else rule.formula
            dot = to_dot(rule.dfa, title)
            tracker.log_text(dot, f"bolts/{bolt.name}/rule{i}_dfa.dot")
            try:
                tracker.log_text(render_graphviz(dot).decode(), f"bolts/{bolt.name}/rule{i}_dfa.svg")
            except RenderError as exc:  # no graphviz: the DOT file is still there
                print(f"rbp-train: {exc}; skipping the DFA's SVG")
        tracker.log_dict(record, f"bolts/{bolt.name}/translation.json")


def log_evaluation(
    tracker: Tracker, metrics: dict[str, float], step: int, gif: Path | None = None, folder: str | None = None
) -> None:
    """An evaluation's metrics at ``step`` (the run's frames) and its GIF, if one was recorded."""
    tracker.log_metrics(metrics, step=step)
    tracker.flush()
    if gif is not None:
        tracker.log_artifact(gif, folder)


def plot_learning_curve(history: Sequence[dict[str, float]], bolt_names: Sequence[str], path: Path) -> Path:
    """Success rate, bolt satisfaction and mission return against frames."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    frames = [h["frames"] for h in history]

    def series(key: str) -> tuple[list[float], list[float]]:
        pts = [(h["frames"], h[key]) for h in history if key in h]
        return [p[0] for p in pts], [p[1] for p in pts]

    axes[0].plot(*series("train/success_rate"), label="mission success")
    for name in bolt_names:
        axes[0].plot(*series(f"train/bolt_{name}_satisfaction"), label=f"bolt {name}")
    axes[0].set_ylim(-0.02, 1.02)
    axes[0].set_xlabel("frames")
    axes[0].set_ylabel("rate per batch")
    axes[0].legend(fontsize=8)
    axes[1].plot(*series("train/episode_return"), label="mission return")
    if bolt_names:
        axes[1].plot(*series("train/bolt_reward"), label="bolt reward")
    axes[1].set_xlabel("frames")
    axes[1].legend(fontsize=8)
    if frames:
        for ax in axes:
            ax.set_xlim(0, max(frames))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def log_learning_curve(tracker: Tracker, history, bolt_names, output_dir: str | Path) -> Path:
    with tempfile.TemporaryDirectory() as tmp:
        path = plot_learning_curve(history, bolt_names, Path(tmp) / "learning_curve.png")
        tracker.log_artifact(path)
        final = Path(output_dir) / "learning_curve.png"
        final.parent.mkdir(parents=True, exist_ok=True)
        final.write_bytes(path.read_bytes())
    return final
