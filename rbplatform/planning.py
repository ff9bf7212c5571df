"""Acting on a bolt without learning: breadth-first search in the product of a world model and the automata.

A :class:`WorldModel` is a domain's simulator with full state (a plugin provides it, e.g.
``rbp_babyai.planner``): it can save and restore its state, take an action and say which fluents then hold,
and name its state by a hashable key. :func:`plan` searches the product of that model and the minimal DFAs of
the goal bolts' rules — each node a (world state, rule states) pair, each edge an action whose fluents step
every rule — for the fewest actions after which every rule accepts, never entering a rule's dead state (a
path through one can no longer satisfy the bolt). An optional ``ends`` formula models what ends an episode
(a level's mission: the environment terminates when it holds): a step on which it holds ends the path, a
success only if the goal holds there too. Breadth-first, the plan is a shortest one; the search is exact for
deterministic models and gives up (``None``) only after ``max_nodes`` product states or ``max_depth`` steps.

This is the automaton-guided planning of LIMP (goal and forbidden regions per automaton transition) done as
one product search: the regions are implicit in the product's edges.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Hashable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from rbplatform.bolts import Bolt, MultiBolt, as_multibolt
from rbplatform.errors import RbpError
from rbplatform.logic import DFA, compile_dfa
from rbplatform.reward_modes import RuleAutomaton


class WorldModel(Protocol):
    """What :func:`plan` needs of a domain: a deterministic simulator with full state."""

    n_actions: int
    atoms: Sequence[str]  # the order of the fluents :meth:`step` returns

    def snapshot(self) -> Any:
        """The current state, to :meth:`restore` later."""

    def restore(self, snapshot: Any) -> None: ...

    def step(self, action: int) -> np.ndarray:
        """Take ``action``: the fluents (bool ``[len(atoms)]``) that hold after it."""

    def key(self) -> Hashable:
        """A value equal for equal world states (what the search deduplicates on)."""


class PlanningError(RbpError):
    """A goal the planner cannot work with (atoms the world model does not ground)."""


@dataclass(frozen=True)
class Plan:
    """A shortest action sequence to the goal, with the rule states after each action."""

    actions: tuple[int, ...]
    rule_states: tuple[tuple[int, ...], ...]
    expanded: int  # product states expanded by the search


class _Automata:
    """The rules' DFAs as numpy tables over the world model's fluent columns."""

    def __init__(self, dfas: Sequence[DFA], atoms: Sequence[str]):
        index = {a: i for i, a in enumerate(atoms)}
        missing = sorted({a for d in dfas for a in d.atoms} - set(index))
        if missing:
            raise PlanningError(
                f"the world model does not ground {', '.join(missing)} (it has {list(atoms)})"
            )
        self.autos = [RuleAutomaton.of(d, "terminal", "plan") for d in dfas]
        self.columns = [np.array([index[a] for a in d.atoms], dtype=np.int64) for d in dfas]
        self.weights = [1 << np.arange(len(d.atoms), dtype=np.int64) for d in dfas]
        self.dead = [a.dead() for a in self.autos]
        self.initial = tuple(a.initial for a in self.autos)

    def step(self, states: tuple[int, ...], fluents: np.ndarray) -> tuple[int, ...]:
        return tuple(
            int(a.table[q, int(fluents[c] @ w)])
            for a, q, c, w in zip(self.autos, states, self.columns, self.weights, strict=True)
        )

    def accepting(self, states: tuple[int, ...], which: slice) -> bool:
        """Whether rules ``which`` of the full rule-state tuple ``states`` all accept."""
        return all(a.accepting[q] for a, q in zip(self.autos[which], states[which], strict=True))

    def any_dead(self, states: tuple[int, ...], which: slice) -> bool:
        return any(d[q] for d, q in zip(self.dead[which], states[which], strict=True))


def goal_dfas(goal: Bolt | MultiBolt | Iterable[Bolt] | str | DFA) -> list[DFA]:
    """The rule DFAs of a goal given as bolts, a formula or a DFA."""
    if isinstance(goal, str):
        return [compile_dfa(goal)]
    if isinstance(goal, DFA):
        return [goal]
    return [rule.dfa for bolt in as_multibolt(goal).bolts for rule in bolt.rules]


@dataclass(frozen=True)
class Search:
    """What a search found: a plan, or none — and then whether none exists (``complete``: every product
    state within ``max_depth`` was expanded) or the search gave up at ``max_nodes``."""

    plan: Plan | None
    expanded: int
    complete: bool


def plan(
    model: WorldModel, goal: Bolt | MultiBolt | Iterable[Bolt] | str | DFA, **options: Any
) -> Plan | None:
    """The fewest actions from the model's current state after which ``goal`` holds, or None
    (:func:`search`'s plan; the same options)."""
    return search(model, goal, **options).plan


def search(
    model: WorldModel,
    goal: Bolt | MultiBolt | Iterable[Bolt] | str | DFA,
    *,
    ends: str | DFA | None = None,
    states: Sequence[int] | None = None,
    max_depth: int | None = None,
    max_nodes: int = 200_000,
) -> Search:
    """Breadth-first search for the fewest actions after which ``goal`` holds (see the module docs).

    ``states`` are the goal rules' current DFA states (default: initial, a fresh episode); ``ends`` is the
    formula whose holding ends an episode (from its initial state). The model is left as it was found.
    """
    goal_autos = goal_dfas(goal)
    end_autos = [] if ends is None else goal_dfas(ends)
    autos = _Automata(goal_autos + end_autos, model.atoms)
    n_goal = len(goal_autos)
    goal_rules, end_rules = slice(0, n_goal), slice(n_goal, None)
    start_q = tuple(states) if states is not None else autos.initial[:n_goal]
    if len(start_q) != n_goal:
        raise PlanningError(f"states has {len(start_q)} entries for {n_goal} goal rules")
    start_q = start_q + autos.initial[n_goal:]
    root = model.snapshot()
    if not end_autos and autos.accepting(start_q, goal_rules):
        return Search(Plan((), (), 0), 0, True)
    frontier: deque[tuple[Any, tuple[int, ...], tuple[int, ...], tuple[tuple[int, ...], ...]]] = deque(
        [(root, start_q, (), ())]
    )
    seen = {(model.key(), start_q)}
    expanded = 0
    try:
        while frontier and expanded < max_nodes:
            snapshot, q, actions, trail = frontier.popleft()
            if max_depth is not None and len(actions) >= max_depth:
                continue
            expanded += 1
            for action in range(model.n_actions):
                model.restore(snapshot)
                q2 = autos.step(q, model.step(action))
                if autos.any_dead(q2, goal_rules):
                    continue
                done = autos.accepting(q2, goal_rules)
                if end_autos and autos.accepting(q2, end_rules):  # the episode ends on this step
                    if done:
                        return Search(
                            Plan((*actions, action), (*trail, q2[:n_goal]), expanded), expanded, True
                        )
                    continue
                if done and not end_autos:
                    return Search(Plan((*actions, action), (*trail, q2[:n_goal]), expanded), expanded, True)
                node = (model.key(), q2)
                if node not in seen:
                    seen.add(node)
                    frontier.append((model.snapshot(), q2, (*actions, action), (*trail, q2[:n_goal])))
        return Search(None, expanded, not frontier)
    finally:
        model.restore(root)
