"""Several DFAs at once: stacked side by side (a MultiBolt's independent automata) or as one product.

>>> from rbplatform.logic import compile_dfa, stack, product
>>> bolts = [compile_dfa("F a"), compile_dfa("G !b")]
>>> s = stack(bolts)                 # common alphabet ('a', 'b'); one table [2, S_max, 4]
>>> s.step(s.initial[None, :], s.pack([[True, False]])).tolist()
[[1, 0]]
>>> product(bolts).num_states         # minimal DFA of F a & G !b
3
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from .dfa import DFA, pack_valuations
from .mtbdd import MTBDD

if TYPE_CHECKING:
    import torch


def common_atoms(dfas: Sequence[DFA]) -> tuple[str, ...]:
    """The sorted union of the DFAs' atoms."""
    return tuple(sorted({a for d in dfas for a in d.atoms}))


class DFAStack:
    """Independent DFAs over one alphabet, stepped together: states ``int64[..., n]``, one gather.

    ``table`` is ``[n, S_max, 2**k]`` (rows past a DFA's own states are self-loops, never reached);
    ``accepting_mask``, ``dead_mask`` and ``distance`` are ``[n, S_max]``; ``initial`` and
    ``num_states`` are ``[n]``.
    """

    def __init__(self, dfas: Sequence[DFA], atoms: Sequence[str] | None = None):
        import torch

        if not dfas:
            raise ValueError("stack() needs at least one DFA")
        self.atoms = tuple(atoms) if atoms is not None else common_atoms(dfas)
        self.dfas = [d.with_atoms(self.atoms) for d in dfas]
        n, width = len(self.dfas), 1 << len(self.atoms)
        smax = max(d.num_states for d in self.dfas)
        table = torch.arange(smax, dtype=torch.int64)[None, :, None].repeat(n, 1, width)
        self.accepting_mask = torch.zeros(n, smax, dtype=torch.bool)
        self.dead_mask = torch.zeros(n, smax, dtype=torch.bool)
        self.distance = torch.zeros(n, smax, dtype=torch.int64)
        for i, d in enumerate(self.dfas):
            s = d.num_states
            table[i, :s] = d.table
            self.accepting_mask[i, :s] = d.accepting_mask
            self.dead_mask[i, :s] = d.dead_mask
            self.distance[i, :s] = d.distance
        self.table = table
        self.initial = torch.tensor([d.initial for d in self.dfas], dtype=torch.int64)
        self.num_states = torch.tensor([d.num_states for d in self.dfas], dtype=torch.int64)

    def __len__(self) -> int:
        return len(self.dfas)

    def pack(self, bools: Any) -> torch.Tensor:
        """``bool[..., k]`` over :attr:`atoms` → ``int64[...]`` valuations."""
        return pack_valuations(bools)

    def step(self, states: torch.Tensor, valuations: torch.Tensor) -> torch.Tensor:
        """``states int64[..., n]``, ``valuations int64[...]`` → next states ``int64[..., n]``."""
        import torch

        states = torch.as_tensor(states, dtype=torch.int64)
        valuations = torch.as_tensor(valuations, dtype=torch.int64, device=states.device)
        n, smax, width = self.table.shape
        table = self.table.to(states.device)
        offset = torch.arange(n, device=states.device) * (smax * width)
        flat = offset + states * width + valuations[..., None]
        return table.view(-1).take(flat)


def stack(dfas: Sequence[DFA], atoms: Sequence[str] | None = None) -> DFAStack:
    """Independent DFAs over their common alphabet (the sorted union of their atoms, or ``atoms``)."""
    return DFAStack(dfas, atoms)


Accept = str | Callable[[tuple[bool, ...]], bool]


def product(
    dfas: Sequence[DFA],
    accept: Accept = "all",
    atoms: Sequence[str] | None = None,
    minimize: bool = True,
) -> DFA:
    """The explicit synchronous product over the common alphabet.

    ``accept`` is ``"all"`` (intersection), ``"any"`` (union) or a function of the components'
    acceptance tuple. With ``minimize=False`` the reachable product is returned as is and its
    ``labels`` name each state's component tuple (``"(0, 2)"``); :func:`product_states` gives them
    as ints.
    """
    from .compiler import no_gc

    with no_gc():
        return _product(dfas, accept, atoms, minimize)


def _product(dfas: Sequence[DFA], accept: Accept, atoms: Sequence[str] | None, minimize: bool) -> DFA:
    if not dfas:
        raise ValueError("product() needs at least one DFA")
    if accept == "all":
        decide: Callable[[tuple[bool, ...]], bool] = all
    elif accept == "any":
        decide = any
    elif callable(accept):
        decide = accept
    else:
        raise ValueError(f"accept must be 'all', 'any' or a function, not {accept!r}")
    atoms = tuple(atoms) if atoms is not None else common_atoms(dfas)
    bdd = MTBDD()
    comps = [d.to_mtbdd(bdd, atoms) for d in dfas]
    # every component's leaves become 1-tuples, then the diagrams are combined component by component
    memo_pair: dict = {}

    def join(x, y):
        return (*x, y)

    tuple_memo: dict = {}
    start = tuple(d.initial for d in dfas)
    index = {start: 0}
    order = [start]
    roots: list[int] = []
    combined: dict[tuple[int, ...], int] = {}
    k = 0
    while k < len(order):
        qs = order[k]
        node = combined.get(qs)
        if node is None:
            node = bdd.map_leaves(comps[0][qs[0]], lambda v: (v,), tuple_memo)
            for c, q in zip(comps[1:], qs[1:], strict=True):
                node = bdd.apply(join, node, c[q], memo_pair)
            combined[qs] = node
        roots.append(node)
        for succ in bdd.leaves_of(node):
            if succ not in index:
                index[succ] = len(order)
                order.append(succ)
        k += 1
    out_bdd = MTBDD()
    memo: dict[int, int] = {}
    out_roots = [bdd.map_leaves(r, index.__getitem__, memo, into=out_bdd) for r in roots]
    accepting = [
        i
        for i, qs in enumerate(order)
        if decide(tuple(q in d._accepting_set for q, d in zip(qs, dfas, strict=True)))
    ]
    labels = [str(qs) for qs in order]
    result = DFA._from_mtbdd(atoms, out_bdd, out_roots, accepting, 0, labels)
    result._components = order
    return result.minimized() if minimize else result


def product_states(dfa: DFA) -> list[tuple[int, ...]]:
    """The component states of each state of an unminimized :func:`product`."""
    comps = getattr(dfa, "_components", None)
    if comps is None:
        raise ValueError("not an unminimized product (use product(..., minimize=False))")
    return list(comps)


__all__ = ["DFAStack", "common_atoms", "product", "product_states", "stack"]
