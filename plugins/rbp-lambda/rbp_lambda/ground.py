"""Grounding: a β-normal term of type ``t`` becomes a formula over the vocabulary's propositions.

Entity terms (``red(ball)``, ``left(door)``, a vocabulary place) are read as object descriptions; a
predicate applied to descriptions becomes an atom — through the object vocabulary's atom templates
(``vocabulary.atom("at", ObjectDescription("ball", "red"))`` = ``at_red_ball``) or, for a plain
vocabulary, the proposition whose English name matches (``"at {0}"``, ``"{0}"``, ...). A pronoun
(``it``, ``that``, ``them``) stands for the last referent before it that the predicate can take.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from rbp_lambda import formula as fm
from rbp_lambda.lexicon import Lexicon
from rbp_lambda.terms import Const, Term, apply, normalize, spine
from rbplatform.vocabulary import ObjectDescription, ObjectVocabulary, UnknownAtomError, Vocabulary

PLACE_PREFIX = "place:"


class GroundingError(Exception):
    """A term that cannot be grounded; ``span`` is the token span to blame."""

    def __init__(self, reason: str, span: tuple[int, int] | None):
        super().__init__(reason)
        self.reason, self.span = reason, span


@dataclass(frozen=True)
class Referent:
    noun: str  # an object type, or "place:<proposition>" for a plain vocabulary's named thing
    span: tuple[int, int]
    color: str | None = None
    loc: str | None = None
    plural: bool = False
    pronoun: str | None = None  # set on a pronoun before it is resolved

    @property
    def description(self) -> ObjectDescription:
        return ObjectDescription(self.noun, self.color, self.loc)

    @property
    def words(self) -> str:
        if self.noun.startswith(PLACE_PREFIX):
            return self.noun.removeprefix(PLACE_PREFIX)
        return " ".join(p for p in (self.color, self.noun, self.loc) if p)


class Grounder:
    """Grounds the terms of one sentence (``words`` are its tokens, for messages)."""

    def __init__(self, lexicon: Lexicon, vocabulary: Vocabulary, words: list[str]):
        self.lexicon, self.vocabulary, self.words = lexicon, vocabulary, words
        self.objects = isinstance(vocabulary, ObjectVocabulary) and bool(vocabulary.templates)
        self.names: dict[str, str] = {}
        for prop, names in vocabulary.propositions.items():
            for name in names:
                self.names.setdefault(" ".join(name.lower().split()), prop)
        self.steps: list[str] = []

    # --- entities ---
    def entity(self, term: Term) -> Referent:
        head, args = spine(term)
        if not isinstance(head, Const):
            raise GroundingError(f"cannot read {term} as an object", None)
        span = head.span or (0, 0)
        if not args:
            if head.name in self.lexicon.pronouns:
                return Referent("?", span, pronoun=head.name)
            if head.name in self.lexicon.nouns or head.name.startswith(PLACE_PREFIX):
                return Referent(head.name, span)
            raise GroundingError(f"{head.name!r} is not an object", head.span)
        inner = self.entity(args[0])
        role = self.lexicon.modifiers.get(head.name)
        if role == "color":
            return replace(inner, color=head.name)
        if role == "loc":
            return replace(inner, loc=head.name)
        if role == "plural":
            return replace(inner, plural=True)
        raise GroundingError(f"{head.name!r} does not describe an object", head.span)

    def _predicate(self, name: str) -> bool:
        return name in self.lexicon.selection or name in self.lexicon.definitions

    def referents(self, term: Term, out: list[tuple[Referent, Term, str]]) -> None:
        """Every non-pronoun entity mentioned in ``term`` with its term and the predicate it is under."""
        head, args = spine(term)
        if isinstance(head, Const) and self._predicate(head.name):
            for arg in args:
                ref = self.entity(arg)
                if ref.pronoun is None:
                    out.append((ref, arg, head.name))
            return
        for arg in args:
            self.referents(arg, out)

    def resolve(self, pronoun: Referent, predicate: str, position: int, refs) -> Term:
        """The term of the last referent before ``pronoun`` that can fill ``predicate``'s argument."""
        roles: dict[tuple[int, int], set[str]] = {}
        for ref, _, pred in refs:
            roles.setdefault(ref.span, set()).add(pred)
        before = [(r, t) for r, t, _ in refs if r.span[0] < pronoun.span[0]]
        fitting = [
            (r, t)
            for r, t in before
            if r.noun.startswith(PLACE_PREFIX)
            or self.lexicon.compatible(predicate, position, r.noun, frozenset(roles[r.span]))
        ]
        if self.lexicon.pronouns.get(pronoun.pronoun or "") == "plural":
            fitting = [(r, t) for r, t in fitting if r.plural] or fitting
        if not fitting:
            why = "nothing is mentioned before it" if not before else f"no earlier object fits {predicate!r}"
            raise GroundingError(f"cannot resolve {pronoun.pronoun!r}: {why}", pronoun.span)
        ref, term = max(fitting, key=lambda rt: rt[0].span[0])
        self.steps.append(
            f"{pronoun.pronoun} (word {pronoun.span[0] + 1}) ↦ {ref.words} (word {ref.span[0] + 1})"
        )
        return term

    def bind(self, term: Term, refs) -> Term:
        """``term`` with every pronoun replaced by its referent and defined predicates expanded."""
        head, args = spine(term)
        if isinstance(head, Const) and self._predicate(head.name):
            bound = []
            for i, arg in enumerate(args):
                ref = self.entity(arg)
                bound.append(self.resolve(ref, head.name, i, refs) if ref.pronoun is not None else arg)
            if head.name in self.lexicon.definitions:
                before = apply(head, *bound)
                after = normalize(apply(self.lexicon.definitions[head.name], *bound))
                self.steps.append(f"{before} ↦δ {after}")
                return self.bind(after, refs)
            return apply(head, *bound)
        return apply(head, *(self.bind(a, refs) for a in args))

    # --- atoms ---
    def atom(self, predicate: str, refs: list[Referent], span: tuple[int, int]) -> str:
        if self.objects and not any(r.noun.startswith(PLACE_PREFIX) for r in refs):
            vocab: ObjectVocabulary = self.vocabulary  # type: ignore[assignment]
            try:
                name = vocab.atom(predicate, *(r.description for r in refs))
                vocab.check([name])
            except UnknownAtomError as exc:
                raise GroundingError(str(exc), span) from None
            except Exception as exc:  # an RbpError for a predicate the domain lacks
                raise GroundingError(str(exc), span) from None
            return name
        words = [r.words for r in refs]
        for template in self.lexicon.plain_names.get(predicate, ()):
            try:
                name = template.format(*words)
            except IndexError:
                continue
            if name in self.names:
                return self.names[name]
        if len(refs) == 1 and refs[0].noun.startswith(PLACE_PREFIX):
            place = refs[0].noun.removeprefix(PLACE_PREFIX)
            if predicate == "at":
                return place
        phrase = " and ".join(words)
        raise GroundingError(
            f"no proposition of {self.vocabulary.name} means {predicate.replace('_', ' ')}({phrase})", span
        )

    # --- formulas ---
    def formula(self, term: Term) -> fm.Formula:
        head, args = spine(term)
        if not isinstance(head, Const):
            raise GroundingError(f"cannot ground {term}", None)
        if head.name in ("true", "false") and not args:
            return fm.TRUE if head.name == "true" else fm.FALSE
        if head.name in fm.BUILDERS:
            return fm.BUILDERS[head.name](*(self.formula(a) for a in args))
        if head.name in self.lexicon.selection:
            resolved = [self.entity(arg) for arg in args]
            spans = [head.span or (0, 0)] + [r.span for r in resolved]
            span = (min(s[0] for s in spans), max(s[1] for s in spans))
            name = self.atom(head.name, resolved, span)
            step = f"{head.name}({', '.join(r.words for r in resolved)}) ↦ {name}"
            if step not in self.steps:
                self.steps.append(step)
            return fm.atom(name)
        raise GroundingError(f"{head.name!r} is not a formula operator or predicate", head.span)

    def ground(self, term: Term) -> fm.Formula:
        """Resolve pronouns, expand definitions, then map predicates to atoms and operators to formulas."""
        refs: list[tuple[Referent, Term, str]] = []
        self.referents(term, refs)
        return self.formula(self.bind(term, refs))
