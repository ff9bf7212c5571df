"""PPO on torchrl, read top to bottom as CleanRL's ``ppo.py``: collect, advantage, update, log, checkpoint.

:func:`train` is the whole algorithm: a collector gathers ``algo.frames_per_batch`` frames of the (bolted)
environment, :class:`Learner` computes GAE advantages and runs ``algo.epochs`` passes of minibatch updates
of torchrl's ``ClipPPOLoss``, the batch's metrics go to MLflow, and every ``checkpoint.every`` updates the
whole state is saved so that a killed run continues where it stopped.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs.utils import ExplorationType
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm import tqdm

from rbplatform.agents import ActorCritic
from rbplatform.agents.base import unrolled, with_memory
from rbplatform.bolt_tables import BoltTables
from rbplatform.bolts import MultiBolt
from rbplatform.train import checkpoint as ckpt
from rbplatform.train.config import PPOConfig, TrainConfig
from rbplatform.train.counterfactual import CounterfactualCritic
from rbplatform.train.launchers import usable_cores
from rbplatform.train.setup import Setup, build_setup, build_trainee
from rbplatform.train.stats import Episodes, EpisodeStats, episode_metrics
from rbplatform.train.tracking import Tracker

LOSS_TERMS = (
    "loss_objective",
    "loss_critic",
    "loss_entropy",
    "entropy",
    "kl_approx",
    "clip_fraction",
    "explained_variance",
    "loss_counterfactual",
)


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


@dataclass
class Progress:
    """How far a run has come: the counters and learning curve a checkpoint carries."""

    update: int = 0
    frames: int = 0
    episodes: int = 0
    history: list[dict[str, float]] = field(default_factory=list)


def train(
    cfg: TrainConfig,
    output_dir: str | Path,
    *,
    setup: Setup | None = None,
    agent: ActorCritic | None = None,
    tracker: Tracker | None = None,
    resume: ckpt.Checkpoint | None = None,
    on_batch: Callable[[Episodes, dict[str, float]], bool | None] | None = None,
    progress: bool = True,
) -> TrainResult:
    """Run PPO as ``cfg`` says; ``on_batch(episodes, metrics)`` returning True stops early."""
    algo = cfg.algo
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    checkpoint_dir = Path(output_dir) / "checkpoints"
    if setup is None or agent is None:
        setup = setup or build_setup(cfg)
        agent = agent or build_trainee(cfg, setup)
    counterfactual = counterfactual_critic(algo, agent, setup)
    learner = Learner(algo, agent, update_threads(cfg.update_threads), counterfactual)
    if counterfactual is not None:  # the learner replays the frames' fluents (agents still never read them)
        setup = dataclasses.replace(setup, make_env=partial(setup.make_env, keep_fluents=True))
    done = Progress()
    if resume is not None:
        done = learner.restore(resume, tracker)
    remaining = -(-(algo.total_frames - done.frames) // algo.frames_per_batch) * algo.frames_per_batch
    if remaining <= 0:
        path = ckpt.find(checkpoint_dir)
        return TrainResult(path, done.frames, done.update, done.episodes, done.history, None, setup, agent)

    def save() -> Path:
        return save_checkpoint(cfg, learner, done, tracker, checkpoint_dir)

    collector = make_collector(cfg, setup, agent, remaining, cfg.seed + 7919 * done.update)
    stats = EpisodeStats(len(setup.bolts))
    bar = tqdm(total=algo.total_frames, initial=done.frames, unit="frames", disable=not progress)
    saved: Path | None = None
    try:
        tick = time.perf_counter()
        for batch in collector:
            # collect
            batch = batch.reshape(-1, batch.shape[-1]) if batch.ndim > 2 else batch
            episodes = stats.update(batch)
            # advantage and update
            learner.set_schedules(done.frames)
            losses = learner.update(batch)
            collector.update_policy_weights_()
            # log
            done.update += 1
            done.frames += batch.numel()
            done.episodes += len(episodes)
            now = time.perf_counter()
            metrics = {
                "train/fps": batch.numel() / (now - tick),
                "train/episodes": float(done.episodes),
                **learner.schedule_metrics(),
                **losses,
                **episode_metrics(episodes, setup.bolt_names, "train/", count_possible=setup.count_possible),
            }
            tick = now
            done.history.append({"frames": done.frames, "episodes": done.episodes, **metrics})
            if tracker:
                tracker.log_metrics(metrics, step=done.frames)
            bar.update(batch.numel())
            bar.set_postfix(_postfix(metrics), refresh=False)
            # checkpoint
            stop = bool(on_batch(episodes, metrics)) if on_batch else False
            if done.update % cfg.checkpoint.every == 0 or done.frames >= algo.total_frames or stop:
                saved = save()
            if stop:
                break
    finally:
        bar.close()
        collector.shutdown()
    if saved is None or done.update % cfg.checkpoint.every:
        saved = save()
    run_id = tracker.run_id if tracker else None
    return TrainResult(saved, done.frames, done.update, done.episodes, done.history, run_id, setup, agent)


class Learner:
    """The PPO loss, GAE, Adam and the schedules of one run: what turns a batch into an update."""

    def __init__(
        self,
        algo: PPOConfig,
        agent: ActorCritic,
        threads: int,
        counterfactual: CounterfactualCritic | None = None,
    ):
        self.algo = algo
        self.agent = agent
        self.counterfactual = counterfactual
        self.threads = threads  # torch threads for advantages and minibatch updates
        self.chunk = algo.recurrence if agent.memory else 1  # minibatches of chunks of consecutive frames
        self.loss = ClipPPOLoss(
            actor_network=agent.policy,
            critic_network=agent.value,
            clip_epsilon=algo.clip_epsilon,
            entropy_coeff=algo.entropy_coeff,
            critic_coeff=algo.critic_coeff,
            loss_critic_type=algo.loss_critic_type,
            normalize_advantage=algo.normalize_advantage,
            functional=False,  # no target networks in PPO: use the modules as they are, no parameter swaps
        )
        self.advantage = GAE(
            gamma=algo.gamma, lmbda=algo.gae_lambda, value_network=agent.value, deactivate_vmap=True
        )
        self.parameters = list(agent.parameters())
        # fused: Adam's update of every parameter in one kernel (the same update, less dispatch)
        self.optimizer = torch.optim.Adam(self.parameters, lr=algo.lr, eps=algo.adam_eps, fused=True)
        self.keys = minibatch_keys(self.loss) + (counterfactual.keys if counterfactual else [])
        self.anneal_over = algo.anneal_frames or algo.total_frames

    def set_schedules(self, frames: int) -> None:
        """Learning rate and entropy bonus for the coming update, from the frames seen so far."""
        algo = self.algo
        for group in self.optimizer.param_groups:
            group["lr"] = annealed(algo.lr, algo.lr_final, frames, self.anneal_over)
        self.loss.entropy_coeff.fill_(
            annealed(algo.entropy_coeff, algo.entropy_coeff_final, frames, self.anneal_over)
        )

    def schedule_metrics(self) -> dict[str, float]:
        return {
            "train/lr": self.optimizer.param_groups[0]["lr"],
            "train/entropy_coeff": float(self.loss.entropy_coeff),
        }

    def update(self, batch: TensorDictBase) -> dict[str, float]:
        """GAE advantages, then ``epochs`` passes of minibatch updates; the mean loss terms."""
        terms: dict[str, list[torch.Tensor]] = {}
        grad_norms = []
        with torch_threads(self.threads):
            with torch.no_grad():
                self.advantage(batch)
            for minibatch in self._minibatches(batch):
                with unrolled(self.agent.network) if self.agent.memory else contextlib.nullcontext():
                    out = self.loss(minibatch)
                loss = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
                if self.counterfactual is not None:
                    out["loss_counterfactual"] = self.counterfactual.loss(minibatch)
                    loss = loss + out["loss_counterfactual"]
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                grad_norms.append(
                    torch.nn.utils.clip_grad_norm_(self.parameters, self.algo.max_grad_norm, foreach=True)
                )
                self.optimizer.step()
                for key in LOSS_TERMS:
                    if key in out:
                        terms.setdefault(key, []).append(out[key].detach())
        return {
            "train/grad_norm": torch.stack(grad_norms).mean().item(),
            **{f"train/{k}": torch.stack(v).mean().item() for k, v in terms.items()},
        }

    def _minibatches(self, batch: TensorDictBase) -> Iterator[TensorDictBase]:
        """Shuffled minibatches of frames (for an agent with memory, of chunks of one env's frames)."""
        chunk = self.chunk
        flat = (batch.reshape(-1, chunk) if chunk > 1 else batch.reshape(-1)).select(*self.keys)
        for _ in range(self.algo.epochs):
            yield from (
                flat[i] for i in torch.randperm(flat.shape[0]).split(self.algo.minibatch_size // chunk)
            )

    def restore(self, state: ckpt.Checkpoint, tracker: Tracker | None) -> Progress:
        """Continue from a checkpoint: weights, optimiser, random generators, unlogged metrics."""
        self.agent.network.load_state_dict(state.network)
        self.optimizer.load_state_dict(state.optimizer)
        ckpt.restore_rng(state.rng)
        if tracker:
            tracker.replay(state.pending_metrics)
        return Progress(state.update, state.frames, state.episodes, list(state.history))


def counterfactual_critic(algo: PPOConfig, agent: ActorCritic, setup: Setup) -> CounterfactualCritic | None:
    """The counterfactual critic loss ``algo.counterfactual_coeff`` asks for (None: off, or no bolts)."""
    if not algo.counterfactual_coeff or not setup.bolts:
        return None
    tables = BoltTables(MultiBolt(setup.bolts))
    return CounterfactualCritic(
        agent, tables, algo.gamma, algo.counterfactual_coeff, algo.counterfactual_states
    )


def save_checkpoint(
    cfg: TrainConfig, learner: Learner, done: Progress, tracker: Tracker | None, directory: Path
) -> Path:
    """Save the run's state; MLflow then holds exactly the metrics up to this checkpoint."""
    state = ckpt.Checkpoint(
        config=cfg.as_dict(),
        network=learner.agent.network.state_dict(),
        optimizer=learner.optimizer.state_dict(),
        update=done.update,
        frames=done.frames,
        episodes=done.episodes,
        run_id=tracker.run_id if tracker else None,
        history=done.history,
        rng=ckpt.capture_rng(),
        pending_metrics=tracker.pending() if tracker else [],
    )
    path = ckpt.save(state, directory)
    if tracker:  # a kill between the save and this flush: the resumed run writes them from the checkpoint
        tracker.flush()
    return path


def _agent_env(make_env: Callable[..., Any], memory: int, **kwargs: Any):
    return with_memory(make_env(**kwargs), memory)


def make_collector(cfg: TrainConfig, setup: Setup, agent: ActorCritic, frames: int, seed: int):
    """One in-process collector, ``algo.collector_workers`` synchronous worker processes, or as many
    workers of a distributed collector (``algo.collector``: :mod:`rbplatform.train.distributed`)."""
    algo = cfg.algo
    common = dict(
        frames_per_batch=algo.frames_per_batch,
        total_frames=frames,
        exploration_type=ExplorationType.RANDOM,
        auto_register_policy_transforms=False,
        # no per-step casts (policy and env share the device), no trajectory ids (the episode statistics
        # read done flags), and the policy is ours (no output-spec checks)
        device=cfg.device,
        trust_policy=True,
    )
    if algo.collector_workers <= 1 and algo.collector == "local":
        env = agent.wrap_env(setup.make_env(seed=seed))
        return Collector(env, agent.acting_policy, track_traj_ids=False, **common)
    per_worker = cfg.env.num_envs // algo.collector_workers
    factories = [
        partial(_agent_env, setup.make_env, agent.memory, num_envs=per_worker, seed=seed + 1000 * i)
        for i in range(algo.collector_workers)
    ]
    if algo.collector != "local":
        from rbplatform.train.distributed import distributed_collector

        worker = dict(track_traj_ids=False, auto_register_policy_transforms=False, trust_policy=True)
        device = common.pop("device")
        for key in ("auto_register_policy_transforms", "trust_policy"):
            common.pop(key)
        return distributed_collector(
            algo.collector, factories, agent.acting_policy, worker, device=device, **common
        )
    return MultiSyncCollector(factories, agent.acting_policy, num_threads=1, cat_results=0, **common)


def update_threads(setting: int | str, parallel_jobs: int = 1, cores: int | None = None) -> int:
    """Torch threads for advantages and minibatch updates; ``auto``: the job's ``cores`` (by default the
    cores this process may use, shared by ``parallel_jobs`` jobs running side by side), at most 2
    (docs/benchmarks.md: more gave nothing at this size). :mod:`rbplatform.train.launchers` counts a sweep
    job's cores for each Hydra launcher."""
    if setting != "auto":
        return int(setting)
    if cores is None:
        cores = usable_cores() // max(parallel_jobs, 1)
    return max(1, min(2, cores))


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


def _postfix(metrics: dict[str, float]) -> dict[str, str]:
    shown = {"fps": f"{metrics['train/fps']:.0f}"}
    if "train/success_rate" in metrics:
        shown["success"] = f"{metrics['train/success_rate']:.2f}"
    if "train/bolt_satisfaction" in metrics:
        shown["bolt"] = f"{metrics['train/bolt_satisfaction']:.2f}"
    return shown
