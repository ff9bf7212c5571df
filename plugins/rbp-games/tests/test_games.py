"""Exact behaviour of the three games and their fluents on known action sequences."""

from __future__ import annotations

import functools
import re

import numpy as np
import pytest
import torch

from rbplatform import plugins
from rbplatform.bolt_tables import run_trace
from rbplatform.bolts import Bolt
from rbplatform.errors import RbpError


def _env(plugin: str, env_id: str, atoms: tuple[str, ...] = (), **options):
    fluents = functools.partial(plugins.load("fluents", plugin), list(atoms)) if atoms else None
    return plugins.load("envs", plugin)(env_id, num_envs=1, seed=3, fluents=fluents, **options)


def _play(env, actions: list[int]) -> list:
    """The ``next`` tensordicts of ``actions`` from a reset (no auto-reset)."""
    td, out = env.reset(), []
    for a in actions:
        td["action"] = torch.tensor([a])
        nxt = env.step(td)["next"]
        out.append(nxt)
        td = nxt
    return out


def test_breakout_one_agent_step_repeats_ticks_until_the_features_change() -> None:
    env = _env("breakout", "breakout-3x3")
    (first,) = _play(env, [0])
    # the ball starts at (130, 370) going (2, 5): y cell 37 after one tick (375), 38 after two (380)
    assert (first["ball_x"].item(), first["ball_y"].item(), first["paddle_x"].item()) == (6, 38, 6)
    assert env.core.ticks.tolist() == [2] and first["reward"].item() == np.float32(-0.02)
    env = _env("breakout", "breakout-3x3", features="difference")
    (first,) = _play(env, [0])  # ball x − paddle x changes only when the ball crosses into x cell 7
    assert env.core.ticks.tolist() == [5] and first["ball_minus_paddle"].item() == 13 + 1


def test_breakout_papers_rewards_and_idle_hits_end_the_game() -> None:
    env = _env("breakout", "breakout-3x3", brick_reward=0.0, step_reward=0.0, game_over_reward=-1.0)
    rewards = [nxt["reward"].item() for nxt in _play(env, [0] * 40)]
    assert set(rewards) <= {0.0, -1.0}
    env = _env("breakout", "breakout-3x3", max_idle_hits=1)
    env.core.bricks[:] = False
    env.core.bricks[0, 0] = True  # one brick far left; the paddle hits the ball at once, breaking nothing
    out = _play(env, [0] * 12)
    ends = [i for i, nxt in enumerate(out) if nxt["done"].item()]
    assert ends and out[ends[0]]["terminated"].item() and not out[ends[0]]["success"].item()


def test_breakout_column_and_row_fluents() -> None:
    env = _env("breakout", "breakout-3x3", atoms=("col_0", "col_1", "row_2", "col_5"))
    td = env.reset()
    assert td["fluents"].tolist() == [[False, False, False, False]]
    env.core.bricks[0, :3] = False  # column 0: bricks (0, 0), (0, 1), (0, 2)
    env.core.bricks[0, 8] = False  # brick (2, 2): with (0, 2) gone, row 2 still has (1, 2) (index 1·3 + 2)
    td["action"] = torch.tensor([0])
    assert env.step(td)["next", "fluents"].tolist() == [[True, False, False, False]]
    check = plugins.load("fluents", "breakout").can_satisfy(["col_2", "row_2"])
    assert check(env.core.row(0)) and not plugins.load("fluents", "breakout").can_satisfy(["col_5"])(
        env.core.row(0)
    )


def test_the_papers_column_formula_accepts_left_to_right_only() -> None:
    formula = (
        "<(!col_0&!col_1&!col_2)*;(col_0&!col_1&!col_2);(col_0&!col_1&!col_2)*;"
        "(col_0&col_1&!col_2);(col_0&col_1&!col_2)*;(col_0&col_1&col_2)>true"
    )  # the papers' formula for three columns (l_i = col_i; the core writes tt as true)
    bolt = Bolt([(formula, 1.0)], fluents="breakout", mode="on_accept")
    in_order = [set(), {"col_0"}, {"col_0"}, {"col_0", "col_1"}, {"col_0", "col_1", "col_2"}]
    assert run_trace(bolt, in_order).returns == (1.0,)
    out_of_order = [set(), {"col_1"}, {"col_0", "col_1"}, {"col_0", "col_1", "col_2"}]
    assert run_trace(bolt, out_of_order).returns == (0.0,)


def test_sapientino_moves_bips_and_fluents() -> None:
    env = _env("sapientino", "sapientino", atoms=("blue", "bip", "repeat_bip", "gray"))
    up, left, bip = 1, 0, 4
    out = _play(env, [up, bip, bip, left, left, bip])
    assert [(o["x"].item(), o["y"].item()) for o in out] == [(1, 3), (1, 3), (1, 3), (0, 3), (0, 3), (0, 3)]
    assert [o["fluents"].tolist()[0] for o in out] == [
        [True, False, False, False],
        [True, True, False, False],
        [True, True, True, False],
        [False, False, False, False],
        [False, False, False, False],
        [False, True, False, False],  # (0, 3) is blank
    ]
    rewards = [o["reward"].item() for o in out]
    assert rewards == [np.float32(r) for r in (-0.01, -0.01, -1.01, -0.01, -1.01, -0.01)]
    assert [o["color"].item() for o in out[:4]] == [3, 3, 3, 0] and not any(o["done"].item() for o in out)


def test_sapientino_differential_drive_and_blank_bips_ending_the_episode() -> None:
    env = _env("sapientino", "sapientino-differential", end_on_blank_bip=True, reward_blank_bip=-10.0)
    turn_left, forward, bip = 0, 1, 4
    out = _play(env, [turn_left, forward, bip])  # facing up, then left: (1, 2) -> (0, 2), gray
    poses = [(o["x"].item(), o["y"].item(), o["theta"].item()) for o in out]
    assert poses == [(1, 2, 2), (0, 2, 2), (0, 2, 2)]
    assert not out[-1]["done"].item()
    out = _play(env, [bip])  # (1, 2) is blank
    assert out[0]["terminated"].item() and out[0]["reward"].item() == np.float32(-10.01)
    assert plugins.load("fluents", "sapientino").can_satisfy(["bip"]) is None


def test_cocktail_party_serving_everyone() -> None:
    atoms = ("drink_john", "snack_john", "coke_to_john", "alcohol_mary", "holding_coke", "minor_mary")
    env = _env("cocktail_party", "cocktail-party", atoms=atoms, minor_probability=1.0)
    left, right, up, down, get, deliver = range(6)
    coke_to_john = [right, up, get, right, right, right, up, deliver]  # (1,1) coke, (4,2) john
    chips_to_john = [down, left, get, right, up, deliver]  # (3,1) chips
    beer_to_mary = [left, left, up, get, left, up, deliver]  # (2,3) beer, (1,4) mary
    biscuits_to_mary = [left, down, get, right, up, deliver]  # (0,3) biscuits
    out = _play(env, coke_to_john + chips_to_john + beer_to_mary + biscuits_to_mary)
    rewards = [o["reward"].item() for o in out]
    delivered = [i for i, r in enumerate(rewards) if r]
    assert [rewards[i] for i in delivered] == [100.0, 1100.0, 100.0, 2100.0]
    assert out[-1]["terminated"].item() and out[-1]["success"].item()
    trace = [o["fluents"].tolist()[0] for o in out]
    assert trace[2] == [False, False, False, False, True, True]  # holding coke; mary is a minor
    assert trace[7] == [True, False, True, False, False, True]
    assert trace[13] == [False, True, False, False, False, True]
    assert trace[20] == [False, False, False, True, False, True]
    assert out[-1]["served"].tolist() == [[True, True, True, True]]


def test_cocktail_minors_are_drawn_per_row_and_episode() -> None:
    make = plugins.load("envs", "cocktail_party")
    env = make("cocktail-party", num_envs=64, seed=5)
    first = env.core.minor.copy()
    assert 0.3 < first.mean() < 0.7 and len({tuple(r) for r in first.tolist()}) == 4
    env.reset()
    assert not np.array_equal(env.core.minor, first)  # a new episode, new minors
    again = make("cocktail-party", num_envs=64, seed=5)
    again.reset()
    assert np.array_equal(again.core.minor, env.core.minor) and "minor" not in str(list(env.observation_spec))


@pytest.mark.parametrize(
    ("plugin", "env_id", "options", "message"),
    [
        ("breakout", "breakout-3x2", {}, "3 to 8 columns"),
        ("breakout", "breakout", {}, "expected breakout-<rows>x<cols>"),
        ("breakout", "breakout-3x3", {"horizon": 0}, "horizon must be a whole number of at least 1"),
        ("sapientino", "sapientino-diff", {}, "known: sapientino, sapientino-omni"),
        ("sapientino", "sapientino", {"colour_sensor": 1}, "unknown option(s) for sapientino: colour_sensor"),
        ("cocktail_party", "cocktail-party", {"max_uses": "many"}, "max_uses must be a whole number"),
    ],
)
def test_bad_input_is_one_clear_error(plugin: str, env_id: str, options: dict, message: str) -> None:
    with pytest.raises(RbpError, match=re.escape(message)):
        plugins.load("envs", plugin)(env_id, **options)


class _RowByRow:
    """Wraps an extractor so the env cannot read the batch at once: it calls it row by row."""

    def __init__(self, inner):
        self.inner, self.atoms = inner, inner.atoms

    def reset(self, env):
        return self.inner.reset(env)

    def step(self, env, action):
        return self.inner.step(env, action)


@pytest.mark.parametrize(
    ("plugin", "env_id", "atoms"),
    [
        ("breakout", "breakout-2x4", ("col_0", "col_3", "row_1", "row_0", "col_6")),
        ("sapientino", "sapientino", ("red", "bip", "repeat_bip", "purple", "gray")),
        (
            "cocktail_party",
            "cocktail-party",
            ("drink_john", "alcohol_mary", "coke_to_mary", "minor_john", "holding_beer", "snack_mary"),
        ),
    ],
)
def test_the_batch_read_of_the_fluents_is_the_row_by_row_read(plugin: str, env_id: str, atoms: tuple) -> None:
    factory = plugins.load("fluents", plugin)
    make = plugins.load("envs", plugin)
    fast = make(env_id, num_envs=6, seed=1, fluents=functools.partial(factory, list(atoms)), max_steps=30)
    slow = make(env_id, num_envs=6, seed=1, fluents=lambda: _RowByRow(factory(list(atoms))), max_steps=30)
    assert fast._batch_reader is factory and slow._batch_reader is None
    generator = torch.Generator().manual_seed(0)
    roots = [fast.reset(), slow.reset()]
    if plugin == "breakout":  # the same broken walls in both, some lines already cleared
        pattern = torch.rand(6, 8, generator=generator).numpy() < 0.6
        pattern[:3, :2] = pattern[3:, 1::2] = False  # rows 0-2: column 0 gone; rows 3-5: row 1 gone
        fast.core.bricks[:], slow.core.bricks[:] = pattern, pattern
    seen = torch.zeros(len(atoms), dtype=torch.bool)
    for _ in range(120):
        action = torch.randint(0, fast.action_spec.space.n, (6,), generator=generator)
        pair = []
        for i, env in enumerate((fast, slow)):
            roots[i].set("action", action)
            transition, roots[i] = env.step_and_maybe_reset(roots[i])
            pair.append(transition["next", "fluents"])
        assert torch.equal(*pair) and torch.equal(roots[0]["fluents"], roots[1]["fluents"])
        seen |= pair[0].any(0)
    assert seen.sum() >= len(atoms) - 2  # most atoms came true at least once
