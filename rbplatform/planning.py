"""Acting on a bolt without learning: search in the product of a world model and the automata.

A :class:`WorldModel` is a domain's simulator with full state (a plugin provides it, e.g.
``rbp_babyai.planner``): it can save and restore its state, take an action and say which fluents then hold,
and name its state by a hashable key. :func:`search` searches the product of that model and the minimal DFAs
of the goal bolts' rules — each node a (world state, rule states) pair, each edge an action whose fluents step
every rule — for a sequence of actions after which every rule accepts, never entering a rule's dead state (a
path through one can no longer satisfy the bolt). An optional ``ends`` formula models what ends an episode
(a level's mission: the environment terminates when it holds): a step on which it holds ends the path, a
success only if the goal holds there too. The search gives up after ``max_nodes`` product states or
``max_depth`` steps. Three strategies:

``bfs`` (the default)
    breadth first: the plan is a shortest one, and no plan with a complete search means none exists.
``astar``
    best first on ``g + weight * h``, where ``h`` is the automata's distance to acceptance refined by the
    model's optional ``estimate()`` (a lower bound, per atom, on the actions until it holds): at each rule's
    state, the transitions that bring it closer to acceptance need their guard's atoms true, which takes at
    least the largest of their estimates. With ``weight`` 1 and lower bounds that never overestimate, plans
    stay shortest; a larger weight trades length for speed.
``progressive``
    LIMP's progressive planning: from the current automaton states, a best-first search to the nearest
    product state where the automata are closer to acceptance (the summed distance drops), never through a
    state farther from it (LIMP's forbidden regions: moving the automaton elsewhere); the plan is committed
    and the next stage starts there. Each stage is small, so long multi-step tasks stay cheap; the plan is
    not always shortest. A stage that finds no progress falls back to ``astar`` from the start, so the
    answer (plan or none) is the same as ``astar``'s.

:func:`follow` executes plans on an :class:`Episode` (a real environment, through its own step), checks the
executed trace with the DFAs, and replans from the current state when the automata move elsewhere than the
plan said. :func:`stuck_report` says in English where an unsatisfiable specification gets stuck.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections import deque
from collections.abc import Callable, Hashable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from rbplatform.bolts import Bolt, MultiBolt, as_multibolt
from rbplatform.errors import RbpError
from rbplatform.logic import DFA, compile_dfa
from rbplatform.reward_modes import RuleAutomaton

STRATEGIES = ("bfs", "astar", "progressive")
MAX_GUIDED_ATOMS = 12  # a rule with more atoms is guided by its distance to acceptance only


class WorldModel(Protocol):
    """What :func:`search` needs of a domain: a deterministic simulator with full state.

    Optional: ``estimate() -> Sequence[float]``, per atom (in :attr:`atoms` order) a lower bound on the
    actions from the current state until the atom holds (0 when it holds now, ``math.inf`` when it can
    never hold again) — the ``astar`` and ``progressive`` strategies' guidance and pruning; without it they
    are guided by the automata alone.
    """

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
    """An action sequence to the goal, with the goal rules' states after each action."""

    actions: tuple[int, ...]
    rule_states: tuple[tuple[int, ...], ...]
    expanded: int  # product states expanded by the search


class _Automata:
    """The rules' DFAs as Python tables over the world model's fluent columns, with their guidance."""

    def __init__(self, dfas: Sequence[DFA], atoms: Sequence[str]):
        index = {a: i for i, a in enumerate(atoms)}
        missing = sorted({a for d in dfas for a in d.atoms} - set(index))
        if missing:
            raise PlanningError(
                f"the world model does not ground {', '.join(missing)} (it has {list(atoms)})"
            )
        autos = [RuleAutomaton.of(d, "terminal", "plan") for d in dfas]
        self.dfas = list(dfas)
        self.tables = [a.table.tolist() for a in autos]
        self.accept = [a.accepting.tolist() for a in autos]
        self.columns = [[index[a] for a in d.atoms] for d in dfas]
        self.dist = [[int(x) for x in d.distance.tolist()] for d in dfas]
        self.dead = [[d >= len(t) for d in dist] for dist, t in zip(self.dist, self.tables, strict=True)]
        self.initial = tuple(a.initial for a in autos)
        self.progress = [self._progress(r) for r in range(len(dfas))]
        self.landmarks = [self._landmarks(r) for r in range(len(dfas))]
        # a progressive stage's measure: distance to acceptance plus the landmarks still to make true
        self.measure = [
            [d + len(m) for d, m in zip(dist, marks, strict=True)]
            for dist, marks in zip(self.dist, self.landmarks, strict=True)
        ]
        self.advance = [self._advance(r) for r in range(len(dfas))]

    def _advance(self, r: int) -> list[list[tuple[int, ...]]] | None:
        """Per state, the minimal sets of columns whose holding moves rule ``r`` to a live state of lower
        measure (what a progressive stage looks for)."""
        columns, measure, dead = self.columns[r], self.measure[r], self.dead[r]
        if len(columns) > MAX_GUIDED_ATOMS:
            return None
        out = []
        for q, row in enumerate(self.tables[r]):
            needs = {
                tuple(c for bit, c in enumerate(columns) if v >> bit & 1)
                for v, q2 in enumerate(row)
                if measure[q2] < measure[q] and not dead[q2]
            }
            ordered = sorted(needs, key=len)
            out.append([n for i, n in enumerate(ordered) if not any(set(m) <= set(n) for m in ordered[:i])])
        return out

    def stage_heuristic(
        self, states: tuple[int, ...], estimate: Sequence[float] | None, which: range
    ) -> float:
        """A lower bound on the actions until the measure of some rule of ``which`` drops (a progressive
        stage's target); ``inf`` when the model says that some rule can never accept from here."""
        if estimate is None:
            return 1
        if self.heuristic(states, estimate) == math.inf:
            return math.inf
        best = math.inf
        for r in which:
            q = states[r]
            advance = self.advance[r]
            if advance is None:
                return 1
            for need in advance[q]:
                cost = max([1, *(estimate[c] for c in need)])
                if cost < best:
                    best = cost
        return best

    def _landmarks(self, r: int) -> list[tuple[int, ...]]:
        """Per state, the columns that must hold at some later step on every way to acceptance (without
        them, no accepting state can be reached); none for a rule with too many atoms."""
        columns, table, accept = self.columns[r], self.tables[r], self.accept[r]
        n = len(table)
        if len(columns) > MAX_GUIDED_ATOMS:
            return [()] * n
        marks: list[list[int]] = [[] for _ in range(n)]
        for bit, c in enumerate(columns):
            preds: list[set[int]] = [set() for _ in range(n)]
            for q, row in enumerate(table):
                for v, q2 in enumerate(row):
                    if not v >> bit & 1:
                        preds[q2].add(q)
            reach = [bool(a) for a in accept]
            todo = [q for q in range(n) if reach[q]]
            while todo:
                for p in preds[todo.pop()]:
                    if not reach[p]:
                        reach[p] = True
                        todo.append(p)
            for q in range(n):
                if not reach[q] and not self.dead[r][q]:
                    marks[q].append(c)
        return [tuple(m) for m in marks]

    def _progress(self, r: int) -> list[list[tuple[tuple[int, ...], int]]] | None:
        """Per state, the transitions that leave it for a live state — the automaton must take one of them
        to reach acceptance — as (columns that must hold, distance after), minimal: none needs a superset of
        another's columns for no less distance."""
        columns, dist, dead = self.columns[r], self.dist[r], self.dead[r]
        if len(columns) > MAX_GUIDED_ATOMS:
            return None
        out = []
        for q, row in enumerate(self.tables[r]):
            best: dict[tuple[int, ...], int] = {}
            for v, q2 in enumerate(row):
                if q2 != q and not dead[q2]:
                    need = tuple(c for bit, c in enumerate(columns) if v >> bit & 1)
                    best[need] = min(best.get(need, dist[q2]), dist[q2])
            options = sorted(best.items(), key=lambda o: (len(o[0]), o[1]))
            kept: list[tuple[tuple[int, ...], int]] = []
            for need, d in options:
                if not any(set(n) <= set(need) and e <= d for n, e in kept):
                    kept.append((need, d))
            out.append(kept)
        return out

    def step(self, states: tuple[int, ...], fluents: np.ndarray) -> tuple[int, ...]:
        f = fluents.tolist()
        out = []
        for table, q, columns in zip(self.tables, states, self.columns, strict=True):
            v = 0
            for bit, c in enumerate(columns):
                if f[c]:
                    v |= 1 << bit
            out.append(table[q][v])
        return tuple(out)

    def accepting(self, states: tuple[int, ...], which: slice) -> bool:
        """Whether rules ``which`` of the full rule-state tuple ``states`` all accept."""
        return all(a[q] for a, q in zip(self.accept[which], states[which], strict=True))

    def any_dead(self, states: tuple[int, ...], which: slice) -> bool:
        return any(d[q] for d, q in zip(self.dead[which], states[which], strict=True))

    def distance(self, states: tuple[int, ...]) -> int:
        """What a progressive stage must lower: the rules' summed distance to acceptance and landmarks."""
        return sum(m[q] for m, q in zip(self.measure, states, strict=True))

    def heuristic(self, states: tuple[int, ...], estimate: Sequence[float] | None) -> float:
        """A lower bound on the actions until every rule accepts: the largest over rules of the cheapest way
        out of its state (the guard's estimated cost) plus the distance left after it; ``inf``: never."""
        h = 0
        for r, q in enumerate(states):
            d = self.dist[r][q]
            if d == 0:
                continue
            progress = self.progress[r]
            if estimate is None or progress is None:
                h = max(h, d)
                continue
            best = math.inf
            for need, after in progress[q]:
                cost = max([1, *(estimate[c] for c in need)]) + after
                if cost < best:
                    best = cost
            for c in self.landmarks[r][q]:  # it must hold some time: it takes at least its estimate
                if estimate[c] > best:
                    best = estimate[c]
            h = max(h, best)
        return h


def goal_dfas(goal: Bolt | MultiBolt | Iterable[Bolt] | Iterable[DFA] | str | DFA) -> list[DFA]:
    """The rule DFAs of a goal given as bolts, a formula, a DFA or DFAs."""
    if isinstance(goal, str):
        return [compile_dfa(goal)]
    if isinstance(goal, DFA):
        return [goal]
    if isinstance(goal, Sequence) and all(isinstance(g, DFA) for g in goal):
        return list(goal)
    return [rule.dfa for bolt in as_multibolt(goal).bolts for rule in bolt.rules]


@dataclass(frozen=True)
class Search:
    """What a search found: a plan, or none — and then whether none exists (``complete``: every product
    state within ``max_depth`` was expanded) or the search gave up at ``max_nodes``. ``closest`` is the
    goal rules' states at the product state nearest to acceptance the search reached (where it got stuck)."""

    plan: Plan | None
    expanded: int
    complete: bool
    closest: tuple[int, ...] = ()


def plan(
    model: WorldModel, goal: Bolt | MultiBolt | Iterable[Bolt] | str | DFA, **options: Any
) -> Plan | None:
    """A plan from the model's current state after which ``goal`` holds, or None (:func:`search`'s plan;
    the same options; breadth first by default, so the fewest actions)."""
    return search(model, goal, **options).plan


def search(
    model: WorldModel,
    goal: Bolt | MultiBolt | Iterable[Bolt] | str | DFA,
    *,
    ends: str | DFA | None = None,
    states: Sequence[int] | None = None,
    end_states: Sequence[int] | None = None,
    max_depth: int | None = None,
    max_nodes: int = 200_000,
    strategy: str = "bfs",
    weight: float = 1.0,
) -> Search:
    """Search for actions after which ``goal`` holds (see the module docs for the strategies).

    ``states`` are the goal rules' current DFA states (default: initial, a fresh episode); ``ends`` is the
    formula whose holding ends an episode, in ``end_states`` (default: initial). The model is left as it
    was found.
    """
    if strategy not in STRATEGIES:
        raise PlanningError(
            f"unknown planning strategy {strategy!r} (the strategies are {', '.join(STRATEGIES)})"
        )
    goal_autos = goal_dfas(goal)
    end_autos = [] if ends is None else goal_dfas(ends)
    autos = _Automata(goal_autos + end_autos, model.atoms)
    n_goal = len(goal_autos)
    start_q = tuple(states) if states is not None else autos.initial[:n_goal]
    end_q = tuple(end_states) if end_states is not None else autos.initial[n_goal:]
    if len(start_q) != n_goal or len(end_q) != len(end_autos):
        raise PlanningError(
            f"states has {len(start_q)} entries for {n_goal} goal rules, end_states {len(end_q)} for "
            f"{len(end_autos)} end rules"
        )
    run = _Run(model, autos, n_goal, bool(end_autos), max_depth, max_nodes)
    root = model.snapshot()
    try:
        if strategy == "progressive":
            found = run.progressive(start_q + end_q, weight)
        else:
            found = run.full(start_q + end_q, strategy, weight)
    finally:
        model.restore(root)
    if found.plan is not None:
        return found
    return Search(None, found.expanded, found.complete, run.closest[1][:n_goal])


@dataclass
class _Run:
    """One search's state: the model, the automata, the limits and what was expanded so far."""

    model: WorldModel
    autos: _Automata
    n_goal: int
    has_ends: bool
    max_depth: int | None
    max_nodes: int
    expanded: int = 0
    closest: tuple[int, tuple[int, ...]] = (1 << 30, ())

    def _outcome(self, q2: tuple[int, ...]) -> str:
        """What a step into rule states ``q2`` means: "cut" (dead, or the episode ends unsatisfied), "done"
        (the goal holds as the path ends) or "go" (the path goes on)."""
        autos, goal = self.autos, slice(0, self.n_goal)
        if autos.any_dead(q2, goal):
            return "cut"
        done = autos.accepting(q2, goal)
        if self.has_ends:
            if autos.accepting(q2, slice(self.n_goal, None)):
                return "done" if done else "cut"
            return "go"
        return "done" if done else "go"

    def _search(
        self, q0: tuple[int, ...], strategy: str, weight: float, stage: int | None, depth0: int = 0
    ) -> tuple[tuple[int, ...], tuple[tuple[int, ...], ...], bool, bool] | bool:
        """One search from the model's current state with rule states ``q0``: (actions, rule states,
        whether the goal is done, complete) at the first target, else whether the search was complete.
        ``stage`` (a progressive stage's measure, :meth:`_Automata.distance`): the target is any state of
        lower measure, and states of higher measure are cut (LIMP's forbidden regions)."""
        model, autos = self.model, self.autos
        estimate = getattr(model, "estimate", None) if strategy != "bfs" else None
        root = model.snapshot()
        counter = itertools.count()
        if strategy == "bfs":
            frontier: Any = deque([(root, q0, (), ())])
            pop, push = frontier.popleft, frontier.append
        else:
            frontier = [(0.0, 0, next(counter), root, q0, (), ())]
            pop = lambda: heapq.heappop(frontier)[3:]  # noqa: E731
            push = None
        seen = {(model.key(), q0): 0}  # the fewest actions found to each node (best first may find better)
        while frontier and self.expanded < self.max_nodes:
            snapshot, q, actions, trail = pop()
            if self.max_depth is not None and depth0 + len(actions) >= self.max_depth:
                continue
            self.expanded += 1
            for action in range(model.n_actions):
                model.restore(snapshot)
                q2 = autos.step(q, model.step(action))
                outcome = self._outcome(q2)
                if outcome == "cut":
                    continue
                path, tail = (*actions, action), (*trail, q2)
                if outcome == "done":
                    return path, tail, True, True
                d = autos.distance(q2)
                if d < self.closest[0]:
                    self.closest = (d, q2)
                if stage is not None:
                    if d < stage:
                        return path, tail, False, True
                    if d > stage:
                        continue
                node = (model.key(), q2)
                if seen.get(node, 1 << 30) <= len(path):
                    continue
                seen[node] = len(path)
                if push is not None:
                    push((model.snapshot(), q2, path, tail))
                    continue
                guess = estimate() if estimate is not None else None
                if stage is None:
                    h = autos.heuristic(q2, guess)
                else:  # the goal's rules first; the episode's end only once the goal holds
                    goal_done = autos.accepting(q2, slice(0, self.n_goal))
                    rules = range(self.n_goal, len(q2)) if goal_done else range(self.n_goal)
                    h = autos.stage_heuristic(q2, guess, rules)
                if h == math.inf:  # the model says some rule can never accept from here
                    continue
                g = len(path)
                item = (g + weight * h, h, next(counter), model.snapshot(), q2, path, tail)
                heapq.heappush(frontier, item)
        return not frontier

    def full(self, q0: tuple[int, ...], strategy: str, weight: float) -> Search:
        self.closest = min(self.closest, (self.autos.distance(q0), q0))  # a progressive run's stages count
        if not self.has_ends and self.autos.accepting(q0, slice(0, self.n_goal)):
            return Search(Plan((), (), 0), 0, True)
        found = self._search(q0, strategy, weight, None)
        if isinstance(found, bool):
            return Search(None, self.expanded, found)
        actions, trail, _, _ = found
        n = self.n_goal
        return Search(Plan(actions, tuple(t[:n] for t in trail), self.expanded), self.expanded, True)

    def progressive(self, q0: tuple[int, ...], weight: float) -> Search:
        """Stage by stage towards acceptance, committing to each stage's plan; ``astar`` from the start
        when a stage finds no way closer."""
        model, n = self.model, self.n_goal
        root = model.snapshot()
        self.closest = (self.autos.distance(q0), q0)
        if not self.has_ends and self.autos.accepting(q0, slice(0, n)):
            return Search(Plan((), (), 0), 0, True)
        q, actions, trail = q0, (), ()
        while True:
            before = model.snapshot()
            found = self._search(q, "astar", weight, self.autos.distance(q), len(actions))
            if isinstance(found, bool):
                break
            more, tail, done, _ = found
            model.restore(before)
            for action in more:  # commit: the model moves to the stage's end
                model.step(action)
            q, actions, trail = tail[-1], actions + more, trail + tail
            if done:
                return Search(Plan(actions, tuple(t[:n] for t in trail), self.expanded), self.expanded, True)
        model.restore(root)
        return self.full(q0, "astar", weight)


# ------------------------------------------------------------------------------------------ episodes


@dataclass(frozen=True)
class Outcome:
    """What one real step of an episode gave: the fluents (bool ``[k]``, in the episode's atom order), and
    whether the episode ended, with the environment's own success signal."""

    fluents: np.ndarray
    terminated: bool
    truncated: bool
    success: bool


class Episode(Protocol):
    """One episode of a real environment, as an env plugin's ``planning_episode`` hook gives it.

    ``atoms`` are the fluents :meth:`step` returns; ``mission`` is the formula (over fluents the plugin
    grounds) whose holding ends the episode with success, or None when the environment has no such goal;
    ``mission_text`` the task in words; ``steps_left`` the steps before the episode is truncated.
    Optional: ``unresolved``, the descriptions in ``atoms`` that match nothing in this episode (a plan is
    then not searched for: the specification is unsatisfiable there).
    """

    atoms: Sequence[str]
    mission: str | None
    mission_text: str
    steps_left: int

    def model(self) -> WorldModel:
        """A simulator starting from the episode's current state, independent of it."""

    def step(self, action: int) -> Outcome:
        """Take ``action`` in the real environment, through its own step."""


@dataclass
class Followed:
    """An episode planned and executed: the actions taken, the goal rules' states after them, whether
    every goal rule accepted at the end (``satisfied``, checked on the real fluents) and the environment's
    own ``success``; ``status`` is "done" (executed), "unsatisfiable" (no plan exists within the step
    limit), "unknown" (the node limit stopped the search) or "diverged" (replanning gave up)."""

    status: str
    actions: list[int] = field(default_factory=list)
    rule_states: tuple[int, ...] = ()
    satisfied: bool = False
    success: bool = False
    plan_seconds: float = 0.0
    expanded: int = 0
    replans: int = 0
    stuck: tuple[int, ...] = ()  # the goal rules' states where the search got stuck
    unresolved: tuple[str, ...] = ()  # the episode's descriptions that match nothing (nothing searched)

    def as_dict(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "satisfied": self.satisfied,
            "success": self.success,
            "length": len(self.actions),
            "plan_ms": round(self.plan_seconds * 1e3, 3),
            "expanded": self.expanded,
            "replans": self.replans,
        }


def follow(
    episode: Episode,
    goal: Sequence[DFA],
    *,
    ends: DFA | None = None,
    max_nodes: int = 200_000,
    strategy: str = "progressive",
    weight: float = 1.0,
    max_replans: int = 10,
) -> Followed:
    """Plan ``goal`` on ``episode``'s model, execute the plan through the episode's own step, checking the
    automata on the real fluents; replan from the current state when they move elsewhere than planned."""
    goal = list(goal)
    autos = _Automata(goal + ([ends] if ends is not None else []), episode.atoms)
    n = len(goal)
    q = autos.initial
    result = Followed("done", rule_states=q[:n])
    missing = tuple(getattr(episode, "unresolved", ()))
    if missing:  # a description the level has nothing for: no plan can satisfy it, none is searched
        return Followed("unsatisfiable", rule_states=q[:n], stuck=q[:n], unresolved=missing)
    while True:
        model = episode.model()
        start = time.perf_counter()
        found = search(
            model,
            goal,
            ends=ends,
            states=q[:n],
            end_states=q[n:],
            max_depth=episode.steps_left,
            max_nodes=max_nodes,
            strategy=strategy,
            weight=weight,
        )
        result.plan_seconds += time.perf_counter() - start
        result.expanded += found.expanded
        if found.plan is None:
            result.status = "unsatisfiable" if found.complete else "unknown"
            result.stuck = found.closest
            return result
        diverged = False
        for action, expected in zip(found.plan.actions, found.plan.rule_states, strict=True):
            out = episode.step(action)
            result.actions.append(action)
            q = autos.step(q, out.fluents)
            result.rule_states = q[:n]
            if out.terminated or out.truncated:
                result.success = out.success
                result.satisfied = autos.accepting(q, slice(0, n))
                return result
            if q[:n] != expected:
                diverged = True
                break
        if not diverged:  # the plan ran out without the episode ending (no ends formula)
            result.satisfied = autos.accepting(q, slice(0, n))
            if result.satisfied or ends is None:
                return result
        result.replans += 1
        if result.replans > max_replans:
            result.status = "diverged"
            return result


def replay(episode: Episode, actions: Sequence[int]) -> Iterator[Outcome]:
    """``actions`` stepped on ``episode`` (a fresh one replays an executed plan), each step's outcome, until
    the actions or the episode end."""
    for action in actions:
        out = episode.step(action)
        yield out
        if out.terminated or out.truncated:
            return


def episode_hook(env_plugin: str | None) -> tuple[str, Callable[..., Episode]]:
    """(name, hook): the ``planning_episode`` hook of the named ``rbplatform.envs`` plugin, or of the one
    installed env plugin that has one. The hook is ``factory.planning_episode(env_id, *, seed, atoms,
    **options) -> Episode`` (its episodes ground ``atoms`` and their mission's), with an optional attribute
    ``fluents``: the ``rbplatform.fluents`` plugin whose vocabulary reads its atoms in English."""
    from rbplatform import plugins

    if env_plugin is not None:
        hook = getattr(plugins.load("envs", env_plugin), "planning_episode", None)
        if hook is None:
            raise PlanningError(
                f"the {env_plugin!r} env plugin has no planning_episode hook (a world model to plan in; "
                "see rbplatform.planning)"
            )
        return env_plugin, hook
    found = []
    for name in plugins.names("envs"):
        try:
            hook = getattr(plugins.load("envs", name), "planning_episode", None)
        except RbpError:
            continue
        if hook is not None:
            found.append((name, hook))
    if len(found) != 1:
        which = ", ".join(n for n, _ in found) or "none"
        raise PlanningError(f"env plugins with a planning_episode hook: {which}; name one with --env-plugin")
    return found[0]


def stuck_report(goal: Sequence[DFA], states: Sequence[int], describe: Callable[[str], str]) -> str:
    """In English: where each unsatisfied goal rule is stuck (its state's obligation) and what it needed
    next that no action sequence in the level gave."""
    from rbplatform.logic.render import guard_english

    parts = []
    for dfa, q in zip(goal, states, strict=True):
        if q in dfa.accepting:
            continue
        dist = dfa.distance.tolist()
        needs = [cubes for target, cubes in dfa.guards(q) if dist[target] < dist[q]]
        wanted = guard_english([c for cubes in needs for c in cubes], describe)
        where = "at its start" if q == dfa.initial else f"in automaton state {q}"
        label = f" (still to satisfy: {dfa.labels[q]})" if dfa.labels else ""
        parts.append(f"stuck {where}{label}: no plan could next {wanted}")
    return "; ".join(parts) if parts else "every rule was satisfied"
