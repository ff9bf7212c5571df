"""From a learned, possibly partial automaton over the letters seen to a complete :class:`DFA`.

Learners build transitions only for the letters their sample shows. A letter a state never read goes,
with ``completion="self_loop"`` (the default), back to that state — the bias of a goal: what was not seen
to matter does not change progress — or, with ``"sink"``, to a new rejecting sink.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Sequence

from rbplatform.errors import RbpError
from rbplatform.logic import DFA

COMPLETIONS = ("self_loop", "sink")


def check_completion(completion: str) -> str:
    if completion not in COMPLETIONS:
        raise RbpError(f"completion must be one of {', '.join(COMPLETIONS)}, not {completion!r}")
    return completion


def complete_dfa(
    atoms: Sequence[str],
    initial: Hashable,
    accepting: Callable[[Hashable], bool],
    successors: Callable[[Hashable], Iterable[tuple[int, Hashable]]],
    completion: str = "self_loop",
) -> DFA:
    """The complete DFA over ``atoms`` of the automaton reachable from ``initial``.

    ``successors(state)`` yields ``(valuation, next state)`` for the letters the state has transitions
    for; the others are completed as ``completion`` says.
    """
    width = 1 << len(atoms)
    number: dict[Hashable, int] = {initial: 0}
    order = [initial]
    rows: list[list[int | None]] = []
    for state in order:  # breadth first: numbers follow the order of discovery
        row: list[int | None] = [None] * width
        for letter, target in successors(state):
            if target not in number:
                number[target] = len(order)
                order.append(target)
            row[int(letter)] = number[target]
        rows.append(row)
    sink = len(order)
    needs_sink = False
    table = []
    for q, row in enumerate(rows):
        filled = []
        for target in row:
            if target is None:
                needs_sink |= completion == "sink"
                target = q if completion == "self_loop" else sink
            filled.append(target)
        table.append(filled)
    if needs_sink:
        table.append([sink] * width)
    accepts = [q for q, state in enumerate(order) if accepting(state)]
    return DFA.from_table(atoms, table, accepts, 0)
