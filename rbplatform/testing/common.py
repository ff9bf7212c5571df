"""Helpers the contracts share: loading a plugin, random actions, rollouts and comparing tensordicts."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar, NoReturn, TypeVar

import pytest
import torch
from tensordict import TensorDictBase
from torchrl.data import Categorical
from torchrl.envs import EnvBase

from rbplatform import plugins
from rbplatform.errors import RbpError

T = TypeVar("T")


class Contract:
    """What the contracts share: ``known_failures``, a test's name as pytest shows it after the class
    (``test_bad_option_raises_rbp_error``, or one case of it: ``test_refuses_the_untranslatable['…']``) ->
    why the plugin does not meet that point yet. Each such test is a strict xfail: it fails again, as XPASS,
    once the plugin is fixed."""

    known_failures: ClassVar[Mapping[str, str]] = {}

    @pytest.fixture(autouse=True)
    def _mark_known_failures(self, request: pytest.FixtureRequest) -> None:
        node = request.node
        reason = self.known_failures.get(node.name) or self.known_failures.get(node.originalname)
        if reason:
            node.add_marker(pytest.mark.xfail(reason=f"known failure: {reason}", strict=True))


def attempt(call: Callable[[], T]) -> tuple[T | None, Exception | None]:
    """``(call(), None)`` or ``(None, its exception)``: failing outside ``except`` chains no traceback."""
    try:
        return call(), None
    except Exception as exc:
        return None, exc


def qualified(exc: BaseException) -> str:
    """``module.Class: message`` of an exception."""
    return f"{type(exc).__module__}.{type(exc).__name__}: {exc}"


def fail(point: str, seen: str) -> NoReturn:
    """Fail the running test: which contract point failed and what was seen instead."""
    pytest.fail(f"contract point '{point}' failed: {seen}", pytrace=False)


def expect(condition: bool, point: str, seen: str) -> None:
    """:func:`fail` unless ``condition``."""
    if not condition:
        fail(point, seen)


def load_plugin(group: str, name: str) -> Any:
    """``plugins.load(group, name)``; a plugin that does not load fails the test with the registry's words."""
    try:
        return plugins.load(group, name)
    except RbpError as exc:
        fail(f"the {group} plugin loads through the registry", str(exc))


def random_actions(action_spec: Any, steps: int, seed: int) -> list[torch.Tensor]:
    """``steps`` batches of uniformly random actions of a ``Categorical`` spec, the same for the same seed."""
    expect(
        isinstance(action_spec, Categorical),
        "the action spec is discrete (torchrl Categorical)",
        f"the action spec is {type(action_spec).__name__}",
    )
    generator = torch.Generator().manual_seed(seed)
    n = int(action_spec.space.n)
    return [
        torch.randint(0, n, action_spec.shape, generator=generator, dtype=action_spec.dtype).to(
            action_spec.device
        )
        for _ in range(steps)
    ]


def step(
    env: EnvBase, tensordict: TensorDictBase, action: torch.Tensor
) -> tuple[TensorDictBase, TensorDictBase]:
    """Step with ``action``, then auto-reset the finished rows: (the transition, the next root)."""
    tensordict.set(env.action_key, action)
    transition, root = env.step_and_maybe_reset(tensordict)
    return transition.clone(), root


def rollout(env: EnvBase, actions: Sequence[torch.Tensor]) -> TensorDictBase:
    """Reset ``env``, then take ``actions`` with auto-reset; the transitions stacked, batch ``[B, T]``."""
    root = env.reset()
    transitions = []
    for action in actions:
        transition, root = step(env, root, action)
        transitions.append(transition)
    return torch.stack(transitions, dim=-1)


def _leaves(td: TensorDictBase) -> set[Any]:
    return set(td.keys(include_nested=True, leaves_only=True))


def first_difference(a: TensorDictBase, b: TensorDictBase) -> str | None:
    """Where two tensordicts differ (keys, then values, key by key, exactly), or None when they are equal."""
    keys_a, keys_b = _leaves(a), _leaves(b)
    if keys_a != keys_b:
        return f"keys only in the first: {sorted(map(str, keys_a - keys_b))}, only in the second: " + str(
            sorted(map(str, keys_b - keys_a))
        )
    for key in sorted(keys_a, key=str):
        x, y = a.get(key), b.get(key)
        if not isinstance(x, torch.Tensor) or not isinstance(y, torch.Tensor):
            if x != y:
                return f"{key!r}: {x!r} vs {y!r}"
            continue
        if x.shape != y.shape or x.dtype != y.dtype:
            return f"{key!r}: shape/dtype {tuple(x.shape)}/{x.dtype} vs {tuple(y.shape)}/{y.dtype}"
        if not torch.equal(x, y):
            where = (x != y).nonzero()[0].tolist()
            return f"{key!r} at index {where}: {x[tuple(where)].item()!r} vs {y[tuple(where)].item()!r}"
    return None
