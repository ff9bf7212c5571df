"""Checking and flattening the composed Hydra configuration."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from rbplatform.errors import RbpError


class ConfigError(RbpError):
    """A configuration that cannot be run, with the key that is wrong."""


REQUIRED = (
    "seed",
    "env.plugin",
    "env.id",
    "env.num_envs",
    "agent.plugin",
    "algo.total_frames",
    "algo.frames_per_batch",
    "logger.tracking_uri",
    "logger.experiment_name",
)


def resolve(cfg: DictConfig) -> dict[str, Any]:
    """The config as plain containers with every interpolation resolved, or one :class:`ConfigError`."""
    missing = sorted(OmegaConf.missing_keys(cfg))
    if missing:
        raise ConfigError(
            f"missing value for {', '.join(missing)}: set it on the command line, e.g. {missing[0]}=..."
        )
    try:
        data = OmegaConf.to_container(cfg, resolve=True)
    except OmegaConfBaseException as exc:
        raise ConfigError(f"bad configuration: {exc}".splitlines()[0]) from None
    for key in REQUIRED:
        node: Any = data
        for part in key.split("."):
            if not isinstance(node, Mapping) or part not in node or node[part] is None:
                raise ConfigError(f"the configuration has no {key!r}; set it with {key}=...")
            node = node[part]
    algo = data["algo"]
    if algo["frames_per_batch"] % data["env"]["num_envs"]:
        raise ConfigError(
            f"algo.frames_per_batch={algo['frames_per_batch']} must be a multiple of "
            f"env.num_envs={data['env']['num_envs']}"
        )
    if algo["frames_per_batch"] % algo["minibatch_size"]:
        raise ConfigError(
            f"algo.minibatch_size={algo['minibatch_size']} must divide "
            f"algo.frames_per_batch={algo['frames_per_batch']}"
        )
    return data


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
