"""The bolt "go to a box and immediately open it" on the real BabyAI-GoToRedBall env, with planned actions.

Plans come from a breadth-first search over the agent's poses on the level's own grid, so the action
sequences are known and the exact rewards follow from the formulas: facing a box makes ``at_box`` true,
``toggle`` opens it (the box vanishes) and makes ``opened_box`` true at that step.
"""

from __future__ import annotations

from collections import deque

import pytest
import torch
from torchrl.envs.utils import check_env_specs, step_mdp

from rbplatform.bolts import Bolt
from rbplatform.transform import make_env

pytest.importorskip("rbp_babyai")

LEFT, RIGHT, FORWARD, TOGGLE, DONE = 0, 1, 2, 5, 6
DIRS = [(1, 0), (0, 1), (-1, 0), (0, -1)]  # minigrid's DIR_TO_VEC
LEVEL = "BabyAI-GoToRedBall-v0"

# the task: reward 1 the first time a box was faced and opened at the next step
GO_OPEN = Bolt([("F(at_box & X opened_box)", 1.0)], fluents="babyai", mode="on_accept", name="go_open")
# the restraint: never face a box without opening it at once; violating it ends the episode
IMMEDIATELY = Bolt(
    [("G(at_box -> X opened_box)", 0.0)],
    fluents="babyai",
    violation=-1.0,
    terminate_on_violation=True,
    name="immediately",
)


def front_cell(env, pose):
    x, y, d = pose
    dx, dy = DIRS[d]
    return env.grid.get(x + dx, y + dy)


def plan_to_box(env) -> list[int] | None:
    """Fewest left/right/forward actions to face a box, never facing a box or a red ball on the way."""

    def faces(pose, kind, color=None):
        cell = front_cell(env, pose)
        return cell is not None and cell.type == kind and (color is None or cell.color == color)

    start = (int(env.agent_pos[0]), int(env.agent_pos[1]), int(env.agent_dir))
    if faces(start, "box") or faces(start, "ball", "red"):
        return None
    seen, queue = {start: []}, deque([start])
    while queue:
        pose = queue.popleft()
        x, y, d = pose
        moves = {LEFT: (x, y, (d - 1) % 4), RIGHT: (x, y, (d + 1) % 4)}
        cell = front_cell(env, pose)
        if cell is None or cell.can_overlap():
            dx, dy = DIRS[d]
            moves[FORWARD] = (x + dx, y + dy, d)
        for action, nxt in moves.items():
            if nxt in seen or faces(nxt, "ball", "red"):  # facing the red ball would end the level
                continue
            seen[nxt] = [*seen[pose], action]
            if faces(nxt, "box"):
                return seen[nxt]
            queue.append(nxt)
    return None


def levels_with_a_box(num_envs: int) -> tuple[int, list[list[int]]]:
    """The first seed whose ``num_envs`` levels (seeds ``seed + i``) all have a box reachable as above."""
    for seed in range(50):
        probe = make_env("babyai", LEVEL, [GO_OPEN, IMMEDIATELY], num_envs=num_envs, seed=seed)
        probe.reset()
        plans = [plan_to_box(level) for level in probe.base_env.envs]
        if all(plan is not None for plan in plans):
            return seed, plans
    raise AssertionError("no seed with reachable boxes in 50 tries")


def run(env, actions: list[list[int]]):
    td = env.reset()
    out = []
    for row in actions:
        td["action"] = torch.tensor(row)
        td = env.step(td)
        out.append(td["next"].clone())
        td = step_mdp(td)
    return torch.stack(out, 1), td


def test_go_to_a_box_and_immediately_open_it_exact_rewards() -> None:
    # env 0 goes to a box and opens it; env 1 goes to a box and turns away (violates the restraint)
    seed, (plan0, plan1) = levels_with_a_box(2)
    env = make_env("babyai", LEVEL, [GO_OPEN, IMMEDIATELY], num_envs=2, seed=seed)
    acts0, acts1 = [*plan0, TOGGLE], [*plan1, LEFT]
    n = max(len(acts0), len(acts1))
    # wait with 'done' (a no-op in GoTo levels) at the start so both sequences end together
    acts0, acts1 = [DONE] * (n - len(acts0)) + acts0, [DONE] * (n - len(acts1)) + acts1
    steps, _ = run(env, [list(pair) for pair in zip(acts0, acts1, strict=True)])

    reward = steps["bolt_reward"]  # [env, t, bolt]
    assert reward[0, :, 0].tolist() == [0.0] * (n - 1) + [1.0]
    assert reward[0, :, 1].tolist() == [0.0] * n
    assert reward[1, :, 0].tolist() == [0.0] * n
    assert reward[1, :, 1].tolist() == [0.0] * (n - 1) + [-1.0]
    assert steps["reward"][..., 0].tolist() == [[0.0] * (n - 1) + [1.0], [0.0] * (n - 1) + [-1.0]]
    # the restraint ended env 1's episode, not the level: no success, terminated by the bolt
    assert steps["terminated"][..., 0].tolist() == [[False] * n, [False] * (n - 1) + [True]]
    assert not steps["success"].any()
    assert steps["bolt_satisfied"][0, -1, 0].item() is True
    assert steps["bolt_violated"][1, -1].tolist() == [False, True]
    # automaton states of F(at_box & X opened_box) (with its paid bit): start until the box is faced
    go_open = GO_OPEN.automata[0]
    faced = int(go_open.table[go_open.initial, 0b01])
    assert steps["automaton_state"][0, -2, 0].item() == faced != go_open.initial
    assert go_open.paid[steps["automaton_state"][0, -1, 0].item()]
    assert "fluents" not in steps


def test_the_restraint_holds_once_the_box_is_opened() -> None:
    seed, (plan, _) = levels_with_a_box(2)
    env = make_env("babyai", LEVEL, [GO_OPEN, IMMEDIATELY], num_envs=2, seed=seed)
    steps, _ = run(env, [[a, DONE] for a in [*plan, TOGGLE, DONE]])
    assert steps["bolt_satisfied"][0, -2].tolist() == [True, True]
    assert steps["bolt_reward"][0, -1].tolist() == [0.0, 0.0]  # waiting in front of the empty cell is fine
    assert not steps["done"][0, -1].item()


def test_batched_babyai_env_with_a_bolt_passes_check_env_specs() -> None:
    env = make_env("babyai", LEVEL, [GO_OPEN, IMMEDIATELY], num_envs=3, seed=0)
    check_env_specs(env)
    torch.manual_seed(0)
    rollout = env.rollout(30, break_when_any_done=False)
    assert rollout["next", "automaton_onehot"].shape == (
        3,
        30,
        sum(b.num_states for b in (GO_OPEN, IMMEDIATELY)),
    )
    # a violation terminates; a termination without the level's success is a violation
    nxt = rollout["next"]
    violated, terminated = nxt["bolt_reward"][..., 1] == -1.0, nxt["terminated"][..., 0]
    assert violated.any() and (terminated | ~violated).all()
    assert (violated | ~(terminated & ~nxt["success"][..., 0])).all()
