"""The fluents each action would give, without stepping the level: the ``successor_fluents`` hook.

For every action the level is changed as minigrid's ``MiniGridEnv.step`` would change it — turn, move,
pick up, drop, toggle (the object's own ``toggle``) — the fluent extractor reads it, and both the level and
the extractor are put back as they were. Only what the extractors read changes (agent position and
direction, the carried object, the cell in front and the state of its object); minigrid's step counter,
BabyAI's instruction verifier and the observation are not touched, so nothing of the episode moves.
This costs an extractor step per action, not a copy of the level (a ``deepcopy`` of a level takes about a
millisecond); tests/test_lookahead.py checks it against copying the level and stepping it for real.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rbp_babyai.spatial import DIR_TO_VEC

NUM_ACTIONS = 7
LEFT, RIGHT, FORWARD, PICKUP, DROP, TOGGLE, DONE = range(NUM_ACTIONS)


def successor_fluents(env: Any, extractor: Any) -> np.ndarray:
    """bool ``[7, k]``: ``extractor.step`` after each action of ``env`` (a minigrid level), both unchanged."""
    u = env.unwrapped
    out = np.zeros((NUM_ACTIONS, len(extractor.atoms)), dtype=bool)
    saved = _state(extractor)
    level = _Level(u)
    for action in range(NUM_ACTIONS):
        level.apply(action)
        try:
            out[action] = extractor.step(u, action)
        finally:
            _restore(saved)
            level.undo()
    return out


class _Level:
    """What ``MiniGridEnv.step`` may change in a level, read once, changed for one action and put back."""

    def __init__(self, u: Any):
        self.u = u
        self.pos, self.direction, self.carrying = u.agent_pos, u.agent_dir, u.carrying
        dx, dy = DIR_TO_VEC[int(u.agent_dir)]
        self.fx, self.fy = int(u.agent_pos[0]) + dx, int(u.agent_pos[1]) + dy
        cell = self.cell = u.grid.get(self.fx, self.fy)
        self.door = cell is not None and cell.type == "door"
        self.cell_state = (cell.is_open, cell.is_locked) if self.door else None
        self.cell_pos = None if cell is None else cell.cur_pos
        self.carried_pos = None if self.carrying is None else self.carrying.cur_pos

    def apply(self, action: int) -> None:
        """Change the level as ``MiniGridEnv.step(action)`` would (its mechanics only)."""
        u, cell, carrying, fx, fy = self.u, self.cell, self.carrying, self.fx, self.fy
        if action == LEFT:
            u.agent_dir = (self.direction - 1) % 4
        elif action == RIGHT:
            u.agent_dir = (self.direction + 1) % 4
        elif action == FORWARD:
            if cell is None or cell.can_overlap():
                u.agent_pos = (fx, fy)
        elif action == PICKUP:
            if cell is not None and cell.can_pickup() and carrying is None:
                u.carrying = cell
                cell.cur_pos = np.array([-1, -1])
                u.grid.set(fx, fy, None)
        elif action == DROP:
            if cell is None and carrying is not None:
                u.grid.set(fx, fy, carrying)
                carrying.cur_pos = (fx, fy)
                u.carrying = None
        elif action == TOGGLE and cell is not None:
            cell.toggle(u, (fx, fy))

    def undo(self) -> None:
        u, cell = self.u, self.cell
        u.agent_pos, u.agent_dir, u.carrying = self.pos, self.direction, self.carrying
        u.grid.set(self.fx, self.fy, cell)
        if cell is not None:
            cell.cur_pos = self.cell_pos
            if self.door:
                cell.is_open, cell.is_locked = self.cell_state
        if self.carrying is not None:
            self.carrying.cur_pos = self.carried_pos


def _state(extractor: Any) -> list[tuple[Any, dict[str, Any]]]:
    """The attributes of an extractor and of the extractors it wraps (a presence wrapper's ``inner``)."""
    out, todo = [], [extractor]
    while todo:
        x = todo.pop()
        attributes = dict(vars(x))
        out.append((x, attributes))
        todo += [
            v
            for v in attributes.values()
            if hasattr(v, "step") and hasattr(v, "reset") and hasattr(v, "atoms")
        ]
    return out


def _restore(saved: list[tuple[Any, dict[str, Any]]]) -> None:
    """Put the attributes back; extractors replace their attributes on a step, they do not edit them."""
    for x, attributes in saved:
        vars(x).clear()
        vars(x).update(attributes)
