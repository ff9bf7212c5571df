"""CocktailParty, the restraining-bolt papers' waiter robot, batched in numpy.

RLgames' 5 × 5 grid (x to the right, y up): coke at (1, 1), beer at (2, 3), chips at (3, 1), biscuits at
(0, 3); john at (4, 2) and mary at (1, 4); the robot starts at (0, 0) (our choice: the published code
does not fix it here). Actions: ``left, right, up, down, get, deliver``. ``get`` on an item's cell with
empty hands picks one up (the supply never runs out); ``deliver`` on a person's cell hands over what the
robot holds. The task, as RLgames rewards it: +100 for a person's first drink and for their first snack,
+1000 when a person has both, +1000 more when everyone has (``terminated``, ``success``). An episode also
ends after ``max_uses`` gets and delivers (``terminated``) or ``max_steps`` actions (``truncated``).

Each person is a minor with probability ``minor_probability``, drawn at every reset from the row's own
random stream (:mod:`rbp_games.seeding`). **The agent does not see who is a minor** — the fluents
(``minor_<person>``) do, so a bolt can forbid alcohol to minors. Observations: ``x``, ``y``, ``holding``
(0 nothing, then :data:`ITEMS` order) and ``served`` (per person: has a drink, has a snack).

>>> env = make("cocktail-party", num_envs=2, seed=0)
>>> td = env.reset()
>>> td["x"].tolist(), td["holding"].tolist(), td["served"].shape
([0, 0], [0, 0], torch.Size([2, 4]))
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from torchrl.data import Binary, Categorical, TensorSpec

from rbp_games.base import GameEnv, StepOutcome, check_options, need, number, whole
from rbp_games.seeding import uniform
from rbplatform.errors import RbpError
from rbplatform.fluents import FluentExtractor

SIZE = 5
#: item -> (x, y, kind, alcoholic)
ITEMS = {
    "coke": (1, 1, "drink", False),
    "beer": (2, 3, "drink", True),
    "chips": (3, 1, "snack", False),
    "biscuits": (0, 3, "snack", False),
}
PEOPLE = {"john": (4, 2), "mary": (1, 4)}
LEFT, RIGHT, UP, DOWN, GET, DELIVER = range(6)
_ITEM_XY = np.array([(x, y) for x, y, _, _ in ITEMS.values()])
_PEOPLE_XY = np.array(list(PEOPLE.values()))
_IS_DRINK = np.array([False] + [kind == "drink" for _, _, kind, _ in ITEMS.values()])
_IS_ALCOHOL = np.array([False] + [alcoholic for *_, alcoholic in ITEMS.values()])


class CocktailCore:
    """``num_envs`` parties: the robot's place and hands, what each person got, who is a minor."""

    num_actions = 6

    def __init__(
        self,
        num_envs: int,
        *,
        minor_probability: float = 0.5,
        max_uses: int = 100,
        progress_reward: float = 100.0,
        person_reward: float = 1000.0,
        party_reward: float = 1000.0,
    ):
        self.num_envs, self.minor_probability, self.max_uses = num_envs, minor_probability, max_uses
        self.progress_reward, self.person_reward = progress_reward, person_reward
        self.party_reward = party_reward
        n, p = num_envs, len(PEOPLE)
        self.x, self.y, self.holding, self.uses = (np.zeros(n, dtype=np.int64) for _ in range(4))
        self.received = np.zeros((n, p, len(ITEMS)), dtype=np.int64)  # deliveries per person and item
        self.minor = np.zeros((n, p), dtype=bool)
        self.delivered = np.zeros(n, dtype=np.int64)  # this step's item (0: none) ...
        self.to_whom = np.full(n, -1, dtype=np.int64)  # ... and to whom
        self.episodes = np.zeros(n, dtype=np.int64)
        self._seed = 0
        self.reset(np.ones(n, dtype=bool))

    def seed(self, seed: int) -> None:
        self._seed = seed
        self.episodes[:] = 0

    def reset(self, rows: np.ndarray) -> None:
        idx = np.flatnonzero(rows)
        self.episodes[idx] += 1
        draws = uniform(self._seed, idx, self.episodes[idx], len(PEOPLE))
        self.minor[idx] = draws < self.minor_probability
        self.x[idx] = self.y[idx] = self.holding[idx] = self.uses[idx] = 0
        self.received[idx] = 0
        self.delivered[idx], self.to_whom[idx] = 0, -1

    def _person_here(self) -> np.ndarray:
        """int64 ``[B]``: the person on the robot's cell, −1 for none."""
        here = (_PEOPLE_XY[None, :, 0] == self.x[:, None]) & (_PEOPLE_XY[None, :, 1] == self.y[:, None])
        return np.where(here.any(axis=1), here.argmax(axis=1), -1)

    def _item_here(self) -> np.ndarray:
        """int64 ``[B]``: the item on the robot's cell (1.. in ITEMS order), 0 for none."""
        here = (_ITEM_XY[None, :, 0] == self.x[:, None]) & (_ITEM_XY[None, :, 1] == self.y[:, None])
        return np.where(here.any(axis=1), here.argmax(axis=1) + 1, 0)

    def _has(self) -> tuple[np.ndarray, np.ndarray]:
        """bool ``[B, P]`` each: the person has had a drink / a snack."""
        drinks = self.received[:, :, _IS_DRINK[1:]].sum(axis=2) > 0
        snacks = self.received[:, :, ~_IS_DRINK[1:]].sum(axis=2) > 0
        return drinks, snacks

    def step(self, actions: np.ndarray) -> StepOutcome:
        n = self.num_envs
        self.x = np.clip(self.x + (actions == RIGHT) - (actions == LEFT), 0, SIZE - 1)
        self.y = np.clip(self.y + (actions == UP) - (actions == DOWN), 0, SIZE - 1)
        self.uses += (actions == GET) | (actions == DELIVER)
        item = self._item_here()
        take = (actions == GET) & (self.holding == 0) & (item > 0)
        self.holding[take] = item[take]
        person = self._person_here()
        give = (actions == DELIVER) & (self.holding > 0) & (person >= 0)
        drinks_before, snacks_before = self._has()
        rows = np.flatnonzero(give)
        self.received[rows, person[rows], self.holding[rows] - 1] += 1
        self.delivered = np.where(give, self.holding, 0)
        self.to_whom = np.where(give, person, -1)
        self.holding[give] = 0
        drinks, snacks = self._has()
        firsts = (drinks & ~drinks_before).sum(axis=1) + (snacks & ~snacks_before).sum(axis=1)
        done_people = drinks & snacks
        completed = (done_people & ~(drinks_before & snacks_before)).sum(axis=1)
        party = done_people.all(axis=1)
        reward = self.progress_reward * firsts + self.person_reward * completed
        reward = reward + np.where(party, self.party_reward, 0.0)
        worn_out = self.uses >= self.max_uses
        return StepOutcome(reward.astype(np.float64), party | worn_out, party, np.zeros(n, dtype=bool))

    def observe(self) -> dict[str, np.ndarray]:
        drinks, snacks = self._has()
        served = np.stack([drinks, snacks], axis=2).reshape(self.num_envs, -1)
        return {"x": self.x, "y": self.y, "holding": self.holding, "served": served}

    def observation_specs(self, batch: torch.Size, device: torch.device) -> dict[str, TensorSpec]:
        k = 2 * len(PEOPLE)
        return {
            "x": Categorical(SIZE, shape=batch, dtype=torch.int64, device=device),
            "y": Categorical(SIZE, shape=batch, dtype=torch.int64, device=device),
            "holding": Categorical(len(ITEMS) + 1, shape=batch, dtype=torch.int64, device=device),
            "served": Binary(n=k, shape=(*batch, k), dtype=torch.bool, device=device),
        }

    def row(self, i: int) -> CocktailRow:
        return CocktailRow(self, i)


class CocktailRow:
    """Row ``i`` of a :class:`CocktailCore`, as a fluent extractor reads it."""

    __slots__ = ("core", "i")

    def __init__(self, core: CocktailCore, i: int):
        self.core, self.i = core, i

    @property
    def delivery(self) -> tuple[str, str] | None:
        """(person, item) handed over by this step's action, or None."""
        c, i = self.core, self.i
        if c.delivered[i] == 0:
            return None
        return list(PEOPLE)[c.to_whom[i]], list(ITEMS)[c.delivered[i] - 1]

    @property
    def holding(self) -> str | None:
        code = int(self.core.holding[self.i])
        return list(ITEMS)[code - 1] if code else None

    @property
    def minors(self) -> frozenset[str]:
        return frozenset(p for p, m in zip(PEOPLE, self.core.minor[self.i], strict=True) if m)


OPTIONS = {
    "minor_probability": 0.5,
    "max_steps": 1000,
    "max_uses": 100,
    "progress_reward": 100.0,
    "person_reward": 1000.0,
    "party_reward": 1000.0,
}


def make(
    env_id: str = "cocktail-party",
    *,
    num_envs: int = 1,
    seed: int | None = None,
    fluents: Callable[[], FluentExtractor] | None = None,
    device: str | torch.device = "cpu",
    **options: Any,
) -> GameEnv:
    """``cocktail-party``: the waiter robot; options as in the module's docstring."""
    check_options("cocktail party", options, OPTIONS)
    if env_id != "cocktail-party":
        raise RbpError(f"unknown CocktailParty id {env_id!r} (the one level is cocktail-party)")
    o = {**OPTIONS, **options}
    probability = number("minor_probability", o["minor_probability"])
    need(0 <= probability <= 1, f"minor_probability must be between 0 and 1, got {probability}")
    core = CocktailCore(
        whole("num_envs", num_envs, 1),
        minor_probability=probability,
        max_uses=whole("max_uses", o["max_uses"], 1),
        **{k: number(k, o[k]) for k in ("progress_reward", "person_reward", "party_reward")},
    )
    env = GameEnv(core, max_steps=whole("max_steps", o["max_steps"], 1), fluents=fluents, device=device)
    if seed is not None:
        env.set_seed(seed)
    return env
