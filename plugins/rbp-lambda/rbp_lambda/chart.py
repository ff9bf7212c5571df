"""A CKY chart parser over CCG categories: every analysis of the sentence, not the first.

Constituents combine by forward (``X/Y Y => X``) and backward (``Y X\\Y => X``) application; the semantics of
the result is the β-normal form of the functor's term applied to the argument's. After a cell is filled, the
lexicon's unary rules (type changes such as *an achievement is a task*) are closed over it. A comma or
semicolon is a boundary: a constituent that contains one must start and end at boundaries (so in
"A and B, then C" the comma's "then" takes "A and B" whole). The work is bounded: :meth:`Chart.parse` raises
:class:`ChartOverflow` beyond :data:`MAX_TERM_SIZE`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rbp_lambda.categories import Atom, Category, Slash, accepts
from rbp_lambda.lexicon import BOUNDARIES, Entry, Lexicon, Unary
from rbp_lambda.terms import App, Const, Lam, Term, alpha_key, normalize

MAX_PER_CELL = 48
SENTENCE = Atom("S")
BEAM = 1e-4  # a constituent scoring under BEAM x the best of its cell is dropped
# the work a chart may do, as the total size of the terms it builds (characters of their α-keys): BabyAI
# missions and the bolt sentences stay under 50,000; "A and B and ..." (every bracketing) and "A and B, then
# ..." (the continuation copied into each conjunct) grow exponentially
MAX_TERM_SIZE = 1_000_000


class ChartOverflow(Exception):
    """The chart passed :data:`MAX_TERM_SIZE` while analysing the words ``start:end``."""

    def __init__(self, start: int, end: int):
        super().__init__(f"the chart's terms passed {MAX_TERM_SIZE:,} symbols at words {start}:{end}")
        self.start, self.end = start, end


@dataclass(eq=False)
class Item:
    """A constituent: category, β-normal term, score, and how it was built (for the derivation)."""

    start: int
    end: int
    category: Category
    term: Term
    score: float
    kind: str | None = None
    pronoun: bool = False
    rule: str = "lex"
    children: tuple[Item, ...] = ()
    entry: Entry | Unary | None = None
    key: tuple = field(default=(), repr=False)


def _anchor(term: Term, start: int, end: int) -> Term:
    """Give every constant of a lexical term the token span it came from."""
    if isinstance(term, Const):
        return Const(term.name, term.type, (start, end))
    if isinstance(term, App):
        return App(_anchor(term.fn, start, end), _anchor(term.arg, start, end))
    if isinstance(term, Lam):
        return Lam(term.var, term.type, _anchor(term.body, start, end))
    return term


class Chart:
    """The chart of one sentence (``words`` without ignorable words)."""

    def __init__(self, words: list[str], lexicon: Lexicon):
        self.words, self.lexicon, self.n = words, lexicon, len(words)
        self.cells: dict[tuple[int, int], dict[tuple, Item]] = {}
        self.uncovered: list[int] = []
        self.term_size = 0  # the total size of the terms built so far (see MAX_TERM_SIZE)
        self._seg_start = {0} | {i + 1 for i, w in enumerate(words) if w in BOUNDARIES}
        self._seg_end = {self.n} | {i for i, w in enumerate(words) if w in BOUNDARIES}
        self._boundary_prefix = [0]
        for w in words:
            self._boundary_prefix.append(self._boundary_prefix[-1] + (w in BOUNDARIES))

    # --- the comma rule ---
    def allowed(self, start: int, end: int) -> bool:
        inner = self._boundary_prefix[end] - self._boundary_prefix[start + 1]
        if inner == 0:
            return True
        starts_ok = start in self._seg_start or self.words[start] in BOUNDARIES
        ends_ok = end in self._seg_end or self.words[end - 1] in BOUNDARIES
        return starts_ok and ends_ok

    def _add(self, item: Item) -> bool:
        item.key = (item.category, alpha_key(item.term))
        self.term_size += len(item.key[1])
        if self.term_size > MAX_TERM_SIZE:
            raise ChartOverflow(item.start, item.end)
        cell = self.cells.setdefault((item.start, item.end), {})
        old = cell.get(item.key)
        if old is not None and old.score >= item.score:
            return False
        cell[item.key] = item
        return True

    def _lexical(self) -> None:
        covered = [False] * self.n
        for i, word in enumerate(self.words):
            for entry in self.lexicon.by_first_word.get(word, ()):
                j = i + len(entry.words)
                if tuple(self.words[i:j]) == entry.words:
                    term = _anchor(entry.sem, i, j)
                    self._add(
                        Item(i, j, entry.category, term, entry.weight, entry.kind, entry.pronoun, entry=entry)
                    )
                    for k in range(i, j):
                        covered[k] = True
        self.uncovered = [i for i, c in enumerate(covered) if not c]

    def _combine(self, left: Item, right: Item) -> Item | None:
        for functor, arg, direction in ((left, right, "/"), (right, left, "\\")):
            cat = functor.category
            if isinstance(cat, Slash) and cat.direction == direction and accepts(cat.arg, arg.category):
                score = functor.score * arg.score
                entry = _head_entry(functor)
                if entry is not None:
                    score *= entry.penalize_args.get(arg.kind or "", 1.0)
                    if arg.pronoun:
                        score *= entry.anaphora_bonus
                term = normalize(App(functor.term, arg.term))
                return Item(
                    left.start,
                    right.end,
                    cat.result,
                    term,
                    score,
                    functor.kind or arg.kind,
                    left.pronoun or right.pronoun,
                    ">" if direction == "/" else "<",
                    (left, right),
                )
        return None

    def _unary(self, start: int, end: int) -> None:
        agenda = list(self.cells.get((start, end), {}).values())
        while agenda:
            item = agenda.pop()
            for rule in self.lexicon.unary:
                if accepts(rule.source, item.category):
                    new = Item(
                        start,
                        end,
                        rule.target,
                        normalize(App(rule.sem, item.term)),
                        item.score * rule.weight,
                        rule.kind or item.kind,
                        item.pronoun,
                        rule.name,
                        (item,),
                        rule,
                    )
                    if self._add(new):
                        agenda.append(new)

    def _prune(self, start: int, end: int) -> None:
        cell = self.cells.get((start, end))
        if not cell:
            return
        floor = BEAM * max(it.score for it in cell.values())
        if len(cell) > MAX_PER_CELL or any(it.score < floor for it in cell.values()):
            best = sorted((it for it in cell.values() if it.score >= floor), key=lambda it: -it.score)
            self.cells[(start, end)] = {it.key: it for it in best[:MAX_PER_CELL]}

    def parse(self) -> Chart:
        self._lexical()
        for length in range(1, self.n + 1):
            for start in range(self.n - length + 1):
                end = start + length
                if not self.allowed(start, end):
                    self.cells.pop((start, end), None)
                    continue
                for mid in range(start + 1, end):
                    lefts = self.cells.get((start, mid))
                    rights = self.cells.get((mid, end))
                    if not lefts or not rights:
                        continue
                    for left in list(lefts.values()):
                        for right in list(rights.values()):
                            item = self._combine(left, right)
                            if item is not None:
                                self._add(item)
                self._unary(start, end)
                self._prune(start, end)
        return self

    def complete(self, goal: Category = SENTENCE) -> list[Item]:
        """The analyses of the whole sentence as ``goal``, best first."""
        items = self.cells.get((0, self.n), {}).values()
        return sorted((it for it in items if accepts(goal, it.category)), key=lambda it: -it.score)

    def reach(self) -> int:
        """How far from the start of the sentence some constituent extends (where parsing got stuck)."""
        return max((end for (start, end) in self.cells if start == 0), default=0)

    def spanning(self) -> list[Item]:
        return list(self.cells.get((0, self.n), {}).values())


def _head_entry(item: Item) -> Entry | None:
    """The lexical entry whose category a functor item still carries (its leftmost-built functor)."""
    while item.rule in (">", "<"):
        left, right = item.children
        item = left if item.rule == ">" else right
    return item.entry if isinstance(item.entry, Entry) else None
