"""The contract of a ``rbplatform.envs`` plugin, as tests that an env plugin's test module subclasses.

>>> class TestCorridor(EnvContract):
...     plugin, env_id = "corridor", "corridor-6"
...     fluents_plugin, atoms = "corridor", ("at_red", "at_end")
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
import pytest
import torch
from tensordict import TensorDictBase
from torchrl.data import Categorical
from torchrl.envs import EnvBase
from torchrl.envs.utils import check_env_specs

from rbplatform.errors import RbpError
from rbplatform.fluents import FluentExtractor
from rbplatform.keys import FLUENTS
from rbplatform.testing.common import (
    Contract,
    attempt,
    expect,
    fail,
    first_difference,
    load_plugin,
    qualified,
    random_actions,
    rollout,
    step,
)
from rbplatform.testing.fluents import sample_atoms

DONE_KEYS = ("done", "terminated", "truncated")


class EnvContract(Contract):
    """Tests of the environment contract (``docs/architecture.md``); subclass it as ``Test…`` and set:

    ``plugin`` (the ``rbplatform.envs`` name) and ``env_id``; optionally ``options`` (keyword options of the
    factory, for every env the tests make), ``fluents_plugin`` and ``atoms`` (a fluents plugin to run the
    env with; ``atoms`` defaults to a few of its vocabulary), ``num_envs`` (the batched size), ``steps``
    (random steps per rollout: more than an episode lasts exercises auto-resets), ``seed``,
    ``unknown_env_id`` and ``bad_options`` (what the factory must refuse with ``RbpError``) and
    ``independent_rows`` (False for an env whose sub-environments share one random generator).
    """

    plugin: ClassVar[str]
    env_id: ClassVar[str]
    options: ClassVar[Mapping[str, Any]] = {}
    fluents_plugin: ClassVar[str | None] = None
    atoms: ClassVar[Sequence[str] | None] = None
    num_envs: ClassVar[int] = 3
    steps: ClassVar[int] = 12
    seed: ClassVar[int] = 0
    device: ClassVar[str] = "cpu"
    unknown_env_id: ClassVar[str] = "NoSuchEnvironment-v0"
    bad_options: ClassVar[Mapping[str, Any]] = {"no_such_option": 1}
    #: sub-environments draw from random generators of their own, so resetting some rows leaves the others'
    #: futures alone and resets them as a full reset would; set False for an env whose rows share one
    #: generator: the partial-reset test then checks only that the kept rows' observations are unchanged
    independent_rows: ClassVar[bool] = True

    _opened: list[EnvBase]

    # -- parametrisation and set-up ------------------------------------------------------------------
    def pytest_generate_tests(self, metafunc: pytest.Metafunc) -> None:
        cls = metafunc.cls
        if "num_envs_case" in metafunc.fixturenames:
            sizes = sorted({1, max(2, cls.num_envs)})
            metafunc.parametrize("num_envs_case", sizes, ids=[f"{n}-envs" for n in sizes])
        if "with_fluents" in metafunc.fixturenames:
            cases = [False, True] if cls.fluents_plugin else [False]
            metafunc.parametrize("with_fluents", cases, ids=["fluents" if c else "no-fluents" for c in cases])

    @pytest.fixture(autouse=True)
    def _close_environments(self) -> Iterator[None]:
        self._opened = []
        yield
        for env in self._opened:
            with contextlib.suppress(Exception):
                env.close()

    def fluent_atoms(self) -> tuple[str, ...]:
        """The atoms the env is run with: ``atoms``, else the first few of the fluents plugin's sample."""
        if self.atoms is not None:
            return tuple(self.atoms)
        return tuple(sample_atoms(load_plugin("fluents", self.fluents_plugin).vocabulary())[:4])

    def fluent_factory(self) -> Callable[[], FluentExtractor]:
        """The zero-argument callable the factory gets as ``fluents``: one extractor per sub-environment."""
        return functools.partial(load_plugin("fluents", self.fluents_plugin), self.fluent_atoms())

    def make_env(
        self, *, num_envs: int, seed: int | None = None, with_fluents: bool = False, **options: Any
    ) -> EnvBase:
        """The env, made through the registry as rbplatform makes it (closed after the test)."""
        make = load_plugin("envs", self.plugin)
        env = make(
            self.env_id,
            num_envs=num_envs,
            seed=seed,
            fluents=self.fluent_factory() if with_fluents else None,
            device=self.device,
            **{**self.options, **options},
        )
        if getattr(self, "_opened", None) is not None:
            self._opened.append(env)
        return env

    def _where(self, num_envs: int, with_fluents: bool) -> str:
        fluents = f" with {self.fluents_plugin} fluents {list(self.fluent_atoms())}" if with_fluents else ""
        return f"{self.plugin} env {self.env_id!r}, num_envs={num_envs}{fluents}"

    # -- the contract --------------------------------------------------------------------------------
    def test_passes_torchrl_check_env_specs(self, num_envs_case: int, with_fluents: bool) -> None:
        env = self.make_env(num_envs=num_envs_case, seed=self.seed, with_fluents=with_fluents)
        expect(
            env.batch_size == torch.Size([num_envs_case]),
            "batch_size == [num_envs]",
            f"{self._where(num_envs_case, with_fluents)} has batch_size {list(env.batch_size)}",
        )
        _, error = attempt(lambda: check_env_specs(env))
        if error is not None:
            fail("torchrl's check_env_specs passes", f"{self._where(num_envs_case, with_fluents)}: {error}")

    def test_specs_have_the_contract_keys(self, num_envs_case: int, with_fluents: bool) -> None:
        b = num_envs_case
        env = self.make_env(num_envs=b, seed=self.seed, with_fluents=with_fluents)
        where = self._where(b, with_fluents)
        action = env.action_spec
        expect(env.action_key == "action", "the action key is 'action'", f"{where}: {env.action_key!r}")
        expect(
            isinstance(action, Categorical) and action.dtype == torch.int64 and action.shape == (b,),
            "the action spec is a discrete int64 index [B] (torchrl Categorical)",
            f"{where}: {type(action).__name__} of dtype {action.dtype} and shape {list(action.shape)}",
        )
        for key in DONE_KEYS:
            expect(key in env.full_done_spec, f"the done spec has {key!r}", f"{where}: it has not")
            spec = env.full_done_spec[key]
            expect(
                spec.dtype == torch.bool and spec.shape == (b, 1),
                f"{key!r} is bool [B, 1]",
                f"{where}: {spec.dtype} {list(spec.shape)}",
            )
        reward = env.full_reward_spec.get("reward", None)
        expect(
            reward is not None and reward.dtype.is_floating_point and reward.shape == (b, 1),
            "'reward' is float [B, 1]",
            f"{where}: {reward}",
        )
        obs = env.observation_spec
        expect("success" in obs, "the observation spec has 'success'", f"{where}: {list(obs.keys())}")
        expect(
            obs["success"].dtype == torch.bool and obs["success"].shape == (b, 1),
            "'success' is bool [B, 1]",
            f"{where}: {obs['success'].dtype} {list(obs['success'].shape)}",
        )
        if with_fluents:
            k = len(self.fluent_atoms())
            expect("fluents" in obs, "with an extractor, the spec has 'fluents'", f"{where}: it has not")
            expect(
                obs["fluents"].dtype == torch.bool and obs["fluents"].shape == (b, k),
                "'fluents' is bool [B, k]",
                f"{where}: {obs['fluents'].dtype} {list(obs['fluents'].shape)}",
            )
        else:
            expect("fluents" not in obs, "without an extractor, no 'fluents'", f"{where}: it is there")

    def test_data_has_the_contract_keys(self, num_envs_case: int, with_fluents: bool) -> None:
        b = num_envs_case
        env = self.make_env(num_envs=b, seed=self.seed, with_fluents=with_fluents)
        where = self._where(b, with_fluents)
        k = len(self.fluent_atoms()) if with_fluents else 0
        root = env.reset()
        self._check_data(root, b, k, f"{where}, after reset", after_reset=True)
        for t, action in enumerate(random_actions(env.action_spec, self.steps, self.seed)):
            transition, root = step(env, root, action)
            self._check_data(transition["next"], b, k, f"{where}, after step {t + 1}", after_reset=False)
            self._check_data(root, b, k, f"{where}, after step {t + 1} and auto-reset", after_reset=True)

    @staticmethod
    def _check_data(td: TensorDictBase, b: int, k: int, where: str, after_reset: bool) -> None:
        def tensor(key: str) -> torch.Tensor:
            expect(key in td, f"the tensordict has {key!r}", f"{where}: keys {list(td.keys())}")
            return td.get(key)

        for key in DONE_KEYS:
            flag = tensor(key)
            expect(
                flag.dtype == torch.bool and flag.shape == (b, 1),
                f"{key!r} is bool [B, 1]",
                f"{where}: {flag.dtype} {list(flag.shape)}",
            )
        done, terminated, truncated = (td.get(key) for key in DONE_KEYS)
        if after_reset:
            expect(
                not done.any(), "no row is done after a reset", f"{where}: done={done.reshape(-1).tolist()}"
            )
        expect(
            torch.equal(done, terminated | truncated),
            "'done' is 'terminated | truncated'",
            f"{where}: done={done.reshape(-1).tolist()}, terminated={terminated.reshape(-1).tolist()}, "
            f"truncated={truncated.reshape(-1).tolist()}",
        )
        success = tensor("success")
        expect(
            success.dtype == torch.bool and success.shape == (b, 1),
            "'success' is bool [B, 1]",
            f"{where}: {success.dtype} {list(success.shape)}",
        )
        if not after_reset:
            reward = tensor("reward")
            expect(
                reward.dtype.is_floating_point and reward.shape == (b, 1),
                "'reward' is float [B, 1]",
                f"{where}: {reward.dtype} {list(reward.shape)}",
            )
        if k:
            fluents = tensor("fluents")
            expect(
                fluents.dtype == torch.bool and fluents.shape == (b, k),
                "'fluents' is bool [B, k]",
                f"{where}: {fluents.dtype} {list(fluents.shape)}",
            )
        else:
            expect("fluents" not in td, "without an extractor, no 'fluents'", f"{where}: it is there")

    def test_partial_reset_resets_only_the_masked_rows(self, with_fluents: bool) -> None:
        """Three twins stepped alike: ``reset`` resets the masked rows of one; a second is not reset; the
        third is reset entirely. Kept rows continue as in the second, reset rows as in the third."""
        n = max(2, self.num_envs)
        where = self._where(n, with_fluents)
        twins = [self.make_env(num_envs=n, seed=self.seed, with_fluents=with_fluents) for _ in range(3)]
        partial, _, full = twins
        actions = random_actions(partial.action_spec, 3 + self.steps, self.seed)
        roots = [env.reset() for env in twins]
        for t, action in enumerate(actions[:3], start=1):
            transitions = []
            for i, (env, root) in enumerate(zip(twins, roots, strict=True)):
                transition, roots[i] = step(env, root, action)
                transitions.append(transition)
            for other in transitions[1:]:
                diff = first_difference(transitions[0], other)
                expect(
                    diff is None,
                    "twin envs (same seed, same actions) stay equal, as the partial-reset test needs",
                    f"{where}: at step {t}, before any partial reset: {diff}",
                )
        mask = torch.zeros(partial.full_done_spec["done"].shape, dtype=torch.bool, device=partial.device)
        mask[0::2] = True
        masked = mask.reshape(n)
        kept = ~masked
        rows = masked.nonzero().reshape(-1).tolist()
        before = roots[0].clone()
        roots[0] = partial.reset(roots[0].clone().set("_reset", mask))
        roots[2] = full.reset()
        diff = first_difference(roots[0][kept], before[kept])
        expect(
            diff is None,
            "a partial reset leaves the other rows' observations as they were",
            f"{where}: after resetting rows {rows}: {diff}",
        )
        if not self.independent_rows:
            return
        diff = first_difference(roots[0][masked].exclude("action"), roots[2][masked].exclude("action"))
        expect(
            diff is None,
            "a partial reset resets the masked rows as a full reset does",
            f"{where}: rows {rows} after a partial reset vs after a full reset of a twin: {diff}",
        )
        for t, action in enumerate(actions[3:], start=1):
            transitions = []
            for i, (env, root) in enumerate(zip(twins, roots, strict=True)):
                transition, roots[i] = step(env, root, action)
                transitions.append(transition)
            diff = first_difference(transitions[0][kept], transitions[1][kept])
            expect(
                diff is None,
                "the rows not reset continue their episodes",
                f"{where}: {t} step(s) after resetting rows {rows}, the other rows differ from a twin env "
                f"that was not reset: {diff}",
            )
            diff = first_difference(transitions[0][masked], transitions[2][masked])
            expect(
                diff is None,
                "the reset rows start new episodes",
                f"{where}: {t} step(s) after resetting rows {rows}, they differ from the same rows of a twin "
                f"env that was reset entirely: {diff}",
            )

    def test_same_seed_same_rollout(self, num_envs_case: int) -> None:
        with_fluents = self.fluents_plugin is not None
        a, b = (
            self.make_env(num_envs=num_envs_case, seed=self.seed, with_fluents=with_fluents) for _ in "ab"
        )
        actions = random_actions(a.action_spec, self.steps, self.seed)
        diff = first_difference(rollout(a, actions), rollout(b, actions))
        expect(
            diff is None,
            "two envs made with the same seed give the same rollout for the same actions",
            f"{self._where(num_envs_case, with_fluents)}, seed={self.seed}: {diff}",
        )

    def test_set_seed_then_reset_reproduces(self, num_envs_case: int) -> None:
        with_fluents = self.fluents_plugin is not None
        env = self.make_env(num_envs=num_envs_case, with_fluents=with_fluents)
        actions = random_actions(env.action_spec, self.steps, self.seed)
        env.set_seed(self.seed + 1)
        first = rollout(env, actions)
        env.set_seed(self.seed + 1)
        diff = first_difference(first, rollout(env, actions))
        expect(
            diff is None,
            "env.set_seed(s), then a reset, reproduces the rollout",
            f"{self._where(num_envs_case, with_fluents)}, set_seed({self.seed + 1}) twice: {diff}",
        )

    def _expect_rbp_error(self, point: str, call: Callable[[], Any]) -> None:
        env, error = attempt(call)
        if isinstance(error, RbpError):
            return
        if error is not None:
            fail(point, f"raised {qualified(error)}")
        with contextlib.suppress(Exception):
            env.close()
        fail(point, f"it made {type(env).__name__} without an error")

    def test_unknown_env_id_raises_rbp_error(self) -> None:
        make = load_plugin("envs", self.plugin)
        self._expect_rbp_error(
            f"an unknown env id ({self.unknown_env_id!r}) raises RbpError",
            lambda: make(self.unknown_env_id, num_envs=1, seed=None, fluents=None, device=self.device),
        )

    def test_bad_option_raises_rbp_error(self) -> None:
        make = load_plugin("envs", self.plugin)
        options = {**self.options, **self.bad_options}
        self._expect_rbp_error(
            f"a bad option ({dict(self.bad_options)!r}) raises RbpError",
            lambda: make(self.env_id, num_envs=1, seed=None, fluents=None, device=self.device, **options),
        )

    # -- optional hooks --------------------------------------------------------------------------------
    def _observations(self, env: EnvBase) -> Iterator[tuple[str, TensorDictBase]]:
        root = env.reset()
        yield "after reset", root
        for t, action in enumerate(random_actions(env.action_spec, 3, self.seed), start=1):
            transition, root = step(env, root, action)
            yield f"after step {t}", transition["next"]

    def test_render_frames_hook(self) -> None:
        n = max(2, self.num_envs)
        env = self.make_env(num_envs=n, seed=self.seed)
        if not callable(getattr(env, "render_frames", None)):
            pytest.skip(f"{type(env).__name__} has no render_frames (an optional hook)")
        for when, td in self._observations(env):
            frames = env.render_frames(td)
            expect(
                isinstance(frames, np.ndarray)
                and frames.dtype == np.uint8
                and frames.ndim == 4
                and frames.shape[0] == n
                and frames.shape[3] == 3
                and frames.shape[1] > 0
                and frames.shape[2] > 0,
                "render_frames(tensordict) gives a uint8 array [B, H, W, 3]",
                f"{self._where(n, False)}, {when}: {type(frames).__name__} "
                f"{getattr(frames, 'dtype', '')} {list(getattr(frames, 'shape', []))}",
            )

    def test_describe_missions_hook(self) -> None:
        n = max(2, self.num_envs)
        env = self.make_env(num_envs=n, seed=self.seed)
        if not callable(getattr(env, "describe_missions", None)):
            pytest.skip(f"{type(env).__name__} has no describe_missions (an optional hook)")
        for when, td in self._observations(env):
            missions = env.describe_missions(td)
            expect(
                isinstance(missions, list)
                and len(missions) == n
                and all(isinstance(m, str) and m.strip() for m in missions),
                "describe_missions(tensordict) gives one non-empty string per row",
                f"{self._where(n, False)}, {when}: {missions!r}",
            )

    def test_successor_fluents_hook(self) -> None:
        """Each action's predicted fluents are what stepping with that action then gives, and predicting
        changes nothing (the same rollout follows as without predictions)."""
        if not self.fluents_plugin:
            pytest.skip("no fluents plugin: successor_fluents predicts fluents")
        n = max(2, self.num_envs)
        env = self.make_env(num_envs=n, seed=self.seed, with_fluents=True)
        if not callable(getattr(env, "successor_fluents", None)):
            pytest.skip(f"{type(env).__name__} has no successor_fluents (an optional hook)")
        twin = self.make_env(num_envs=n, seed=self.seed, with_fluents=True)
        k, actions = len(self.fluent_atoms()), int(env.action_spec.space.n)
        root, twin_root = env.reset(), twin.reset()
        for t, action in enumerate(random_actions(env.action_spec, 12, self.seed), start=1):
            predicted = np.asarray(env.successor_fluents(root))
            expect(
                predicted.dtype == np.bool_ and predicted.shape == (n, actions, k),
                f"successor_fluents(tensordict) gives bool [B, {actions} actions, {k} atoms]",
                f"{self._where(n, True)}, step {t}: {predicted.dtype} {list(predicted.shape)}",
            )
            transition, root = step(env, root, action)
            twin_transition, twin_root = step(twin, twin_root, action)
            got = transition["next", FLUENTS].numpy(force=True)
            chosen = predicted[np.arange(n), action.reshape(-1).numpy(force=True)]
            expect(
                (chosen == got).all(),
                "the fluents predicted for the action taken are those the step gives",
                f"{self._where(n, True)}, step {t}: predicted {chosen.tolist()}, got {got.tolist()}",
            )
            expect(
                (twin_transition["next", FLUENTS] == transition["next", FLUENTS]).all(),
                "predicting changes nothing: an env that was never asked steps the same",
                f"{self._where(n, True)}, step {t}",
            )
