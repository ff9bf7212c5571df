"""PPO on torchrl: a collector, GAE, ``ClipPPOLoss`` and Adam, with checkpoints and MLflow metrics.

Read top to bottom, :func:`train` is the whole algorithm (as in torchrl's ``sota-implementations/ppo``):
build the (bolted) environment and the agent, collect ``frames_per_batch`` frames, compute advantages,
run ``epochs`` passes of minibatch updates, log the batch's metrics, checkpoint every
``checkpoint.every`` updates.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs.utils import ExplorationType
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm import tqdm

from rbplatform.agents import ActorCritic
from rbplatform.agents.base import unrolled, with_memory
from rbplatform.train import checkpoint as ckpt
from rbplatform.train.config import ConfigError
from rbplatform.train.setup import Setup, build_agent, build_setup
from rbplatform.train.stats import Episodes, EpisodeStats, episode_metrics
from rbplatform.train.tracking import Tracker


@dataclass
class TrainResult:
    """What a finished (or interrupted) training run leaves behind."""

    checkpoint: Path
    frames: int
    updates: int
    episodes: int
    history: list[dict[str, float]] = field(default_factory=list)
    run_id: str | None = None
    setup: Setup | None = None
    agent: Any = None


def _agent_env(make_env: Callable[..., Any], memory: int, **kwargs: Any):
    return with_memory(make_env(**kwargs), memory)


def make_collector(cfg: dict[str, Any], setup: Setup, agent: ActorCritic, frames: int, seed: int):
    """One in-process collector, or ``algo.collector_workers`` synchronous worker processes."""
    policy = agent.acting_policy
    algo = cfg["algo"]
    workers = int(algo.get("collector_workers", 1))
    common = dict(
        frames_per_batch=algo["frames_per_batch"],
        total_frames=frames,
        exploration_type=ExplorationType.RANDOM,
        auto_register_policy_transforms=False,
        # no per-step casts (policy and env share the device), no trajectory ids (the episode statistics
        # read done flags), and the policy is ours (no output-spec checks)
        device=cfg.get("device", "cpu"),
        trust_policy=True,
    )
    if workers <= 1:
        env = agent.wrap_env(setup.make_env(seed=seed))
        return Collector(env, policy, track_traj_ids=False, **common)
    per_worker = cfg["env"]["num_envs"] // workers
    factories = [
        partial(_agent_env, setup.make_env, agent.memory, num_envs=per_worker, seed=seed + 1000 * i)
        for i in range(workers)
    ]
    return MultiSyncCollector(factories, policy, num_threads=1, cat_results=0, **common)


def update_threads(setting: int | str, parallel_jobs: int = 1) -> int:
    """Torch threads for advantages and minibatch updates; ``auto``: the cores this process may use,
    shared by ``parallel_jobs`` jobs running side by side, at most 2 (more gave nothing at this size)."""
    if setting != "auto":
        try:
            threads = int(setting)
        except (TypeError, ValueError):
            threads = 0
        if threads < 1:
            raise ConfigError(f"update_threads must be a positive integer or 'auto', got {setting!r}")
        return threads
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return max(1, min(2, cores // max(parallel_jobs, 1)))


@contextlib.contextmanager
def torch_threads(n: int):
    """Run the block on ``n`` torch threads, then go back to the process's setting."""
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def annealed(start: float, final: float | None, frames: int, over: int) -> float:
    """Linear from ``start`` to ``final`` over the first ``over`` frames (``final=None``: constant)."""
    if final is None or over <= 0:
        return start
    return start + (final - start) * min(frames / over, 1.0)


def minibatch_keys(loss_module: ClipPPOLoss) -> list[Any]:
    """What the loss reads from a minibatch once advantages are in the batch.

    Indexing a minibatch costs per key, and most of a batch (the ``next`` observations) is only GAE's.
    Cutting the batch to ``loss_module.in_keys`` alone would drop ``advantage`` and ``value_target``, and
    the loss would then silently recompute GAE on every minibatch.
    """
    keys = loss_module.tensor_keys
    wanted = [k for k in loss_module.in_keys if not (isinstance(k, tuple) and k[0] == "next")]
    wanted += [keys.advantage, keys.value_target, keys.sample_log_prob, keys.action]
    return list(dict.fromkeys(wanted))


def train(
    cfg: dict[str, Any],
    output_dir: str | Path,
    tracker: Tracker | None = None,
    resume: ckpt.Checkpoint | None = None,
    on_batch: Callable[[Episodes, dict[str, float]], bool | None] | None = None,
    progress: bool = True,
    setup: Setup | None = None,
) -> TrainResult:
    """Run PPO as ``cfg`` says; ``on_batch(episodes, metrics)`` returning True stops early."""
    algo, seed = cfg["algo"], int(cfg["seed"])
    torch.manual_seed(seed)
    np.random.seed(seed)
    checkpoint_dir = Path(output_dir) / "checkpoints"

    # environment, bolts and agent
    setup = setup or build_setup(cfg)
    probe = setup.make_env(num_envs=1, seed=seed)
    agent = build_agent(cfg, probe)
    probe.close()
    chunk = int(algo["recurrence"]) if agent.memory else 1  # minibatches of chunks of consecutive frames
    steps = int(algo["frames_per_batch"]) // int(cfg["env"]["num_envs"])
    if steps % chunk or int(algo["minibatch_size"]) % chunk:
        raise ConfigError(
            f"algo.recurrence={chunk} must divide the steps per environment in a batch ({steps}) "
            f"and algo.minibatch_size={algo['minibatch_size']}"
        )

    # the PPO loss, advantages and optimiser
    loss_module = ClipPPOLoss(
        actor_network=agent.policy,
        critic_network=agent.value,
        clip_epsilon=algo["clip_epsilon"],
        entropy_coeff=algo["entropy_coeff"],
        critic_coeff=algo["critic_coeff"],
        loss_critic_type=algo["loss_critic_type"],
        normalize_advantage=algo["normalize_advantage"],
        functional=False,  # no target networks in PPO: use the modules as they are, no parameter swaps
    )
    advantage = GAE(
        gamma=algo["gamma"], lmbda=algo["gae_lambda"], value_network=agent.value, deactivate_vmap=True
    )
    # fused: Adam's update of all parameters in one kernel (the same update; at this model size the
    # per-parameter and per-op dispatch otherwise costs more than the arithmetic: 268 -> 91 µs a step)
    parameters = list(agent.parameters())
    optimizer = torch.optim.Adam(parameters, lr=algo["lr"], eps=algo["adam_eps"], fused=True)
    loss_keys = minibatch_keys(loss_module)
    threads_for_updates = update_threads(cfg.get("update_threads", "auto"))

    # where we start from: nothing, or the last checkpoint of a killed run
    update = frames = episodes_seen = 0
    history: list[dict[str, float]] = []
    if resume is not None:
        agent.network.load_state_dict(resume.network)
        optimizer.load_state_dict(resume.optimizer)
        update, frames, episodes_seen = resume.update, resume.frames, resume.episodes
        history = list(resume.history)
        ckpt.restore_rng(resume.rng)
        if tracker:
            tracker.replay(resume.pending_metrics)
    total_frames = int(algo["total_frames"])
    fpb = int(algo["frames_per_batch"])
    remaining = max(0, -(-(total_frames - frames) // fpb) * fpb)
    if remaining == 0:
        return TrainResult(
            ckpt.find(checkpoint_dir), frames, update, episodes_seen, history, None, setup, agent
        )

    collector = make_collector(cfg, setup, agent, remaining, seed + 7919 * update)
    stats = EpisodeStats(len(setup.bolts))
    every = int(cfg["checkpoint"]["every"])
    bar = tqdm(total=total_frames, initial=frames, unit="frames", disable=not progress, dynamic_ncols=True)
    last_path: Path | None = None

    def save_checkpoint() -> Path:
        state = ckpt.Checkpoint(
            config=cfg,
            network=agent.network.state_dict(),
            optimizer=optimizer.state_dict(),
            update=update,
            frames=frames,
            episodes=episodes_seen,
            run_id=tracker.run_id if tracker else None,
            history=history,
            rng=ckpt.capture_rng(),
            pending_metrics=tracker.pending() if tracker else [],
        )
        path = ckpt.save(state, checkpoint_dir)
        if tracker:  # MLflow holds exactly the metrics up to this checkpoint; if a kill comes between the
            tracker.flush()  # save and this flush, the resumed run writes them from the checkpoint
        return path

    anneal_over = int(algo.get("anneal_frames") or total_frames)

    def set_schedules() -> None:
        """Learning rate and entropy bonus for the coming update, from the frames seen so far."""
        lr = annealed(algo["lr"], algo.get("lr_final"), frames, anneal_over)
        for group in optimizer.param_groups:
            group["lr"] = lr
        entropy = annealed(algo["entropy_coeff"], algo.get("entropy_coeff_final"), frames, anneal_over)
        loss_module.entropy_coeff.fill_(entropy)

    try:
        tick = time.perf_counter()
        for data in collector:
            set_schedules()
            data = data.reshape(-1, data.shape[-1]) if data.ndim > 2 else data
            episodes = stats.update(data)
            batch_frames = data.numel()

            # more threads pay off at 256 frames a pass (the collector's 16 do better on one)
            with torch_threads(threads_for_updates):
                with torch.no_grad():
                    advantage(data)
                # minibatches of frames; for an agent with memory, of chunks of consecutive frames of one env
                flat = (data.reshape(-1, chunk) if chunk > 1 else data.reshape(-1)).select(*loss_keys)
                terms: dict[str, list[torch.Tensor]] = {}
                grad_norms = []
                for _ in range(algo["epochs"]):
                    for idx in torch.randperm(flat.shape[0]).split(algo["minibatch_size"] // chunk):
                        with unrolled(agent.network) if agent.memory else contextlib.nullcontext():
                            loss_td = loss_module(flat[idx])
                        loss = loss_td["loss_objective"] + loss_td["loss_critic"] + loss_td["loss_entropy"]
                        optimizer.zero_grad(set_to_none=True)
                        loss.backward()
                        grad_norms.append(
                            torch.nn.utils.clip_grad_norm_(parameters, algo["max_grad_norm"], foreach=True)
                        )
                        optimizer.step()
                        for key in (
                            "loss_objective",
                            "loss_critic",
                            "loss_entropy",
                            "entropy",
                            "kl_approx",
                            "clip_fraction",
                            "explained_variance",
                        ):
                            if key in loss_td:
                                terms.setdefault(key, []).append(loss_td[key].detach())
            collector.update_policy_weights_()

            update += 1
            frames += batch_frames
            episodes_seen += len(episodes)
            now = time.perf_counter()
            metrics = {
                "train/fps": batch_frames / (now - tick),
                "train/episodes": float(episodes_seen),
                "train/grad_norm": torch.stack(grad_norms).mean().item(),
                "train/lr": optimizer.param_groups[0]["lr"],
                "train/entropy_coeff": float(loss_module.entropy_coeff),
                **{f"train/{k}": torch.stack(v).mean().item() for k, v in terms.items()},
                **episode_metrics(episodes, setup.bolt_names, "train/", count_possible=setup.count_possible),
            }
            tick = now
            history.append({"frames": frames, "episodes": episodes_seen, **metrics})
            if tracker:
                tracker.log_metrics(metrics, step=frames)
            bar.update(batch_frames)
            bar.set_postfix(_postfix(metrics), refresh=False)

            stop = bool(on_batch(episodes, metrics)) if on_batch else False
            if update % every == 0 or frames >= total_frames or stop:
                last_path = save_checkpoint()
            if stop:
                break
    finally:
        bar.close()
        collector.shutdown()
    if last_path is None or update % every:
        last_path = save_checkpoint()
    run_id = tracker.run_id if tracker else None
    return TrainResult(last_path, frames, update, episodes_seen, history, run_id, setup, agent)


def _postfix(metrics: dict[str, float]) -> dict[str, str]:
    shown = {"fps": f"{metrics['train/fps']:.0f}"}
    if "train/success_rate" in metrics:
        shown["success"] = f"{metrics['train/success_rate']:.2f}"
    if "train/bolt_satisfaction" in metrics:
        shown["bolt"] = f"{metrics['train/bolt_satisfaction']:.2f}"
    return shown
