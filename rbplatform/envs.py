"""The environment contract: what an ``rbplatform.envs`` plugin provides, and its optional hooks.

An entry point names ``make(env_id, *, num_envs=1, seed=None, fluents=None, device="cpu", **options)``
returning a torchrl ``EnvBase`` with ``batch_size=[num_envs]`` (docs/architecture.md states the keys,
partial resets and seeding). ``fluents``, when given, is a zero-argument callable returning one
:class:`~rbplatform.fluents.FluentExtractor` per sub-environment; the environment writes their output as
``fluents``. An environment may also define these methods, which rbplatform calls where they exist:

``render_frames(tensordict) -> uint8 [B, H, W, 3]``
    what each sub-environment's agent sees, as pictures (evaluation GIFs need it);
``describe_missions(tensordict) -> list[str]``
    each sub-environment's task in English (GIF captions);
``successor_fluents(tensordict) -> bool [B, n_actions, k]``
    the ``fluents`` each action would give from each sub-environment's current state, leaving the
    environment and its extractors as they are (a shield needs it, :mod:`rbplatform.shield`).

All read an observation tensordict of batch ``[B]`` (as ``reset`` and ``step`` return it).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from tensordict import TensorDictBase

HOOKS = ("render_frames", "describe_missions", "successor_fluents")


class EnvFactory(Protocol):
    """The object an ``rbplatform.envs`` entry point names."""

    def __call__(
        self,
        env_id: str,
        *,
        num_envs: int = 1,
        seed: int | None = None,
        fluents: Callable[[], Any] | None = None,
        device: str = "cpu",
        **options: Any,
    ) -> Any: ...


def base_env(env: Any) -> Any:
    """The plugin's environment under any torchrl ``TransformedEnv`` wrappers."""
    while hasattr(env, "base_env"):
        env = env.base_env
    return env


def hook(env: Any, name: str) -> Callable[[TensorDictBase], Any] | None:
    """The optional method ``name`` (one of :data:`HOOKS`) of the plugin's environment, or None."""
    if name not in HOOKS:
        raise ValueError(f"unknown environment hook {name!r} (the hooks are {', '.join(HOOKS)})")
    return getattr(base_env(env), name, None)


def frame(env: Any, tensordict: TensorDictBase, index: int = 0) -> np.ndarray | None:
    """Sub-environment ``index``'s picture through ``render_frames``, or None without the hook."""
    render = hook(env, "render_frames")
    return None if render is None else np.asarray(render(tensordict[index : index + 1])[0])


def mission(env: Any, tensordict: TensorDictBase, index: int = 0) -> str:
    """Sub-environment ``index``'s task through ``describe_missions``, or "" without the hook."""
    describe = hook(env, "describe_missions")
    return "" if describe is None else str(describe(tensordict[index : index + 1])[0])
