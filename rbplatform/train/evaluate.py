"""Evaluation of a trained policy: mission success and per-bolt satisfaction with 95% intervals, and a GIF.

    rbp-eval outputs/2026-01-01/12-00-00 --episodes 200            # sampled actions
    rbp-eval path/to/last.pt --greedy --gif eval.gif --log          # argmax; log eval_greedy/* to the run

Each sub-environment runs a fixed share of the episodes, so short episodes are not over-represented.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from rbplatform.errors import RbpError
from rbplatform.train import checkpoint as ckpt
from rbplatform.train.stats import wilson_interval


@dataclass
class Evaluation:
    """Outcomes of ``episodes`` evaluation episodes."""

    success: np.ndarray  # bool [episodes]
    bolt_satisfied: np.ndarray  # bool [episodes, n_bolts]
    bolt_possible: np.ndarray  # bool [episodes, n_bolts]: the level held the objects the bolt names
    env_return: np.ndarray
    length: np.ndarray
    bolt_names: list[str]
    greedy: bool
    frames: list[np.ndarray] = field(default_factory=list)  # GIF frames of the recorded episodes

    def metrics(self, prefix: str = "eval/") -> dict[str, float]:
        n = len(self.success)
        out = {
            f"{prefix}episodes": float(n),
            f"{prefix}episode_return": float(self.env_return.mean()),
            f"{prefix}episode_length": float(self.length.mean()),
        }
        out.update(_rate(f"{prefix}success_rate", self.success))
        if self.bolt_names:
            out.update(_rate(f"{prefix}bolt_satisfaction", self.bolt_satisfied.all(-1)))
            for i, name in enumerate(self.bolt_names):
                out.update(_rate(f"{prefix}bolt_{name}_satisfaction", self.bolt_satisfied[:, i]))
                possible = self.bolt_possible[:, i]
                if not possible.all():
                    out[f"{prefix}bolt_{name}_possible"] = float(possible.mean())
                    out.update(
                        _rate(f"{prefix}bolt_{name}_satisfaction_possible", self.bolt_satisfied[possible, i])
                    )
        return out

    def report(self) -> str:
        m = self.metrics("")
        mode = "greedy" if self.greedy else "sampled"
        lines = [f"{len(self.success)} episodes, {mode} actions, mean length {m['episode_length']:.1f}"]
        keys = ["success_rate"] + (["bolt_satisfaction"] if self.bolt_names else [])
        keys += [f"bolt_{n}_satisfaction" for n in self.bolt_names]
        keys += [f"bolt_{n}_satisfaction_possible" for n in self.bolt_names if f"bolt_{n}_possible" in m]
        for k in keys:
            lines.append(f"  {k:<32} {m[k]:.3f}  [95% CI {m[k + '_ci_low']:.3f}, {m[k + '_ci_high']:.3f}]")
        return "\n".join(lines)


def _rate(name: str, values: np.ndarray) -> dict[str, float]:
    n, k = len(values), int(values.sum())
    low, high = wilson_interval(k, n)
    return {name: k / n if n else float("nan"), f"{name}_ci_low": low, f"{name}_ci_high": high}


def pov_frame(image: np.ndarray, tile: int = 24) -> np.ndarray:
    """The agent's 7×7 view rendered as minigrid draws it (agent at the bottom centre, facing up)."""
    from minigrid.core.grid import Grid

    grid, vis = Grid.decode(image.astype(np.uint8))
    w = image.shape[0]
    return grid.render(tile, agent_pos=(w // 2, w - 1), agent_dir=3, highlight_mask=vis)


def _caption(frame: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw

    img = Image.new("RGB", (frame.shape[1], frame.shape[0] + 34), "white")
    img.paste(Image.fromarray(frame), (0, 34))
    draw = ImageDraw.Draw(img)
    for i, line in enumerate(text.split("\n")[:2]):
        draw.text((4, 2 + 15 * i), line, fill="black")
    return np.asarray(img)


def run_episodes(
    env: EnvBase,
    policy,
    episodes: int,
    bolt_names: list[str],
    greedy: bool = True,
    record: int = 0,
    describe_mission=None,
) -> Evaluation:
    """``episodes`` episodes split evenly over ``env``'s sub-environments; env 0's first ``record`` filmed."""
    n_envs = env.batch_size[0]
    quota = torch.tensor([episodes // n_envs + (i < episodes % n_envs) for i in range(n_envs)])
    done_count = torch.zeros(n_envs, dtype=torch.int64)
    outcomes: list[tuple[int, bool, np.ndarray, float, int]] = []
    ret = torch.zeros(n_envs)
    length = torch.zeros(n_envs, dtype=torch.int64)
    n_bolts = len(bolt_names)
    frames: list[np.ndarray] = []
    recording = record > 0 and "image" in env.observation_spec
    mode = ExplorationType.DETERMINISTIC if greedy else ExplorationType.RANDOM
    with torch.no_grad(), set_exploration_type(mode):
        td = env.reset()
        while (done_count < quota).any():
            if recording and done_count[0] < record:
                frames.append(
                    _caption(pov_frame(td["image"][0].numpy()), _frame_text(td, 0, describe_mission))
                )
            td = policy(td)
            td, next_td = env.step_and_maybe_reset(td)
            nxt = td["next"]
            reward = nxt["reward"].reshape(n_envs).float()
            bolt = nxt["bolt_reward"].reshape(n_envs, -1).sum(-1) if n_bolts else 0.0
            ret += reward - bolt
            length += 1
            ended = nxt["done"].reshape(n_envs)
            for i in ended.nonzero().flatten().tolist():
                if done_count[i] < quota[i]:
                    sat = nxt["bolt_satisfied"][i].reshape(-1).numpy() if n_bolts else np.zeros(0, bool)
                    if n_bolts and "bolt_possible" in nxt:
                        possible = nxt["bolt_possible"][i].reshape(-1).numpy()
                    else:
                        possible = np.ones(n_bolts, bool)
                    success = bool(nxt["success"][i].reshape(-1)[0])
                    outcomes.append((i, success, sat, float(ret[i]), int(length[i]), possible))
                    if recording and i == 0 and done_count[0] < record:
                        frames.append(
                            _caption(pov_frame(nxt["image"][0].numpy()), "success" if success else "end")
                        )
                done_count[i] += 1
                ret[i] = 0
                length[i] = 0
            td = next_td
    return Evaluation(
        success=np.array([o[1] for o in outcomes], dtype=bool),
        bolt_satisfied=np.array([o[2] for o in outcomes], dtype=bool).reshape(len(outcomes), n_bolts),
        bolt_possible=np.array([o[5] for o in outcomes], dtype=bool).reshape(len(outcomes), n_bolts),
        env_return=np.array([o[3] for o in outcomes]),
        length=np.array([o[4] for o in outcomes]),
        bolt_names=bolt_names,
        greedy=greedy,
        frames=frames,
    )


def _frame_text(td, i: int, describe_mission) -> str:
    text = describe_mission(td["mission"][i]) if describe_mission and "mission" in td else ""
    if "automaton_state" in td:
        text += f"\nautomaton state {td['automaton_state'][i].tolist()}"
    return text


def save_gif(frames: list[np.ndarray], path: str | Path, fps: int = 4) -> Path | None:
    if not frames:
        return None
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(path, frames, duration=1000 / fps, loop=0)
    return path


def _mission_words():
    """A detokenizer for BabyAI missions when the babyai plugin is installed."""
    try:
        from rbp_babyai.mission import WORDS
    except ImportError:
        return None
    return lambda ids: " ".join(WORDS[i] for i in ids.tolist() if 0 < i < len(WORDS))


def evaluate(
    cfg: dict[str, Any], agent, setup, episodes: int, greedy: bool, seed: int, record: int = 0
) -> Evaluation:
    """Evaluate ``agent`` on fresh environments of ``cfg`` (seeded away from training)."""
    env = agent.wrap_env(setup.make_env(num_envs=min(cfg["env"]["num_envs"], max(episodes, 1)), seed=seed))
    try:
        policy, words = agent.acting_policy, _mission_words()
        return run_episodes(env, policy, episodes, setup.bolt_names, greedy, record, words)
    finally:
        env.close()


def evaluate_and_log(cfg: dict[str, Any], result, tracker, output_dir: str | Path) -> dict[str, float]:
    """The end-of-training evaluation: ``eval/*`` metrics at the run's last step, and its GIF."""
    ev_cfg = cfg["eval"]
    if not ev_cfg["episodes"]:
        return {}
    ev = evaluate(
        cfg,
        result.agent,
        result.setup,
        ev_cfg["episodes"],
        ev_cfg["greedy"],
        seed=int(cfg["seed"]) + 1_000_003,
        record=ev_cfg["gif_episodes"],
    )
    metrics = ev.metrics()
    tracker.log_metrics(metrics, step=result.frames)
    tracker.flush()
    gif = save_gif(ev.frames, Path(output_dir) / "eval.gif")
    if gif:
        tracker.log_artifact(gif)
    print(ev.report())
    return metrics


def evaluate_checkpoint(where: str | Path, episodes: int, greedy: bool, seed: int, record: int = 0):
    """Rebuild the run of a checkpoint and evaluate its policy."""
    from rbplatform.train.setup import build_agent, build_setup

    state = ckpt.load(where)
    cfg = state.config
    torch.set_num_threads(int(cfg.get("threads", 1)))
    setup = build_setup(cfg)
    probe = setup.make_env(num_envs=1, seed=seed)
    agent = build_agent(cfg, probe)
    probe.close()
    agent.network.load_state_dict(state.network)
    return state, evaluate(cfg, agent, setup, episodes, greedy, seed, record)


def main(argv: list[str] | None = None) -> int:
    """Console entry point of ``rbp-eval``."""
    parser = argparse.ArgumentParser(prog="rbp-eval", description="Evaluate a rbp-train checkpoint.")
    parser.add_argument("checkpoint", help="a checkpoint .pt file, its folder, or the run's output folder")
    parser.add_argument("--episodes", type=int, default=100)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--greedy", dest="greedy", action="store_true", default=False, help="argmax actions")
    mode.add_argument("--sampled", dest="greedy", action="store_false", help="sample actions (default)")
    parser.add_argument("--seed", type=int, default=12345)
    parser.add_argument("--gif", help="save the first --gif-episodes episodes of one env as this GIF")
    parser.add_argument("--gif-episodes", type=int, default=3)
    parser.add_argument("--log", action="store_true", help="log eval/* metrics and the GIF to the MLflow run")
    parser.add_argument("--json", action="store_true", help="print the metrics as JSON")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    try:
        if args.episodes < 1:
            raise RbpError("--episodes must be at least 1")
        state, ev = evaluate_checkpoint(
            args.checkpoint, args.episodes, args.greedy, args.seed, args.gif_episodes if args.gif else 0
        )
        gif = save_gif(ev.frames, args.gif) if args.gif else None
        if args.log:
            _log_to_run(state, ev, gif)
    except RbpError as exc:
        print(f"rbp-eval: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(ev.metrics(), indent=2) if args.json else ev.report())
    if gif:
        print(f"GIF: {gif}")
    return 0


def _log_to_run(state: ckpt.Checkpoint, ev: Evaluation, gif: Path | None) -> None:
    from rbplatform.train.tracking import Tracker

    if not state.run_id:
        raise RbpError("this checkpoint has no MLflow run to log to")
    logger = state.config["logger"]
    tracker = Tracker(logger["tracking_uri"], logger["experiment_name"], run_id=state.run_id)
    prefix = "eval_greedy/" if ev.greedy else "eval_sampled/"
    tracker.log_metrics(ev.metrics(prefix), step=state.frames)
    tracker.flush()
    if gif:
        tracker.log_artifact(gif, "eval")
    tracker.end("FINISHED")
