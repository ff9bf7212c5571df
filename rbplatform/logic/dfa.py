"""Complete DFAs over valuations of atoms, with symbolic transitions and torch views.

A letter is a *valuation*: an int whose bit ``i`` is set iff ``atoms[i]`` is true. Transitions are kept
symbolically — per state, a reduced ordered decision diagram over the atoms whose leaves are states — so a
DFA over 64 atoms is as cheap as one over 2. The dense table ``[num_states, 2**k]`` is built on request,
when it fits (:data:`MAX_DENSE_ENTRIES`).

Nodes are stored in flat arrays: ``node_var[n]``, ``node_lo[n]`` (atom false), ``node_hi[n]`` (atom true);
a reference ``r >= 0`` is a node, ``r < 0`` is the state ``-1 - r``. ``roots[s]`` is the reference of
state ``s``'s transition function.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Iterable, Mapping, Sequence
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rbplatform.errors import RbpError

if TYPE_CHECKING:
    import torch

    from .mtbdd import MTBDD
    from .syntax import Formula

MAX_DENSE_ENTRIES = 1 << 25  # 32 Mi transitions (256 MiB as int64)


class DenseTableError(RbpError):
    """The dense ``[num_states, 2**k]`` table of a DFA with many atoms would not fit."""


class DFAFormatError(RbpError):
    """A DFA's JSON form (``rbp compile --format json``, ``rbp learn-bolt``) that is not one."""


DICT_KEYS = ("atoms", "num_states", "initial", "accepting", "dead", "transitions")
MAX_DICT_ATOMS = 20  # 2**20 columns a state: beyond that a JSON table is not a sensible file


def pack_valuations(bools: Any) -> torch.Tensor:
    """``bool[..., k]`` fluent vectors → ``int64[...]`` valuation indices (bit ``i`` = ``bools[..., i]``)."""
    import torch

    t = torch.as_tensor(np.asarray(bools) if not isinstance(bools, torch.Tensor) else bools)
    k = t.shape[-1]
    if k > 64:
        raise ValueError(f"at most 64 atoms fit in an int64 valuation, not {k}")
    weights = torch.ones((), dtype=torch.int64) << torch.arange(k, dtype=torch.int64, device=t.device)
    return (t.to(torch.int64) * weights).sum(-1)


class DFA:
    """A complete DFA; see the module docstring for the encoding. Build with :func:`compile_dfa`,
    :meth:`from_table`, :meth:`from_dict`, :func:`product`."""

    formula: Formula | None = None
    compile_seconds: float = 0.0

    def __init__(
        self,
        atoms: Sequence[str],
        node_var: Sequence[int],
        node_lo: Sequence[int],
        node_hi: Sequence[int],
        roots: Sequence[int],
        accepting: Iterable[int],
        initial: int = 0,
        labels: Sequence[str] | None = None,
    ):
        self.atoms: tuple[str, ...] = tuple(atoms)
        self._set_symbolic(node_var, node_lo, node_hi, roots)
        self.num_states = len(self.roots)
        self._init_rest(accepting, initial, labels)

    def _set_symbolic(self, node_var, node_lo, node_hi, roots) -> None:
        self.node_var = list(node_var)
        self.node_lo = list(node_lo)
        self.node_hi = list(node_hi)
        self.roots = list(roots)

    def __getattr__(self, name: str):
        # a DFA built from a dense table makes its decision diagrams on first use
        if name in ("node_var", "node_lo", "node_hi", "roots") and "_dense" in self.__dict__:
            self._set_symbolic(*_diagrams_of(self.__dict__["_dense"], len(self.atoms)))
            return self.__dict__[name]
        if name == "labels" and "_labels_source" in self.__dict__:
            # the compiler's labels are rendered on first use (they are for people, and cost)
            labels = self.__dict__.pop("_labels_source")()
            self.labels = tuple(labels)
            return self.labels
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @classmethod
    def _from_dense(cls, atoms, table: np.ndarray, accepting, initial=0, labels=None) -> DFA:
        """A DFA whose dense table is known (the diagrams are built from it when first needed)."""
        self = cls.__new__(cls)
        self.atoms = tuple(atoms)
        table = np.ascontiguousarray(table, dtype=np.int64)
        table.setflags(write=False)
        self.__dict__["_dense"] = table
        self.num_states = table.shape[0]
        self._init_rest(accepting, initial, labels)
        return self

    def _init_rest(self, accepting, initial, labels) -> None:
        self.initial = int(initial)
        acc = sorted({int(a) for a in accepting})
        if acc and not (acc[0] >= 0 and acc[-1] < self.num_states):
            raise ValueError(f"accepting states {acc} out of range for {self.num_states} states")
        if not 0 <= self.initial < self.num_states:
            raise ValueError(f"initial state {initial} out of range for {self.num_states} states")
        self.accepting: tuple[int, ...] = tuple(acc)
        self.extra: dict[str, Any] = {}  # what a JSON form held besides the automaton (provenance, timings)
        if callable(labels):  # rendered when first read
            self.__dict__["_labels_source"] = labels
        else:
            self.labels: tuple[str, ...] | None = tuple(labels) if labels is not None else None

    # ------------------------------------------------------------------------------ construction
    @classmethod
    def _from_mtbdd(cls, atoms, bdd: MTBDD, roots: Sequence[int], accepting, initial=0, labels=None) -> DFA:
        """Copy the nodes reachable from ``roots`` of an MTBDD whose leaves are state numbers."""
        node_var, node_lo, node_hi, out_roots = _flatten(bdd, roots)
        return cls(atoms, node_var, node_lo, node_hi, out_roots, accepting, initial, labels)

    @classmethod
    def from_table(
        cls,
        atoms: Sequence[str],
        transitions: Sequence[Sequence[int]] | np.ndarray | torch.Tensor,
        accepting: Iterable[int],
        initial: int = 0,
    ) -> DFA:
        """A DFA from its dense table ``transitions[state][valuation]`` (``2**len(atoms)`` columns)."""
        atoms = tuple(atoms)
        table = np.asarray(transitions.cpu() if hasattr(transitions, "cpu") else transitions, dtype=np.int64)
        k = len(atoms)
        if table.ndim != 2 or table.shape[1] != 1 << k:
            raise ValueError(
                f"transitions must be [num_states, 2**{k}] = [*, {1 << k}], not {list(table.shape)}"
            )
        n = table.shape[0]
        if n == 0 or table.min() < 0 or table.max() >= n:
            raise ValueError(f"transitions must name states 0..{n - 1}")
        return cls._from_dense(atoms, table.copy(), accepting, initial)

    @classmethod
    def from_dict(cls, data: Any) -> DFA:
        """The DFA of its JSON form (:meth:`as_dict`, the shape ``rbp compile --format json`` writes).

        ``atoms``, ``num_states``, ``initial``, ``accepting``, ``dead`` and ``transitions[state][bitmask]``
        are checked (``dead`` must be exactly the states that cannot reach acceptance); other keys
        (``formula``, ``compile_seconds``, a learner's provenance, ...) are kept aside in :attr:`extra`.
        Raises :class:`DFAFormatError` naming what is wrong.

        >>> DFA.from_dict({"atoms": ["a"], "num_states": 2, "initial": 0, "accepting": [1], "dead": [],
        ...                "transitions": [[0, 1], [1, 1]], "learn_seconds": 0.1}).extra
        {'learn_seconds': 0.1}
        """
        if not isinstance(data, Mapping):
            raise DFAFormatError(
                f"a DFA is a JSON object with keys {', '.join(DICT_KEYS)}, not {_kind(data)}"
            )
        if "error" in data and "transitions" not in data:
            raise DFAFormatError(f"this holds an error, not a DFA: {data['error']}")
        missing = [k for k in DICT_KEYS if k not in data]
        if missing:
            raise DFAFormatError(
                f"missing key(s) {', '.join(map(repr, missing))} (a DFA has {', '.join(DICT_KEYS)})"
            )
        atoms = _dict_atoms(data["atoms"])
        n = data["num_states"]
        if not _is_int(n) or n < 1:
            raise DFAFormatError(f"num_states must be a whole number >= 1, not {n!r}")
        initial = _dict_state(data["initial"], n, "initial")
        accepting = _dict_states(data["accepting"], n, "accepting")
        dead = _dict_states(data["dead"], n, "dead")
        table = _dict_table(data["transitions"], n, len(atoms))
        dfa = cls._from_dense(atoms, table, accepting, initial)
        if sorted(set(dead)) != list(dfa.dead):
            raise DFAFormatError(
                f"dead lists {sorted(set(dead))}, but the states that cannot reach an accepting one are "
                f"{list(dfa.dead)}"
            )
        dfa.extra = {k: v for k, v in data.items() if k not in DICT_KEYS}
        return dfa

    # ------------------------------------------------------------------------------------- basics
    @property
    def num_atoms(self) -> int:
        return len(self.atoms)

    def next_state(self, state: int, letter: int | Iterable[str] | Mapping[str, bool]) -> int:
        """The successor of ``state`` on one letter: a valuation int, a set of true atoms, or a mapping."""
        v = letter if isinstance(letter, (int, np.integer)) else self.valuation(letter)
        if "node_var" not in self.__dict__:
            return int(self.__dict__["_dense"][state, v])
        r = self.roots[state]
        var, lo, hi = self.node_var, self.node_lo, self.node_hi
        while r >= 0:
            r = hi[r] if int(v) >> var[r] & 1 else lo[r]
        return -1 - r

    def valuation(self, letter: Iterable[str] | Mapping[str, bool]) -> int:
        """The valuation int of a set of true atoms (atoms outside the alphabet are ignored)."""
        if isinstance(letter, Mapping):
            letter = [a for a, v in letter.items() if v]
        pos = self._position
        return sum(1 << pos[a] for a in letter if a in pos)

    @cached_property
    def _position(self) -> dict[str, int]:
        return {a: i for i, a in enumerate(self.atoms)}

    def run(self, trace: Iterable[Any]) -> list[int]:
        """The states after each prefix of ``trace``: ``[initial, after step 1, ...]``."""
        q = self.initial
        out = [q]
        for letter in trace:
            q = self.next_state(q, letter)
            out.append(q)
        return out

    def accepts(self, trace: Iterable[Any]) -> bool:
        return self.run(trace)[-1] in self._accepting_set

    @cached_property
    def _accepting_set(self) -> frozenset[int]:
        return frozenset(self.accepting)

    def successors(self, state: int) -> list[int]:
        """The distinct successor states of ``state`` (in decision-diagram order: the order of first
        occurrence when letters are enumerated with ``atoms[0]`` as the most significant bit)."""
        if "node_var" not in self.__dict__:
            row = self.__dict__["_dense"][state][_column_order(self.num_atoms)]
            return list(dict.fromkeys(row.tolist()))
        out: list[int] = []
        seen: set[int] = set()
        stack = [self.roots[state]]
        while stack:
            r = stack.pop()
            if r in seen:
                continue
            seen.add(r)
            if r < 0:
                out.append(-1 - r)
            else:
                stack.append(self.node_hi[r])
                stack.append(self.node_lo[r])
        return out

    @cached_property
    def dead(self) -> tuple[int, ...]:
        """The states from which no accepting state can be reached (rejecting sinks once minimal)."""
        return tuple(s for s in range(self.num_states) if self._distance[s] < 0)

    @cached_property
    def _distance(self) -> list[int]:
        preds: list[list[int]] = [[] for _ in range(self.num_states)]
        for s in range(self.num_states):
            for t in self.successors(s):
                preds[t].append(s)
        dist = [-1] * self.num_states
        frontier = list(self.accepting)
        for a in frontier:
            dist[a] = 0
        for q in frontier:  # breadth first over predecessors
            for p in preds[q]:
                if dist[p] < 0:
                    dist[p] = dist[q] + 1
                    frontier.append(p)
        return dist

    def guards(self, state: int) -> list[tuple[int, list[dict[str, bool]]]]:
        """The transitions of ``state`` as ``(target, cubes)``; a cube maps atoms to required values, the
        cubes of one target are disjoint and their union is the letters leading there."""
        by_target: dict[int, list[dict[str, bool]]] = {}

        def walk(r: int, cube: dict[str, bool]) -> None:
            if r < 0:
                by_target.setdefault(-1 - r, []).append(dict(cube))
                return
            atom = self.atoms[self.node_var[r]]
            cube[atom] = False
            walk(self.node_lo[r], cube)
            cube[atom] = True
            walk(self.node_hi[r], cube)
            del cube[atom]

        walk(self.roots[state], {})
        return sorted(by_target.items())

    # --------------------------------------------------------------------------------- dense views
    def _check_dense(self) -> None:
        k = self.num_atoms
        if k > 40 or self.num_states * (1 << k) > MAX_DENSE_ENTRIES:
            raise DenseTableError(
                f"the dense transition table would have {self.num_states} x 2**{k} entries "
                f"(limit {MAX_DENSE_ENTRIES}); use dfa.step() or dfa.next_state(), which stay symbolic"
            )

    @cached_property
    def _dense(self) -> np.ndarray:
        self._check_dense()
        k = self.num_atoms
        vals = np.arange(1 << k, dtype=np.int64)
        cur = np.repeat(np.asarray(self.roots, dtype=np.int64)[:, None], 1 << k, axis=1)
        if self.node_var:
            var = np.asarray(self.node_var, dtype=np.int64)
            lo = np.asarray(self.node_lo, dtype=np.int64)
            hi = np.asarray(self.node_hi, dtype=np.int64)
            cols = np.broadcast_to(vals, cur.shape)
            while True:
                inner = cur >= 0
                if not inner.any():
                    break
                nodes = cur[inner]
                bit = (cols[inner] >> var[nodes]) & 1
                cur[inner] = np.where(bit == 1, hi[nodes], lo[nodes])
        out = -1 - cur
        out.setflags(write=False)
        return out

    @property
    def transitions(self) -> list[list[int]]:
        """``transitions[state][valuation]`` as nested lists (dense; see :data:`MAX_DENSE_ENTRIES`)."""
        return self._dense.tolist()

    @cached_property
    def table(self) -> torch.Tensor:
        """``int64 [num_states, 2**k]``: the next state for each state and valuation."""
        import torch

        return torch.from_numpy(self._dense.copy())

    @cached_property
    def accepting_mask(self) -> torch.Tensor:
        """``bool [num_states]``."""
        import torch

        mask = torch.zeros(self.num_states, dtype=torch.bool)
        mask[list(self.accepting)] = True
        return mask

    @cached_property
    def dead_mask(self) -> torch.Tensor:
        """``bool [num_states]``: the states that can never accept again."""
        import torch

        mask = torch.zeros(self.num_states, dtype=torch.bool)
        mask[list(self.dead)] = True
        return mask

    @cached_property
    def distance(self) -> torch.Tensor:
        """``int64 [num_states]``: fewest letters to reach acceptance; ``num_states`` for dead states."""
        import torch

        return torch.tensor([d if d >= 0 else self.num_states for d in self._distance], dtype=torch.int64)

    @cached_property
    def _symbolic_tensors(self) -> tuple[torch.Tensor, ...]:
        import torch

        return (
            torch.tensor(self.node_var, dtype=torch.int64),
            torch.tensor(self.node_lo, dtype=torch.int64),
            torch.tensor(self.node_hi, dtype=torch.int64),
            torch.tensor(self.roots, dtype=torch.int64),
        )

    @property
    def is_dense(self) -> bool:
        """Whether the dense table fits (then :meth:`step` is a single gather)."""
        return self.num_atoms <= 40 and self.num_states * (1 << self.num_atoms) <= MAX_DENSE_ENTRIES

    def step(self, states: torch.Tensor, valuations: torch.Tensor) -> torch.Tensor:
        """Batched transition: ``int64[...]`` states and valuations (same shape) → next states.

        One gather in the dense table when it fits; otherwise a walk down the decision diagrams (at
        most ``k`` gathers)."""
        import torch

        states = torch.as_tensor(states, dtype=torch.int64)
        valuations = torch.as_tensor(valuations, dtype=torch.int64, device=states.device)
        if self.is_dense:
            table = self.table if self.table.device == states.device else self.table.to(states.device)
            width = 1 << self.num_atoms
            return table.view(-1).take(states * width + valuations)
        var, lo, hi, roots = (x.to(states.device) for x in self._symbolic_tensors)
        cur = roots.take(states)
        for _ in range(self.num_atoms + 1):
            inner = cur >= 0
            if not bool(inner.any()):
                break
            node = torch.where(inner, cur, torch.zeros_like(cur))
            bit = (valuations >> var.take(node)) & 1
            nxt = torch.where(bit == 1, hi.take(node), lo.take(node))
            cur = torch.where(inner, nxt, cur)
        return -1 - cur

    # ------------------------------------------------------------------------- derived automata
    def to_mtbdd(self, bdd: MTBDD, atoms: Sequence[str] | None = None) -> list[int]:
        """This DFA's diagrams inside ``bdd`` (leaves: state ints), over ``atoms`` (default its own)."""
        atoms = self.atoms if atoms is None else tuple(atoms)
        pos = {a: i for i, a in enumerate(atoms)}
        missing = [a for a in self.atoms if a not in pos]
        if missing:
            raise ValueError(f"atoms {missing} of the DFA are not in the new alphabet {list(atoms)}")
        new_var = [pos[a] for a in self.atoms]
        memo: dict[int, int] = {}
        ite_memo: dict = {}

        def conv(r: int) -> int:
            if r < 0:
                return bdd.leaf(-1 - r)
            out = memo.get(r)
            if out is None:
                out = memo[r] = bdd.ite_var(
                    new_var[self.node_var[r]], conv(self.node_hi[r]), conv(self.node_lo[r]), ite_memo
                )
            return out

        return [conv(r) for r in self.roots]

    def with_atoms(self, atoms: Sequence[str]) -> DFA:
        """The same automaton over a superset (or reordering) of its atoms: bit ``i`` is ``atoms[i]``."""
        from .mtbdd import MTBDD

        atoms = tuple(atoms)
        if atoms == self.atoms:
            return self
        if len(set(atoms)) != len(atoms):
            raise ValueError(f"atoms repeat: {list(atoms)}")
        bdd = MTBDD()
        out = DFA._from_mtbdd(
            atoms, bdd, self.to_mtbdd(bdd, atoms), self.accepting, self.initial, self.labels
        )
        out.formula, out.compile_seconds, out.extra = self.formula, self.compile_seconds, dict(self.extra)
        return out

    def minimized(self) -> DFA:
        """The minimal DFA of the same language (reachable states, Moore refinement on the diagrams)."""
        from .mtbdd import MTBDD

        reach = [self.initial]
        seen = {self.initial}
        for q in reach:
            for t in self.successors(q):
                if t not in seen:
                    seen.add(t)
                    reach.append(t)
        acc = self._accepting_set
        block = {q: int(q in acc) for q in reach}
        count = len(set(block.values()))
        while True:
            signature = _Signature(self, block)
            numbering: dict[tuple[int, int], int] = {}
            block = {
                q: numbering.setdefault((block[q], signature(self.roots[q])), len(numbering)) for q in reach
            }
            if len(numbering) == count:
                break
            count = len(numbering)
        # renumber blocks breadth first from the initial state
        number: dict[int, int] = {}
        rep: list[int] = []
        queue = [self.initial]
        for q in queue:
            if block[q] in number:
                continue
            number[block[q]] = len(rep)
            rep.append(q)
            queue.extend(self.successors(q))
        bdd = MTBDD()
        leaf_memo: dict[int, int] = {}

        def copy(r: int) -> int:
            if r < 0:
                return bdd.leaf(number[block[-1 - r]])
            out = leaf_memo.get(r)
            if out is None:
                out = leaf_memo[r] = bdd.node(self.node_var[r], copy(self.node_lo[r]), copy(self.node_hi[r]))
            return out

        roots = [copy(self.roots[q]) for q in rep]
        accepting = [i for i, q in enumerate(rep) if q in acc]
        labels = [self.labels[q] for q in rep] if self.labels is not None else None
        out = DFA._from_mtbdd(self.atoms, bdd, roots, accepting, 0, labels)
        out.formula, out.compile_seconds, out.extra = self.formula, self.compile_seconds, dict(self.extra)
        return out

    # ----------------------------------------------------------------------------------- summary
    def as_dict(self) -> dict[str, Any]:
        """The JSON form of ``rbp compile`` (without ``formula`` and ``compile_seconds``)."""
        return {
            "atoms": list(self.atoms),
            "num_states": self.num_states,
            "initial": self.initial,
            "accepting": list(self.accepting),
            "dead": list(self.dead),
            "transitions": self.transitions,
        }

    def __repr__(self) -> str:
        what = f" for {self.formula}" if self.formula is not None else ""
        return (
            f"DFA({self.num_states} states, atoms={list(self.atoms)}, initial={self.initial}, "
            f"accepting={list(self.accepting)}, dead={list(self.dead)}{what})"
        )


def load_dfa(path: str | Path) -> DFA:
    """The DFA in a JSON file (``rbp compile --format json``, ``rbp learn-bolt``); errors name the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DFAFormatError(
            f"cannot read the DFA file {path}: {getattr(exc, 'strerror', None) or exc}"
        ) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DFAFormatError(f"{path}: not JSON: {exc}") from None
    try:
        return DFA.from_dict(data)
    except DFAFormatError as exc:
        raise DFAFormatError(f"{path}: {exc}") from None


def _kind(value: Any) -> str:
    return f"{type(value).__name__} {value!r}"[:80]


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _dict_atoms(atoms: Any) -> tuple[str, ...]:
    from .syntax import is_atom_name

    if not isinstance(atoms, list):
        raise DFAFormatError(f"atoms must be a list of atom names, not {_kind(atoms)}")
    for a in atoms:
        if not is_atom_name(a):
            raise DFAFormatError(f"atoms: {a!r} is not an atom name ([a-z][a-z0-9_]*, not a keyword)")
    if len(set(atoms)) != len(atoms):
        raise DFAFormatError(f"atoms repeat: {atoms}")
    if len(atoms) > MAX_DICT_ATOMS:
        raise DFAFormatError(f"{len(atoms)} atoms: a dense table over more than {MAX_DICT_ATOMS} is not read")
    return tuple(atoms)


def _dict_state(q: Any, n: int, key: str) -> int:
    if not _is_int(q) or not 0 <= q < n:
        raise DFAFormatError(f"{key}: {q!r} is not a state (0..{n - 1})")
    return q


def _dict_states(states: Any, n: int, key: str) -> list[int]:
    if not isinstance(states, list):
        raise DFAFormatError(f"{key} must be a list of states, not {_kind(states)}")
    return [_dict_state(q, n, f"{key}[{i}]") for i, q in enumerate(states)]


def _dict_table(rows: Any, n: int, k: int) -> np.ndarray:
    width = 1 << k
    if not isinstance(rows, list) or len(rows) != n:
        got = f"{len(rows)} rows" if isinstance(rows, list) else _kind(rows)
        raise DFAFormatError(f"transitions must be a list of num_states = {n} rows, not {got}")
    for q, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != width:
            got = f"{len(row)} entries" if isinstance(row, list) else _kind(row)
            raise DFAFormatError(
                f"transitions[{q}] must list the next state of each of the 2**{k} = {width} valuations, "
                f"not {got}"
            )
        for v, t in enumerate(row):
            if not _is_int(t) or not 0 <= t < n:
                raise DFAFormatError(f"transitions[{q}][{v}]: {t!r} is not a state (0..{n - 1})")
    return np.asarray(rows, dtype=np.int64).reshape(n, width)


class _Signature:
    """A state's diagram with leaves replaced by their blocks, reduced and numbered (Moore's signature)."""

    def __init__(self, dfa: DFA, block: dict[int, int]):
        self.dfa, self.block = dfa, block
        self.memo: dict[int, int] = {}
        self.unique: dict[tuple[int, int, int], int] = {}

    def __call__(self, r: int) -> int:
        if r < 0:
            return -1 - self.block[-1 - r]
        out = self.memo.get(r)
        if out is None:
            d = self.dfa
            a, b = self(d.node_lo[r]), self(d.node_hi[r])
            out = a if a == b else self.unique.setdefault((d.node_var[r], a, b), len(self.unique))
            self.memo[r] = out
        return out


@functools.cache
def _column_order(k: int) -> np.ndarray:
    """The valuations ``0 .. 2**k - 1`` sorted with bit 0 most significant (the diagrams' DFS order)."""
    v = np.arange(1 << k, dtype=np.int64)
    rev = np.zeros_like(v)
    for i in range(k):
        rev |= ((v >> i) & 1) << (k - 1 - i)
    return np.argsort(rev, kind="stable")


def _diagrams_of(table: np.ndarray, k: int) -> tuple[list[int], list[int], list[int], list[int]]:
    """Reduced ordered decision diagrams (variable ``i`` = bit ``i``) for every row of a dense table."""
    from .mtbdd import MTBDD

    bdd = MTBDD()

    def build(row: np.ndarray, var: int) -> int:  # row: the valuations with bits < var fixed
        if var == k or (row == row[0]).all():
            return bdd.leaf(int(row[0]))
        return bdd.node(var, build(row[0::2], var + 1), build(row[1::2], var + 1))

    return _flatten(bdd, [build(row, 0) for row in table])


def _flatten(bdd: Any, roots: Sequence[int]) -> tuple[list[int], list[int], list[int], list[int]]:
    """The nodes reachable from ``roots`` as flat arrays (var, lo, hi); a leaf of state q is ``-1 - q``."""
    ref: dict[int, int] = {}
    node_var: list[int] = []
    node_lo: list[int] = []
    node_hi: list[int] = []

    def copy(n: int) -> int:
        r = ref.get(n)
        if r is None:
            if bdd.is_leaf(n):
                r = -1 - int(bdd.value[n])
            else:
                lo, hi = copy(bdd.lo[n]), copy(bdd.hi[n])
                r = len(node_var)
                node_var.append(bdd.var[n])
                node_lo.append(lo)
                node_hi.append(hi)
            ref[n] = r
        return r

    return node_var, node_lo, node_hi, [copy(r) for r in roots]
