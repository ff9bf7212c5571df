"""The LTL tree: what a sentence asks for, before it is written as an LTLf formula.

A *task* completes at some step (reach a state, a sequence of tasks, both in any order, either one, keep a
condition until a task completes, a condition N times). A task may carry *guards*: formulas that must
hold from the step the task starts (never X, always Y, whenever A then B). ``to_ltlf(task)`` writes the
formula by continuation: ``seq(T, k)`` says "T completes at some step, and from that step on ``k``
holds", so that ``Seq(A, B)`` is ``seq(A, seq(B, k))`` and a sequence of reaches is the nested
``F(a & F(b & ...))`` that BabyAI's verifier and the NL->LTL datasets mean by "A, then B".
"""

from __future__ import annotations

from dataclasses import dataclass, field

TRUE = "true"


def conj(*parts: str) -> str:
    parts = tuple(p for p in parts if p != TRUE)
    if not parts:
        return TRUE
    return parts[0] if len(parts) == 1 else " & ".join(f"({p})" for p in parts)


def disj(*parts: str) -> str:
    return parts[0] if len(parts) == 1 else " | ".join(f"({p})" for p in parts)


def neg(p: str) -> str:
    return f"!({p})"


class Task:
    """A node of the LTL tree."""

    def describe(self) -> str:
        raise NotImplementedError


@dataclass(frozen=True)
class Reach(Task):
    """Complete at a step where the propositional condition holds (``strict``: not the step it starts at)."""

    condition: str
    strict: bool = False

    def describe(self) -> str:
        return f"reach{'-later' if self.strict else ''}[{self.condition}]"


@dataclass(frozen=True)
class Nothing(Task):
    """Complete at once (a sentence that only constrains)."""

    def describe(self) -> str:
        return "nothing"


@dataclass(frozen=True)
class Seq(Task):
    """``first`` completes, then ``second`` completes at that step or later (next step if ``immediate``)."""

    first: Task
    second: Task
    immediate: bool = False

    def describe(self) -> str:
        op = "then-immediately" if self.immediate else "then"
        return f"{op}({self.first.describe()}, {self.second.describe()})"


@dataclass(frozen=True)
class Both(Task):
    """Every part completes, in any order; done when the last one is."""

    parts: tuple[Task, ...]

    def describe(self) -> str:
        return f"both({', '.join(p.describe() for p in self.parts)})"


@dataclass(frozen=True)
class Either(Task):
    parts: tuple[Task, ...]

    def describe(self) -> str:
        return f"either({', '.join(p.describe() for p in self.parts)})"


@dataclass(frozen=True)
class Hold(Task):
    """``condition`` holds at every step until ``task`` completes (strong: the task must complete)."""

    condition: str
    task: Task

    def describe(self) -> str:
        return f"hold[{self.condition}]-until({self.task.describe()})"


@dataclass(frozen=True)
class Times(Task):
    """The condition becomes true ``n`` separate times (rising edges)."""

    condition: str
    n: int

    def describe(self) -> str:
        return f"times{self.n}[{self.condition}]"


@dataclass(frozen=True)
class Guarded(Task):
    """A task with guards: formulas that hold from the step the task starts."""

    task: Task
    guards: tuple[str, ...] = field(default=())

    def describe(self) -> str:
        return f"{self.task.describe()} with {{{'; '.join(self.guards)}}}"


def seq(task: Task, k: str = TRUE) -> str:
    """The formula "``task`` completes at some step from now, and ``k`` holds at that step"."""
    if isinstance(task, Reach):
        body = f"F({conj(task.condition, k)})"
        return f"X({body})" if task.strict else body
    if isinstance(task, Nothing):
        return k
    if isinstance(task, Seq):
        if task.immediate:
            return seq(task.first, f"X({now(task.second, k)})")
        return seq(task.first, seq(task.second, k))
    if isinstance(task, Both):
        if len(task.parts) == 1:
            return seq(task.parts[0], k)
        if _upward_closed(k):
            # k holds at a step whenever it holds at a later one, so "k from the last completion" is "k from
            # some completion of each part" (the Baby Language's meaning of "and", as minigrid verifies it)
            return conj(*(seq(p, k) for p in task.parts))
        orders = []
        for i, first in enumerate(task.parts):
            rest = task.parts[:i] + task.parts[i + 1 :]
            orders.append(seq(first, seq(Both(rest), k)))
        return disj(*orders)
    if isinstance(task, Either):
        return disj(*(seq(p, k) for p in task.parts))
    if isinstance(task, Hold):
        return f"({task.condition}) U ({now(task.task, k)})"
    if isinstance(task, Times):
        return times(task.condition, task.n, k)
    if isinstance(task, Guarded):
        return conj(seq(task.task, k), *task.guards)
    raise TypeError(f"not a task: {task!r}")


def _upward_closed(k: str) -> bool:
    """Whether ``k`` is built from eventualities only (true, F, X F, &, |): then if it holds at a step it
    holds at every earlier one. Guards (G), untils and negations are not."""
    return not any(op in k for op in ("G(", " U ", "!", "WX", "->"))


def now(task: Task, k: str) -> str:
    """Like :func:`seq`, but the task's first step must be the current one."""
    if isinstance(task, Reach) and not task.strict:
        return conj(task.condition, k)
    if isinstance(task, Seq):
        return (
            now(task.first, f"X({now(task.second, k)})")
            if task.immediate
            else now(task.first, seq(task.second, k))
        )
    if isinstance(task, Guarded):
        return conj(now(task.task, k), *task.guards)
    return seq(task, k)


def times(condition: str, n: int, k: str = TRUE) -> str:
    """``condition`` becomes true ``n`` separate times (false in between), then ``k``."""
    out = k
    for i in range(n):
        out = f"F({conj(condition, out)})"
        if i < n - 1:
            out = f"F({conj(neg(condition), out)})"
    return out


def at_most(condition: str, n: int) -> str:
    """A guard: ``condition`` does not become true ``n + 1`` separate times."""
    return neg(times(condition, n + 1))


def to_ltlf(task: Task) -> str:
    """The LTLf formula of a whole sentence."""
    return seq(task)
