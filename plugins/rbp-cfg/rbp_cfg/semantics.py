"""The meaning of the Baby Language: one method per grammar rule, mapping a parse tree to LTLf.

The meaning is minigrid's verifier (``minigrid/envs/babyai/core/verifier.py``), not a naive reading. It is
written in continuation style: ``[S](k)`` says "S completes, and k holds from the step it completes", and a
sentence means ``[S](true)``. F is "now or later", so the second half of a sequence may complete at the very
step the first half does, as in the verifier.

=====================  ==================================================================================
rule                   ``[rule](k)`` (fluents of the BabyAI fluents plugin)
=====================  ==================================================================================
``go_to d``            ``F(at_d & k)`` — GoToInstr: the agent faces an object matching d (a state)
``pick_up d``          ``F(picked_up_d & k)`` — PickupInstr: a pickup lifted a matching object (an event)
``open d``             ``F(opened_d & k)`` — OpenInstr: a toggle opened a matching door (an event)
``put_next_to m f``    ``X F(put_m_next_to_f & k)`` — PutNextInstr: a drop left the carried m next to an f;
                       never at the first step the clause is checked, because the verifier counts a drop
                       only when it saw the object carried at the step before, which it has not by then
``one c``              ``[c](k)``
``both c1 c2``         AndInstr, both in either order: ``[c1](k) & [c2](k)``
``before s1 s2``       BeforeInstr "s1, then s2": ``[s1]([s2](k))``
``after s1 s2``        AfterInstr "s1 after you s2": ``[s2]([s1](k))``
=====================  ==================================================================================

Every ``k`` built this way holds at a step whenever it holds at a later one, so ``[c1](k) & [c2](k)`` is
"both complete, and k holds from the later of the two": "A and B, then C" needs both A and B before C.
The article does not change the meaning ("the" says one object matches the description, "a" that several
do; any one of them will do). With ``k = true`` the table reads ``F at_d``, ``X F put_m_next_to_f``,
``F c1 & F c2``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from lark import Token, Transformer, v_args

from rbplatform.logic import Formula
from rbplatform.logic.syntax import And, F, X, atom
from rbplatform.vocabulary import ObjectDescription

# clause rule -> the fluent template it is grounded in (see the table above)
CLAUSE_FLUENTS: dict[str, str] = {
    "go_to": "at_{0}",
    "pick_up": "picked_up_{0}",
    "open": "opened_{0}",
    "put_next_to": "put_{0}_next_to_{1}",
}
# clauses that cannot complete at the first step they are checked
DELAYED = frozenset({"put_next_to"})

Span = tuple[int, int]
Ground = Callable[[str, Sequence[ObjectDescription], Span], str]


@dataclass(frozen=True)
class Description:
    """``Descr``: an object description and its words."""

    rule: str
    obj: ObjectDescription
    definite: bool
    words: str

    @property
    def meaning(self) -> str:
        return self.obj.token


@dataclass(frozen=True)
class Clause:
    """``Clause``: one action of the Baby Language, grounded in one fluent."""

    rule: str
    atom: str
    words: str
    span: Span
    objects: tuple[Description, ...]

    def then(self, rest: Formula | None) -> Formula:
        """``[clause](rest)``: the clause completes and ``rest`` (None: nothing more) holds from then on."""
        body = atom(self.atom) if rest is None else And(atom(self.atom), rest)
        return X(F(body)) if self.rule in DELAYED else F(body)

    @property
    def meaning(self) -> str:
        return self.atom


@dataclass(frozen=True)
class Conjunction:
    """``Sent1``: one clause, or two that complete in either order."""

    rule: str
    clauses: tuple[Clause, ...]
    words: str

    def then(self, rest: Formula | None) -> Formula:
        """``[sent1](rest)``: every clause completes, in any order, and ``rest`` holds from the last on."""
        return And(*dict.fromkeys(c.then(rest) for c in self.clauses))  # "A and A" is A

    @property
    def meaning(self) -> Formula:
        return self.then(None)


@dataclass(frozen=True)
class Sentence:
    """``Sent``: one or two ``Sent1`` in surface order, and the order in which they must complete."""

    rule: str
    parts: tuple[Conjunction, ...]
    order: tuple[int, ...]
    words: str

    @property
    def meaning(self) -> Formula:
        rest: Formula | None = None
        for i in reversed(self.order):
            rest = self.parts[i].then(rest)
        assert rest is not None
        return rest


@v_args(meta=True)
class BabyLanguageSemantics(Transformer):
    """Transforms a parse tree of ``baby_language.lark`` into a :class:`Sentence`.

    ``ground(template, objects, span)`` names the domain's proposition for a clause (and raises if the
    domain has none); ``text`` is the sentence, for the words of each node.
    """

    def __init__(self, ground: Ground, text: str):
        super().__init__()
        self.ground = ground
        self.text = text

    def _words(self, meta) -> str:
        return self.text[meta.start_pos : meta.end_pos]

    # Sent
    def start(self, meta, children):
        return children[0]

    def single(self, meta, children):
        return Sentence("single", (children[0],), (0,), self._words(meta))

    def before(self, meta, children):
        return Sentence("before", tuple(children), (0, 1), self._words(meta))

    def after(self, meta, children):
        return Sentence("after", tuple(children), (1, 0), self._words(meta))

    # Sent1
    def one(self, meta, children):
        return Conjunction("one", tuple(children), self._words(meta))

    def both(self, meta, children):
        return Conjunction("both", tuple(children), self._words(meta))

    # Clause
    def _clause(self, rule: str, meta, objects: Sequence[Description]) -> Clause:
        span = (meta.start_pos, meta.end_pos)
        atom = self.ground(CLAUSE_FLUENTS[rule], [d.obj for d in objects], span)
        return Clause(rule, atom, self._words(meta), span, tuple(objects))

    def go_to(self, meta, children):
        return self._clause("go_to", meta, children)

    def pick_up(self, meta, children):
        return self._clause("pick_up", meta, children)

    def open(self, meta, children):
        return self._clause("open", meta, children)

    def put_next_to(self, meta, children):
        return self._clause("put_next_to", meta, children)

    # Descr
    def _description(self, rule: str, meta, children) -> Description:
        definite, color, kind, loc = children
        obj = ObjectDescription(str(kind), color, loc)
        return Description(rule, obj, definite, self._words(meta))

    def descr_door(self, meta, children):
        return self._description("descr_door", meta, children)

    def descr_not_door(self, meta, children):
        return self._description("descr_not_door", meta, children)

    def article(self, meta, children):
        return children[0] == "the"

    def color(self, meta, children):
        return str(children[0])

    # LocSpec: relative to the agent's initial pose, as in ObjDesc.find_matching_objs
    def on_your(self, meta, children: list[Token]):
        return str(children[0])

    def in_front(self, meta, children):
        return "front"

    def behind(self, meta, children):
        return "behind"
