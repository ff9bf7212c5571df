"""``rbp-train``: the Hydra application that trains an agent, with or without restraining bolts.

    rbp-train                                          # the defaults: BabyAI-GoToRedBall, no bolt
    rbp-train experiment=open_box seed=1               # a preset of the source experiments
    rbp-train experiment=open_box seed=1,2,3 bolt.reward_mode=terminal,shaping -m
    rbp-train resume=outputs/2026-01-01/12-00-00       # continue a killed run in the same MLflow run

The configs are the package ``rbplatform.conf`` (``conf/`` in a checkout) followed by every installed config
package (the ``rbplatform.configs`` entry points, :mod:`rbplatform.train.configs`); Hydra's own
``--config-dir DIR`` and ``hydra.searchpath=[...]`` add more. ``--cfg job`` prints the composed config.
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from rbplatform.errors import RbpError
from rbplatform.train import configs
from rbplatform.train.config import TrainConfig, check, resolve

if TYPE_CHECKING:
    from rbplatform.train import checkpoint as ckpt
    from rbplatform.train.ppo import TrainResult
    from rbplatform.train.setup import Setup
    from rbplatform.train.tracking import Tracker


def _terminate(signum: int, _frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def run(cfg: DictConfig) -> dict[str, float]:
    """Train (or resume) one run as ``cfg`` says; returns the final evaluation's metrics.

    Everything that bad input can break — the config, the checkpoint to resume, the bolts' translation,
    the agent — is built before the MLflow run is created, so a bad run leaves nothing behind.
    """
    config, state, output_dir = _prepare(cfg)
    if config.algo.name == "sarsa":  # the papers' tabular learner has its own loop
        from rbplatform.train import sarsa

        return sarsa.run(config, output_dir, _open_run)
    # torch, torchrl and MLflow load only now: --help, --cfg and a bad value answer at once
    import torch

    from rbplatform.train.artifacts import log_bolts, log_config, log_learning_curve
    from rbplatform.train.config import flatten
    from rbplatform.train.launchers import current_job_cores
    from rbplatform.train.ppo import train, update_threads
    from rbplatform.train.setup import build_setup, build_trainee

    torch.set_num_threads(config.threads)
    config.update_threads = update_threads(config.update_threads, cores=current_job_cores())
    setup = build_setup(config)
    agent = build_trainee(config, setup)
    tracker = _open_run(config, setup, state)
    with tracker.ending():
        if not tracker.resumed:
            tracker.log_params(flatten(config.as_dict()))
            log_config(tracker, config.as_dict())
            log_bolts(tracker, setup.bolts)
        kind = "resumed" if tracker.resumed else "new"
        print(f"rbp-train: MLflow run {tracker.run_id} ({kind}) in {tracker.uri}")
        result = train(
            config,
            output_dir,
            setup=setup,
            agent=agent,
            tracker=tracker,
            resume=state,
            progress=config.progress,
        )
        if state is not None and result.updates == state.update:  # the run had already reached its budget
            print(f"rbp-train: nothing to do: the checkpoint already has {result.frames} frames")
            evaluation = {}
        else:
            log_learning_curve(tracker, result.history, setup.bolt_names, output_dir)
            tracker.log_artifact(result.checkpoint, "checkpoints")
            evaluation = _evaluate_and_log(config, result, tracker, output_dir)
    print(
        f"rbp-train: done: {result.frames} frames, {result.updates} updates; checkpoint {result.checkpoint}"
    )
    print(
        f"rbp-train: see it with `make dashboard` or `mlflow ui --backend-store-uri {tracker.uri}`"
        f" (run {tracker.run_id})"
    )
    return evaluation


def _prepare(cfg: DictConfig) -> tuple[TrainConfig, ckpt.Checkpoint | None, Path]:
    """The checked config, the checkpoint to continue from (``resume=``) and the run's output folder."""
    if not cfg.get("resume"):
        output_dir = Path(HydraConfig.get().runtime.output_dir) if HydraConfig.initialized() else Path.cwd()
        return resolve(cfg), None, output_dir
    from rbplatform.train import checkpoint as ckpt

    state = ckpt.load(cfg.resume)
    config = TrainConfig.from_dict(state.config)
    if _overridden("algo.total_frames"):
        config.algo.total_frames = int(cfg.algo.total_frames)
    config.progress = bool(cfg.progress)
    config.resume = None
    check(config)
    return config, state, ckpt.find(cfg.resume).parent.parent


def _open_run(config: TrainConfig, setup: Setup, state: ckpt.Checkpoint | None) -> Tracker:
    """The MLflow run: a new one (nested under its sweep's parent), or the checkpoint's, re-opened."""
    from rbplatform.train.tracking import SWEEP_TAG, Tracker, plugin_tags, start_tags, sweep_parent

    logger = config.logger
    tags = {
        "rbp.env": config.env.id,
        "rbp.bolts": ",".join(setup.bolt_names),
        **plugin_tags(setup.plugins_used),
    }
    hc = HydraConfig.get() if HydraConfig.initialized() else None
    if hc is not None and hc.mode == RunMode.MULTIRUN:
        tags[SWEEP_TAG] = str(hc.sweep.dir)
        tags["rbp.sweep_job"] = str(hc.job.num)
    tags = start_tags(tags)
    if state is None and SWEEP_TAG in tags:
        parent = sweep_parent(
            Tracker.client_for(logger.tracking_uri), logger.experiment_name, tags[SWEEP_TAG]
        )
        if parent:
            tags["mlflow.parentRunId"] = parent
    run_id = state.run_id if state else None
    return Tracker(
        logger.tracking_uri, logger.experiment_name, run_id=run_id, run_name=logger.run_name, tags=tags
    )


def _overridden(key: str) -> bool:
    if not HydraConfig.initialized():
        return False
    return any(o.split("=", 1)[0].lstrip("+~") == key for o in HydraConfig.get().overrides.task)


def _evaluate_and_log(
    config: TrainConfig, result: TrainResult, tracker: Tracker, output_dir: Path
) -> dict[str, float]:
    """The end-of-training evaluation: ``eval/*`` metrics at the run's last step, and its GIF."""
    from rbplatform.train.artifacts import log_evaluation
    from rbplatform.train.policy_eval import evaluate_policy
    from rbplatform.train.recording import save_gif

    ev_cfg = config.eval
    if not ev_cfg.episodes:
        return {}
    seed = config.seed + 1_000_003
    ev = evaluate_policy(
        config, result.agent, result.setup, ev_cfg.episodes, ev_cfg.greedy, seed, ev_cfg.gif_episodes
    )
    if ev_cfg.gif_episodes and not ev.frames:
        plugin = config.env.plugin
        print(f"rbp-train: the {plugin!r} environment cannot draw itself (no render_frames hook): no GIF")
    gif = save_gif(ev.frames, Path(output_dir) / "eval.gif")
    metrics = ev.metrics()
    log_evaluation(tracker, metrics, result.frames, gif)
    print(ev.report())
    return metrics


@hydra.main(version_base=None, config_path=configs.CORE_SEARCH_PATH, config_name=configs.PRIMARY_CONFIG)
def _hydra_main(cfg: DictConfig) -> float | None:
    try:
        evaluation = run(cfg)
    except RbpError as exc:
        print(f"rbp-train: error: {exc}", file=sys.stderr)
        sys.exit(2)
    return evaluation.get("eval/success_rate")


def main() -> None:
    """Console entry point of ``rbp-train``."""
    signal.signal(signal.SIGTERM, _terminate)
    try:
        configs.register_search_path()  # the installed config packages join Hydra's search path
    except RbpError as exc:
        print(f"rbp-train: error: {exc}", file=sys.stderr)
        sys.exit(2)
    _hydra_main()


if __name__ == "__main__":
    main()
