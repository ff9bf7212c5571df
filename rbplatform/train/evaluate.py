"""Evaluation of a trained policy: mission success and per-bolt satisfaction with 95% intervals, and a GIF.

    rbp-eval outputs/2026-01-01/12-00-00 --episodes 200            # sampled actions
    rbp-eval path/to/last.pt --greedy --gif eval.gif --log          # argmax; log eval_greedy/* to the run
    rbp-eval RUN --observe '{name: nonseq, sentence: go to a grey ball and reach a grey key, reading: 0}'

Each sub-environment runs a fixed share of the episodes, so short episodes are not over-represented.
``--observe`` adds a bolt the policy was not trained with (a spec as in ``conf/bolt``, paying nothing and
ending no episode) and reports its satisfaction too: how a policy trained on one reading of a sentence
fares on another. The policy reads only its own bolts' automaton states.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from rbplatform.agents.base import AUTOMATON_KEY, automaton_size
from rbplatform.errors import RbpError
from rbplatform.train import checkpoint as ckpt
from rbplatform.train.bolt_setup import DEFAULT_KEYS, SPEC_KEYS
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
    observed: int = 0  # the last ``observed`` bolts were only observed (not the policy's own)

    @property
    def own_bolts(self) -> int:
        return len(self.bolt_names) - self.observed

    def metrics(self, prefix: str = "eval/") -> dict[str, float]:
        n = len(self.success)
        out = {
            f"{prefix}episodes": float(n),
            f"{prefix}episode_return": float(self.env_return.mean()),
            f"{prefix}episode_length": float(self.length.mean()),
        }
        out.update(_rate(f"{prefix}success_rate", self.success))
        if self.own_bolts:  # every bolt the policy was trained with
            out.update(_rate(f"{prefix}bolt_satisfaction", self.bolt_satisfied[:, : self.own_bolts].all(-1)))
        if self.bolt_names:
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
        keys = ["success_rate"] + (["bolt_satisfaction"] if self.own_bolts else [])
        keys += [f"bolt_{n}_satisfaction" for n in self.bolt_names]
        keys += [f"bolt_{n}_satisfaction_possible" for n in self.bolt_names if f"bolt_{n}_possible" in m]
        observed = {f"bolt_{n}_satisfaction" for n in self.bolt_names[self.own_bolts :]}
        for k in keys:
            tag = " (observed)" if k in observed or k.removesuffix("_possible") in observed else ""
            lines.append(
                f"  {k:<32} {m[k]:.3f}  [95% CI {m[k + '_ci_low']:.3f}, {m[k + '_ci_high']:.3f}]{tag}"
            )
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
    cfg: dict[str, Any],
    agent,
    setup,
    episodes: int,
    greedy: bool,
    seed: int,
    record: int = 0,
    observed: int = 0,
) -> Evaluation:
    """Evaluate ``agent`` on fresh environments of ``cfg`` (seeded away from training).

    ``observed``: the setup's last bolts are only observed; the policy does not read their automata.
    """
    env = agent.wrap_env(setup.make_env(num_envs=min(cfg["env"]["num_envs"], max(episodes, 1)), seed=seed))
    try:
        policy, words = agent.acting_policy, _mission_words()
        if observed:
            width = automaton_size(env.observation_spec) - sum(
                spec.bolt.num_states for spec in setup.bolts[-observed:]
            )
            policy = _reading_first_automata(policy, width)
        ev = run_episodes(env, policy, episodes, setup.bolt_names, greedy, record, words)
    finally:
        env.close()
    ev.observed = observed
    return ev


def _reading_first_automata(
    policy: Callable[[TensorDictBase], TensorDictBase], width: int
) -> Callable[[TensorDictBase], TensorDictBase]:
    """``policy`` shown only the first ``width`` columns of the automaton one-hot (its own bolts')."""

    def act(td: TensorDictBase) -> TensorDictBase:
        full = td.get(AUTOMATON_KEY)
        td.set(AUTOMATON_KEY, full[..., :width])
        try:
            return policy(td)
        finally:
            td.set(AUTOMATON_KEY, full)

    return act


# what an observed spec may say: what the bolt is, not what it pays (bolt_setup owns both lists)
OBSERVED_KEYS = SPEC_KEYS - set(DEFAULT_KEYS)
OBSERVED_OPTIONS = {
    "reward": 0.0,
    "violation": 0.0,
    "terminate_on_violation": False,
    "reward_mode": "on_accept",
}


def with_observed(cfg: dict[str, Any], observe: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """``cfg`` with the bolt specs ``observe`` appended, each paying nothing and ending no episode."""
    cfg = copy.deepcopy(cfg)
    bolt = dict(cfg.get("bolt") or {})
    specs = list(bolt.get("specs") or [])
    for i, spec in enumerate(observe, 1):
        if not isinstance(spec, Mapping):
            raise RbpError(
                f"observed bolt #{i}: a spec is a mapping (name, sentence or formula), got {spec!r}"
            )
        extra = sorted(set(spec) - OBSERVED_KEYS)
        if extra:
            raise RbpError(
                f"observed bolt {spec.get('name', f'#{i}')!r}: an observed bolt pays nothing and ends no "
                f"episode, so {extra} cannot be set (its keys: {sorted(OBSERVED_KEYS)})"
            )
        specs.append({**spec, **OBSERVED_OPTIONS})
    cfg["bolt"] = {**bolt, "specs": specs}
    return cfg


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


def evaluate_checkpoint(
    where: str | Path,
    episodes: int,
    greedy: bool,
    seed: int,
    record: int = 0,
    observe: Sequence[Mapping[str, Any]] = (),
):
    """Rebuild the run of a checkpoint and evaluate its policy (with the extra bolts ``observe``)."""
    from rbplatform.train.setup import build_agent, build_setup

    state = ckpt.load(where)
    cfg = state.config
    torch.set_num_threads(int(cfg.get("threads", 1)))
    setup = build_setup(cfg)
    probe = setup.make_env(num_envs=1, seed=seed)
    agent = build_agent(cfg, probe)
    probe.close()
    agent.network.load_state_dict(state.network)
    if observe:
        cfg = with_observed(cfg, observe)
        setup = build_setup(cfg)
    return state, evaluate(cfg, agent, setup, episodes, greedy, seed, record, observed=len(observe))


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
    parser.add_argument(
        "--observe",
        action="append",
        default=[],
        metavar="SPEC",
        help="also report a bolt the policy was not trained with: a YAML mapping as in conf/bolt, e.g. "
        "'{name: nonseq, sentence: go to a grey ball and reach a grey key, reading: 0}' (repeatable)",
    )
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    try:
        if args.episodes < 1:
            raise RbpError("--episodes must be at least 1")
        observe = [_parse_spec(text) for text in args.observe]
        state, ev = evaluate_checkpoint(
            args.checkpoint,
            args.episodes,
            args.greedy,
            args.seed,
            args.gif_episodes if args.gif else 0,
            observe,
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


def _parse_spec(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise RbpError(f"--observe {text!r} is not YAML: {exc}") from None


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
