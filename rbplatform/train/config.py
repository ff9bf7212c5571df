"""The typed configuration of ``rbp-train``: dataclasses registered in Hydra's ConfigStore, and its checks.

``conf/config.yaml`` starts from the schema :class:`TrainConfig` (stored as ``rbp_schema``), so Hydra
refuses a key that does not exist (``algo.lrr=0.1``) or a value of the wrong type (``algo.lr=fast``) while
composing, and the YAML files give the values. :func:`resolve` turns the composed config into a
:class:`TrainConfig` and :func:`check` refuses values no run can use — before anything is written, with one
line that names the key, the bad value and what is allowed.

Plugin options (``env.options``, ``agent.options``, ``translator.options``) and bolt specs
(``bolt.specs``) are free-form: the plugins check them.

``algo`` is a choice: ``algo=ppo`` (:class:`PPOConfig`) or ``algo=sarsa`` (:class:`SarsaConfig`, the
papers' tabular Sarsa(λ)); each ``conf/algo`` file starts from its schema (``ppo_schema``,
``sarsa_schema`` in the group ``algo``), and ``algo.name`` says which one a saved config is.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from rbplatform.errors import RbpError

SCHEMA = "rbp_schema"
LOSS_CRITIC_TYPES = ("l1", "l2", "smooth_l1")
TRACES = ("replacing", "accumulating")
COLLECTORS = ("local", "distributed", "ray")  # algo.collector (rbplatform.train.distributed)


class ConfigError(RbpError):
    """A configuration that cannot be run, with the key that is wrong."""


@dataclass
class EnvConfig:
    """``env``: the ``rbplatform.envs`` plugin, the level, how many sub-environments, the plugin's options."""

    plugin: str = MISSING
    id: str = MISSING
    num_envs: int = MISSING
    options: dict[str, Any] = field(default_factory=dict)


@dataclass
class PluginConfig:
    """``translator`` / ``agent``: a plugin and the options its factory takes."""

    plugin: str = MISSING
    options: dict[str, Any] = field(default_factory=dict)


@dataclass
class FluentsConfig:
    """``fluents``: the ``rbplatform.fluents`` plugin grounding the bolts' atoms."""

    plugin: str = MISSING


@dataclass
class BoltConfig:
    """``bolt``: the bolts (``specs``), the plugin building them, the defaults every spec may override."""

    specs: list[Any] = field(default_factory=list)
    plugin: str = "rules"
    reward_mode: str = "terminal"
    reward: Any = 1.0  # one number, or one per rule
    violation: float = 0.0
    terminate_on_violation: bool = False
    shaping_base: str = "terminal"
    count_possible: bool = True
    shield: bool = False  # mask the actions that would make a bolt unsatisfiable (rbplatform.shield)


@dataclass
class PPOConfig:
    """``algo``: PPO (torchrl's ``ClipPPOLoss`` and ``GAE``) and its schedules."""

    name: str = "ppo"
    total_frames: int = MISSING
    frames_per_batch: int = MISSING
    minibatch_size: int = MISSING
    epochs: int = MISSING
    lr: float = MISSING
    adam_eps: float = MISSING
    gamma: float = MISSING
    gae_lambda: float = MISSING
    clip_epsilon: float = MISSING
    entropy_coeff: float = MISSING
    critic_coeff: float = MISSING
    loss_critic_type: str = MISSING
    normalize_advantage: bool = MISSING
    max_grad_norm: float = MISSING
    recurrence: int = MISSING
    collector_workers: int = 1
    collector: str = "local"  # local, distributed (torch.distributed workers) or ray (Ray actors)
    lr_final: float | None = None
    entropy_coeff_final: float | None = None
    anneal_frames: int | None = None
    counterfactual_coeff: float = 0.0  # critic loss at other automaton states (train.counterfactual)
    counterfactual_states: int = 2  # automaton states sampled per frame for it


@dataclass
class SarsaConfig:
    """``algo=sarsa``: tabular Sarsa(λ) over the discrete observations × automaton states
    (:mod:`rbplatform.train.sarsa`); it stops at ``total_frames`` or ``total_episodes``, whichever first."""

    name: str = "sarsa"
    total_frames: int = MISSING
    total_episodes: int | None = None
    frames_per_batch: int = MISSING  # frames between logged metrics
    alpha: float = MISSING  # step size
    gamma: float = MISSING
    trace_decay: float = MISSING  # λ
    traces: str = MISSING  # replacing or accumulating
    trace_length: int = MISSING  # visits a trace keeps per sub-environment (older ones have decayed away)
    epsilon: float = MISSING  # ε-greedy exploration, annealed linearly to epsilon_final
    epsilon_final: float | None = None
    anneal_episodes: int | None = None  # over this many episodes (null: total_episodes, else no annealing)
    initial_q: float = 0.0
    in_keys: list[str] | None = None  # the observations making the state (null: every discrete one)
    max_table: int = 50_000_000  # entries of the Q-table at most


ALGOS = {"ppo": PPOConfig, "sarsa": SarsaConfig}


@dataclass
class LoggerConfig:
    """``logger``: the MLflow store and experiment."""

    tracking_uri: str = MISSING
    experiment_name: str = MISSING
    run_name: str | None = None


@dataclass
class CheckpointConfig:
    every: int = MISSING  # updates between checkpoints


@dataclass
class EvalConfig:
    """``eval``: the evaluation of the final policy."""

    episodes: int = MISSING
    greedy: bool = MISSING
    gif_episodes: int = MISSING


@dataclass
class TrainConfig:
    """Everything one ``rbp-train`` run is made of."""

    env: EnvConfig = field(default_factory=EnvConfig)
    translator: PluginConfig = field(default_factory=PluginConfig)
    fluents: FluentsConfig = field(default_factory=FluentsConfig)
    bolt: BoltConfig = field(default_factory=BoltConfig)
    agent: PluginConfig = field(default_factory=PluginConfig)
    algo: Any = MISSING  # PPOConfig or SarsaConfig (the conf/algo file's schema)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    checkpoint: CheckpointConfig = field(default_factory=CheckpointConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    seed: int = MISSING
    device: str = MISSING
    threads: int = MISSING  # torch threads per process
    update_threads: Any = MISSING  # a positive number or "auto"
    progress: bool = MISSING
    resume: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """Plain containers (checkpoints, MLflow params and artifacts)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrainConfig:
        """A config from :meth:`as_dict` (e.g. a checkpoint's), checked against the schema."""
        return _typed(dict(data))


ConfigStore.instance().store(name=SCHEMA, node=TrainConfig)
ConfigStore.instance().store(group="algo", name="ppo_schema", node=PPOConfig)
ConfigStore.instance().store(group="algo", name="sarsa_schema", node=SarsaConfig)


def _typed(cfg: Any) -> TrainConfig:
    try:
        algo = cfg.get("algo") if isinstance(cfg, Mapping | DictConfig) else None
        name = algo.get("name", "ppo") if isinstance(algo, Mapping | DictConfig) else "ppo"
        if name not in ALGOS:
            raise ConfigError(f"algo.name={name!r}: must be one of {', '.join(ALGOS)}")
        schema = OmegaConf.structured(TrainConfig)
        schema.algo = OmegaConf.structured(ALGOS[name])
        return OmegaConf.to_object(OmegaConf.merge(schema, cfg))
    except OmegaConfBaseException as exc:
        raise ConfigError(f"bad configuration: {exc}".splitlines()[0]) from None


def resolve(cfg: DictConfig) -> TrainConfig:
    """The composed config as a checked :class:`TrainConfig` (interpolations resolved), or one ConfigError."""
    missing = sorted(k for k in OmegaConf.missing_keys(cfg) if not k.startswith("hydra."))
    if missing:
        raise ConfigError(
            f"missing value for {', '.join(missing)}: set it on the command line, e.g. {missing[0]}=..."
        )
    try:
        data = OmegaConf.to_container(cfg, resolve=True)
    except OmegaConfBaseException as exc:
        raise ConfigError(f"bad configuration: {exc}".splitlines()[0]) from None
    data.pop("hydra", None)
    config = _typed(data)
    check(config)
    return config


def _need(ok: bool, key: str, value: Any, allowed: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={value!r}: {allowed}")


def check(cfg: TrainConfig) -> None:
    """Refuse, with one line naming the key, every value no run can use."""
    if isinstance(cfg.algo, SarsaConfig):
        _check_sarsa(cfg)
        return
    algo, env = cfg.algo, cfg.env
    for key, value in (
        ("algo.total_frames", algo.total_frames),
        ("algo.frames_per_batch", algo.frames_per_batch),
        ("algo.minibatch_size", algo.minibatch_size),
        ("algo.epochs", algo.epochs),
        ("algo.recurrence", algo.recurrence),
        ("algo.collector_workers", algo.collector_workers),
        ("algo.counterfactual_states", algo.counterfactual_states),
        ("env.num_envs", env.num_envs),
        ("threads", cfg.threads),
        ("checkpoint.every", cfg.checkpoint.every),
    ):
        _need(value >= 1, key, value, "must be a whole number of at least 1")
    for key, value in (
        ("algo.lr", algo.lr),
        ("algo.adam_eps", algo.adam_eps),
        ("algo.clip_epsilon", algo.clip_epsilon),
        ("algo.max_grad_norm", algo.max_grad_norm),
    ):
        _need(value > 0, key, value, "must be a number greater than 0")
    for key, value in (("algo.gamma", algo.gamma), ("algo.gae_lambda", algo.gae_lambda)):
        _need(0 <= value <= 1, key, value, "must be between 0 and 1")
    for key, value in (
        ("algo.entropy_coeff", algo.entropy_coeff),
        ("algo.critic_coeff", algo.critic_coeff),
        ("algo.counterfactual_coeff", algo.counterfactual_coeff),
        ("eval.episodes", cfg.eval.episodes),
        ("eval.gif_episodes", cfg.eval.gif_episodes),
    ):
        _need(value >= 0, key, value, "must be 0 or more")
    for key, value in (
        ("algo.lr_final", algo.lr_final),
        ("algo.entropy_coeff_final", algo.entropy_coeff_final),
    ):
        _need(value is None or value >= 0, key, value, "must be 0 or more, or null (no annealing)")
    _need(
        algo.anneal_frames is None or algo.anneal_frames >= 1,
        "algo.anneal_frames",
        algo.anneal_frames,
        "must be a whole number of at least 1, or null (over algo.total_frames)",
    )
    _need(
        algo.loss_critic_type in LOSS_CRITIC_TYPES,
        "algo.loss_critic_type",
        algo.loss_critic_type,
        f"must be one of {', '.join(LOSS_CRITIC_TYPES)}",
    )
    threads = cfg.update_threads
    _need(
        threads == "auto" or (isinstance(threads, int) and not isinstance(threads, bool) and threads >= 1),
        "update_threads",
        threads,
        "must be 'auto' or a whole number of at least 1",
    )
    _need(
        algo.frames_per_batch % env.num_envs == 0,
        "algo.frames_per_batch",
        algo.frames_per_batch,
        f"must be a multiple of env.num_envs={env.num_envs}",
    )
    _need(
        algo.minibatch_size <= algo.frames_per_batch and algo.frames_per_batch % algo.minibatch_size == 0,
        "algo.minibatch_size",
        algo.minibatch_size,
        f"must divide algo.frames_per_batch={algo.frames_per_batch}",
    )
    _need(
        env.num_envs % algo.collector_workers == 0,
        "algo.collector_workers",
        algo.collector_workers,
        f"must divide env.num_envs={env.num_envs} (each worker steps as many sub-environments)",
    )
    _need(
        algo.collector in COLLECTORS,
        "algo.collector",
        algo.collector,
        f"must be one of {', '.join(COLLECTORS)}",
    )
    _check_device(cfg.device)


def _check_sarsa(cfg: TrainConfig) -> None:
    algo = cfg.algo
    for key, value in (
        ("algo.total_frames", algo.total_frames),
        ("algo.frames_per_batch", algo.frames_per_batch),
        ("algo.trace_length", algo.trace_length),
        ("algo.max_table", algo.max_table),
        ("env.num_envs", cfg.env.num_envs),
        ("threads", cfg.threads),
    ):
        _need(value >= 1, key, value, "must be a whole number of at least 1")
    for key, value in (
        ("algo.total_episodes", algo.total_episodes),
        ("algo.anneal_episodes", algo.anneal_episodes),
    ):
        _need(value is None or value >= 1, key, value, "must be a whole number of at least 1, or null")
    _need(0 < algo.alpha <= 1, "algo.alpha", algo.alpha, "must be in (0, 1]")
    for key, value in (
        ("algo.gamma", algo.gamma),
        ("algo.trace_decay", algo.trace_decay),
        ("algo.epsilon", algo.epsilon),
        ("algo.epsilon_final", algo.epsilon if algo.epsilon_final is None else algo.epsilon_final),
    ):
        _need(0 <= value <= 1, key, value, "must be between 0 and 1")
    _need(algo.traces in TRACES, "algo.traces", algo.traces, f"must be one of {', '.join(TRACES)}")
    _need(
        algo.frames_per_batch % cfg.env.num_envs == 0,
        "algo.frames_per_batch",
        algo.frames_per_batch,
        f"must be a multiple of env.num_envs={cfg.env.num_envs}",
    )
    _need(cfg.eval.episodes >= 0, "eval.episodes", cfg.eval.episodes, "must be 0 or more")
    _need(cfg.device == "cpu", "device", cfg.device, "algo=sarsa runs on cpu (a numpy table)")


def _check_device(device: str) -> None:
    import torch  # here, not at import: composing a config needs no torch

    try:
        parsed = torch.device(device)
    except (RuntimeError, TypeError):
        raise ConfigError(f"device={device!r}: not a torch device (e.g. cpu, cuda, cuda:0, mps)") from None
    if parsed.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError(f"device={device!r}: CUDA is not available on this machine (use device=cpu)")
    if parsed.type == "cuda" and parsed.index is not None and parsed.index >= torch.cuda.device_count():
        raise ConfigError(f"device={device!r}: this machine has {torch.cuda.device_count()} CUDA device(s)")
    if parsed.type == "mps" and not torch.backends.mps.is_available():
        raise ConfigError(f"device={device!r}: MPS is not available on this machine (use device=cpu)")
    if parsed.type not in ("cpu", "cuda", "mps"):
        raise ConfigError(f"device={device!r}: rbp-train runs on cpu, cuda or mps")


def flatten(data: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """``{"a": {"b": 1}, "l": [x, y]} -> ("a.b", 1), ("l.0", x), ("l.1", y)``."""
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            if value:
                yield from flatten(value, name + ".")
            else:
                yield name, "{}"
        elif isinstance(value, list | tuple):
            if not value:
                yield name, "[]"
            for i, item in enumerate(value):
                if isinstance(item, Mapping):
                    yield from flatten(item, f"{name}.{i}.")
                else:
                    yield f"{name}.{i}", item
        else:
            yield name, value
