"""From clauses to the LTL tree: verb frames give each clause a meaning; connectives combine the clauses.

A clause means one of: an *achievement* (a task that completes: go to X, pick up Y), a *maintenance* (a
condition that holds: stay in X, keep Y) or an *avoidance* (a condition that never holds: avoid X, do not go
to X). Connectives then combine meanings: "then"/"after that"/"finally" sequence; "before that"/"but first"
reverse a sequence; "after"/"before"/"until"/"while"/"unless"/"without"/"whenever"/"as soon as" subordinate;
"and"/"or" coordinate (the Baby Language's "and" is "both, in any order"; an "and" that continues a motion
or refers back to the previous clause is sequential, as people use it: "go to the red room and push the chair
into the blue room").
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rbp_nlp.clauses import SEQUENCE_ADVERBS, Argument, Clause
from rbp_nlp.grounding import GENERIC_HEADS, STOP, GroundingError, NounPhrase, ObjectGrounder, PlainGrounder
from rbp_nlp.lexicon import Lexicon
from rbp_nlp.tree import (
    TRUE,
    Both,
    Either,
    Guarded,
    Hold,
    Nothing,
    Reach,
    Seq,
    Task,
    Times,
    at_most,
    conj,
    disj,
    neg,
    now,
)
from rbp_nlp.tree import seq as seq_formula
from rbplatform.vocabulary import SPATIAL, ObjectDescription, ObjectVocabulary, Vocabulary

MOTION = {"go", "find", "continue", "leave", "be"}
# adverbs that start the next step of a sequence ("eventually" does not: it only says the step comes later)
STEP_STARTERS = (SEQUENCE_ADVERBS - {"eventually"}) | {"after_that"}
# Subordinators about the manner of one clause bind to the clause they modify; temporal ones ("after you",
# "before") bind to the whole coordinated chain before them, as the Baby Language defines.
LOW_ATTACHING = {"until", "till", "while", "whilst", "as", "when", "without", "unless", "to", "by", "so"}
PLACE_ROLES = (
    "Destination",
    "Goal",
    "Location",
    "Theme",
    "Patient",
    "Topic",
    "Attribute",
    "Eventuality",
    "Co-Theme",
    "Stimulus",
    "prep:for",
    "prep:of",
    "Next_To_place",
)
# The predicate templates of an object domain, by what they say (see docs/architecture.md).
TEMPLATES = {
    "at": "at_{0}",
    "picked_up": "picked_up_{0}",
    "opened": "opened_{0}",
    "carrying": "carrying_{0}",
    "open": "open_{0}",
    "next_to": "{0}_next_to_{1}",
    "put_next_to": "put_{0}_next_to_{1}",
}


class SemanticError(Exception):
    def __init__(self, reason: str, word_ids: list[int]):
        super().__init__(reason)
        self.reason = reason
        self.word_ids = word_ids


@dataclass
class Meaning:
    """A clause's meaning: a task, or a condition to maintain or avoid, and the guards it brings."""

    kind: str  # "achieve" | "maintain" | "avoid" | "guard"
    task: Task | None = None
    condition: str | None = None  # the propositional condition (for until / while / whenever / keep)
    guards: list[str] = field(default_factory=list)
    clause: Clause | None = None
    notes: list[str] = field(default_factory=list)

    def as_task_guards(self) -> list[str]:
        guards = list(self.guards)
        if self.kind == "maintain" and self.condition:
            guards.append(f"G({self.condition})")
        if self.kind == "avoid" and self.condition:
            guards.append(f"G({neg(self.condition)})")
        return guards

    def as_task(self) -> Task:
        guards = self.as_task_guards()
        task = self.task or Nothing()
        return Guarded(task, tuple(guards)) if guards else task


class Interpreter:
    """Give clauses meanings over a vocabulary and combine them into one task."""

    def __init__(self, vocabulary: Vocabulary, lexicon: Lexicon):
        self.vocabulary = vocabulary
        self.objects = isinstance(vocabulary, ObjectVocabulary)
        self.lexicon = lexicon
        self.grounder = (
            ObjectGrounder(vocabulary, lexicon) if self.objects else PlainGrounder(vocabulary, lexicon)
        )
        self.referents: list[NounPhrase] = []
        self.themes: set[int] = set()  # ids of referents that were things handled (picked up, carried)
        self.places: set[int] = set()  # ids of referents that were destinations
        self.notes: list[str] = []
        self.heuristic_ands = 0
        self.carried: list[str] | None = None  # plain domains: words of an object taken along ("chair")

    # ---- grounding --------------------------------------------------------------------------------------
    def _resolve(self, np: NounPhrase, prefer_theme: bool = False) -> NounPhrase:
        if np.anaphoric and np.head and not np.modifiers:
            same = [r for r in self._before(np) if r.head == np.head and r is not np]
            if same:  # "enter the room that is not green and continue through that room"
                self.notes.append(f"{np.text!r} -> {same[-1].text!r} (mentioned before)")
                return same[-1]
        if np.pronoun:
            before = self._before(np)
            if not before:
                raise GroundingError(f"{np.text!r} refers to nothing mentioned before it", np.word_ids)
            themes = [
                r for r in before if id(r) in self.themes or (not self.objects and self._movable_words(r))
            ]
            places = [r for r in before if id(r) in self.places]
            if np.text.lower() == "there" and places:
                ref = places[-1]  # "there": the last place gone to
            else:
                ref = themes[-1] if prefer_theme and themes else before[-1]
            self.notes.append(f"pronoun {np.text!r} -> {ref.text!r}")
            return ref
        if np.next_to is not None:
            np.next_to = self._resolve(np.next_to)
        self._resolve_landmarks(np)
        self._mention(np)
        return np

    def _resolve_landmarks(self, np: NounPhrase) -> None:
        """A relation's landmarks: pronouns resolved ("the ball to the left of it"); the landmarks are not
        mentions of their own (a later "it" means the phrase they describe, not them)."""
        for _, landmarks in np.relations:
            for i, landmark in enumerate(landmarks):
                if landmark.pronoun:
                    landmarks[i] = self._resolve(landmark)
                else:
                    self._resolve_landmarks(landmark)

    def _mention(self, np: NounPhrase) -> None:
        if (np.head or np.modifiers) and not np.pronoun and all(r is not np for r in self.referents):
            self.referents.append(np)

    def _before(self, np: NounPhrase) -> list[NounPhrase]:
        """The referents mentioned before a phrase in the text (all of them when it has no position)."""
        if not np.word_ids:
            return list(self.referents)
        start = min(np.word_ids)
        return [r for r in self.referents if not r.word_ids or max(r.word_ids) < start]

    def _mention_before_pronouns(self, c: Clause) -> None:
        """Phrases of a clause before its pronoun are its antecedents, whatever order the frame grounds the
        clause's arguments in ("go towards the blue room and up through it")."""
        phrases = sorted(
            (np for a in c.arguments for np in a.phrases if np.word_ids), key=lambda np: max(np.word_ids)
        )
        if any(np.pronoun for np in phrases):
            for np in phrases:
                if np.pronoun:
                    break
                self._mention(np)

    def _template(self, predicate: str) -> str:
        want = TEMPLATES[predicate]
        for name, template in self.vocabulary.templates.items():
            if template == want:
                return name
        raise GroundingError(f"the domain {self.vocabulary.name} has no predicate like {want!r}", [])

    def describe(self, np: NounPhrase) -> ObjectDescription:
        return self.grounder.describe(np)  # type: ignore[union-attr]

    def object_atom(self, predicate: str, np: NounPhrase) -> str:
        np = self._resolve(np)
        desc = self.describe(np)
        if desc.type == getattr(self.vocabulary, "agent", None):  # "go between the two doors"
            if predicate != "at":
                raise GroundingError(
                    f"{np.text!r} is a place, not a thing to {predicate.replace('_', ' ')}", np.word_ids
                )
            return self.vocabulary.atom(SPATIAL, desc)  # type: ignore[attr-defined]
        atom = self.vocabulary.atom(self._template(predicate), desc)  # type: ignore[attr-defined]
        if np.next_to is not None:
            rel = self.vocabulary.atom(
                self._template("next_to"),
                self.describe(np),  # type: ignore[attr-defined]
                self.describe(np.next_to),
            )
            atom = conj(atom, rel)
        return atom

    def place_atom(self, np: NounPhrase, extra: list[str] = ()) -> str:
        np = self._resolve(np)
        return self.grounder.ground(np, list(extra))  # type: ignore[union-attr]

    def relevant(self, arg: Argument) -> bool:
        """Plain domains: an adjunct that mentions nothing of the domain ("on the way", "through the hallway")
        is not about a proposition; it is left out, with a note in the derivation."""
        if self.objects:
            return True
        if all(
            not np.pronoun and not [w for w in np.words() if w not in STOP and w not in GENERIC_HEADS]
            for np in arg.phrases
        ):
            self.notes.append(f"ignored {' / '.join(np.text for np in arg.phrases)!r}: it names nothing")
            return False
        if arg.role in ("Destination", "Goal", "Theme", "Patient", "Except"):
            return True
        if any(np.pronoun or self.grounder.mentions_domain(np) for np in arg.phrases):  # type: ignore
            return True
        self.notes.append(
            f"ignored {' / '.join(np.text for np in arg.phrases)!r}: it names nothing of the domain"
        )
        return False

    def condition(self, arg: Argument, predicate: str = "at", extra: list[str] = ()) -> tuple[str, list[str]]:
        """The propositional condition an argument names, and the conditions it names negatively."""
        positives, negatives = [], []
        for np in arg.phrases:
            if not self.objects:
                np = self._resolve(np)  # "through that room", "through it": the antecedent, negation and all
            if not self.objects and np.quantifier == "any" and not np.negated and not np.modifiers:
                self.notes.append(f"{np.text!r}: any one, no particular proposition")
                continue
            if self.objects:
                atom = self.object_atom(predicate, np)
            elif self.carried and not extra and not np.negated:
                try:  # "get the chair ... go to the blue room": the room with the chair in it
                    atom = self.place_atom(np, self.carried)
                    self.notes.append(f"{np.text!r} with the {' '.join(self.carried)} taken along -> {atom}")
                    self.carried = None
                except GroundingError:
                    atom = self.place_atom(np, extra)
            else:
                atom = self.place_atom(np, extra)
            self.notes.append(f"ground {np.text!r} -> {'not ' if np.negated else ''}{atom}")
            (negatives if np.negated or arg.role == "Except" else positives).append(atom)
        if not positives:
            return "", negatives
        joined = disj(*positives) if arg.connective == "or" else conj(*positives)
        return joined, negatives

    # ---- clause meanings --------------------------------------------------------------------------------
    def clause_meaning(self, c: Clause) -> Meaning:
        self._mention_before_pronouns(c)
        if c.complement is not None and (
            not c.senses
            or c.lemma in ("make", "try", "keep", "continue", "avoid")
            or c.verb.lem in ("make", "try", "remember", "need", "have", "want")
        ):
            inner = self.clause_meaning(c.complement)
            concept = c.senses[0].concept if c.senses else ""
            if c.lemma == "avoid" or concept == "avoid":
                return self._polar(Meaning("avoid", None, inner.condition, inner.guards, c), c)
            if c.lemma == "keep" and not c.arguments:
                return self._polar(inner, c)  # "keep going": a continuation
            if not c.arguments or not c.senses:
                inner.clause = c
                return self._polar(inner, c)
        concept = self._concept(c)
        m = self._frame(c, concept)
        return self._polar(m, c)

    def _concept(self, c: Clause) -> str:
        concepts = c.concepts
        has_dest = bool(c.roles("Destination", "Next_To"))
        has_obj = any(
            a.role not in ("Destination", "Trajectory", "Initial_Location", "Next_To") and not a.preposition
            for a in c.arguments
        )
        if c.copular:
            return "be"
        if not self.objects and concepts and c.arguments:
            theme = next(
                (
                    a
                    for a in c.arguments
                    if not a.preposition
                    and a.role not in ("Destination", "Trajectory", "Initial_Location", "Next_To")
                ),
                None,
            )
            movable = theme is not None and any(np.pronoun or self._movable_words(np) for np in theme.phrases)
            if theme is not None and movable and has_dest and set(concepts) & {"go", "get", "carry", "put"}:
                return "carry"
            place = theme is not None and any(self._names_place(np) for np in theme.phrases)
            if (
                theme is not None
                and not movable
                and set(concepts) & {"get", "carry"}
                and (not has_dest or place)
            ):
                theme.role = "Trajectory" if c.subordinator is None else "Destination"
                return "go"  # "do not take the blue room", "take the red room into the green room": a way
            if (
                theme is not None
                and not place
                and has_dest
                and set(concepts) & {"carry", "put"}
                and self._moved_object(theme.phrases[0])
            ):
                return "carry"  # "push the box into the green room": the domain's one movable thing
            along = [
                a
                for a in c.arguments
                if a.preposition == "with" and any(self._movable_words(np) for np in a.phrases)
            ]
            if along and has_dest and "go" in concepts:
                along[0].role = "Theme"  # "move with the object to the green room": taking it along
                return "carry"
        if not has_obj and has_dest and "go" in concepts and "get" in concepts:
            return "go"  # "get to the green room": arriving, not obtaining
        if not concepts:
            if c.lemma in ("stop", "end", "finish", "arrive", "wait", "turn", "land", "start"):
                return "go"
            if self._is_way(c.arguments):
                return "go"  # "make your way to the green room"
            raise SemanticError(f"the verb {c.verb.text!r} means nothing this translator knows", [c.verb.id])
        if "carry" in concepts and has_dest and has_obj:
            return "carry"
        if "put" in concepts:
            return "put"
        if "get" in concepts and has_dest and has_obj and "carry" in concepts:
            return "carry"
        if self.objects and "go" in concepts and has_dest and has_obj and "carry" in concepts:
            return "carry"
        if set(concepts) & {"keep", "stay"} and (
            c.adverbs & {"away", "clear"}
            or any(a.preposition in ("out_of", "away_from", "off", "clear_of", "out") for a in c.arguments)
            or any(w.deprel == "compound:prt" and w.lem in ("out", "away", "off") for w in self._kids(c))
        ):
            return "avoid"  # "keep out of the yellow room", "stay away from the red room"
        if "continue" in concepts and has_dest:
            return "go"  # "continue into the green room"
        order = ["open", "get", "avoid", "keep", "stay", "leave", "go", "carry", "find", "continue"]
        if "keep" in concepts and not c.arguments:
            return "continue"
        return next(k for k in order if k in concepts)

    def _frame(self, c: Clause, concept: str) -> Meaning:
        self.notes.append(f"frame of {c.lemma!r}: {concept}")
        if concept in ("go", "find", "continue", "be", "leave"):
            return self._motion(c, concept)
        if concept in ("get", "open"):
            pred = "picked_up" if concept == "get" else "opened"
            arg = self._theme(c)
            if not self.objects:
                np = self._resolve(arg.phrases[0])
                words = self._movable_words(np)
                if words:
                    self.carried = words
                    self.notes.append(f"{np.text!r} is taken along (no proposition of its own)")
                    steps = [
                        Reach(self.condition(a)[0])
                        for a in c.arguments
                        if a is not arg and a.role in ("Destination", "Initial_Location") and self.relevant(a)
                    ]
                    task: Task = steps[0] if steps else Nothing()
                    return Meaning("achieve", task, None, [], c)
                cond, negs = self.condition(arg)
                return Meaning("achieve", Reach(cond), cond, [f"G({neg(n)})" for n in negs], c)
            for np in arg.phrases:
                if not np.pronoun:
                    self.themes.add(id(np))
            cond, negs = self.condition(arg, pred)
            if not cond:  # "pick up no key": only what not to do, as "go to no box" is
                return Meaning("achieve", None, None, [f"G({neg(n)})" for n in negs], c)
            state = "carrying" if concept == "get" else "open"
            return Meaning("achieve", Reach(cond), self._state_of(arg, state) or cond, [], c)
        if concept in ("put", "carry"):
            return self._transfer(c, concept)
        if concept in ("keep", "stay"):
            args = [a for a in c.arguments if a.role != "Trajectory" and self.relevant(a)]
            if not args:
                raise SemanticError(f"{c.verb.text!r}: keep what, stay where?", [c.verb.id])
            if self.objects and concept == "keep":
                theme_np = self._resolve(args[0].phrases[0], prefer_theme=True)
                cond = self.vocabulary.atom(self._template("carrying"), self.describe(theme_np))  # type: ignore
            elif self.objects:
                cond, _ = self.condition(args[0], "at")
            else:
                cond, _ = self.condition(args[0])
            return Meaning("maintain", None, cond, [], c)
        if concept == "avoid":
            conds = []
            goals = [a for a in c.arguments if a.role == "Destination" and a.preposition and self.relevant(a)]
            for a in c.arguments:
                if a in goals:
                    continue
                if not self.relevant(a):
                    continue
                cond, _negs = self.condition(a)
                if cond:
                    conds.append(cond)
            if not conds:
                raise SemanticError(f"{c.verb.text!r}: avoid what?", [c.verb.id])
            if goals:
                # "avoid the red room on your way to the blue room"
                goal = self.condition(goals[-1])[0]
                return Meaning("achieve", Reach(goal), goal, [f"G({neg(disj(*conds))})"], c)
            return Meaning("avoid", None, disj(*conds), [], c)
        raise SemanticError(f"no frame for the verb {c.verb.text!r}", [c.verb.id])

    def _movable_words(self, np: NounPhrase) -> list[str] | None:
        """Plain domains: the words of a movable object ("chair"; "the object" when there is one kind)."""
        movable = self.grounder.movable_objects()  # type: ignore[union-attr]
        if np.head in movable:
            return [np.head]
        if np.head in ("object", "thing", "item") and len(movable) == 1:
            self.notes.append(f"{np.text!r} -> the domain's one movable object, {movable[0]!r}")
            return movable
        if np.head and len(movable) == 1 and self.lexicon.noun_similarity(np.head, movable[0]) >= 0.7:
            return movable
        return None

    def _names_place(self, np: NounPhrase) -> bool:
        """Plain domains: a phrase whose head is a word of the domain's names ("the red room"), or a colour
        alone ("red"); a noun only similar to one ("box" ~ "room") is not enough."""
        if self.objects or np.pronoun:
            return False
        if not np.head:
            return any(self.lexicon.is_colour(m) for m in np.modifiers)
        return np.head in self.grounder.distinguishing  # type: ignore[union-attr]

    def _moved_object(self, np: NounPhrase) -> list[str] | None:
        """Plain domains with one movable kind of thing: the theme of a caused motion ("push the box into the
        green room") that names no place of the domain is that thing, whatever the speaker calls it."""
        movable = self.grounder.movable_objects()  # type: ignore[union-attr]
        if self.objects or len(movable) != 1 or np.pronoun or not np.head:
            return None
        if np.head in GENERIC_HEADS or self._names_place(np):
            return None
        if not self.lexicon.is_noun(np.head):
            return None
        self.notes.append(f"{np.text!r} is moved: the domain's one movable object, {movable[0]!r}")
        return movable

    def _state_of(self, arg: Argument, predicate: str) -> str | None:
        if not self.objects:
            return None
        try:
            return self.condition(arg, predicate)[0]
        except GroundingError:
            return None

    def _theme(self, c: Clause) -> Argument:
        for a in c.arguments:
            if a.role not in ("Trajectory", "Initial_Location", "Next_To") and not a.preposition:
                return a
        for a in c.arguments:
            if a.role not in ("Trajectory", "Initial_Location", "Next_To"):
                return a
        raise SemanticError(f"{c.verb.text!r} needs an object: {c.verb.text} what?", [c.verb.id])

    def _motion(self, c: Clause, concept: str) -> Meaning:
        steps: list[Task] = []
        guards: list[str] = []
        final = None
        if c.subject is not None and c.copular:
            # "until the door is open": a state of the subject
            attr = c.verb.lem
            if self.objects and attr == "open":
                cond = self.object_atom("open", c.subject)
                return Meaning("achieve", Reach(cond), cond, [], c)
        for rel in c.roles("Next_To"):
            # "go to the box next to the key": the relation describes the destination
            before = [a for a in c.arguments if a.role in PLACE_ROLES and a.phrases]
            if before and rel.phrases:
                before[-1].phrases[-1].next_to = rel.phrases[0]
        sources = [a for a in c.roles("Initial_Location") if self.relevant(a)]
        paths = [a for a in c.roles("Trajectory") if self.relevant(a)]
        dests = [
            a
            for a in c.arguments
            if (a.role in PLACE_ROLES or a.role.startswith("prep:") or a.role == "Except")
            and a.role not in ("prep:after", "prep:before")
            and self.relevant(a)
        ]
        if self._is_way(dests):
            dests = [a for a in dests if not self._is_way([a])]
        if not self.objects:
            for a in c.arguments:  # "go under the object and move it": the object is what "it" refers to
                for p in a.phrases:
                    if not p.pronoun and self._movable_words(p):
                        self._mention(p)
            # "go to the chair", "find the chair": approaching a movable object is no proposition of its own
            for group in (paths, dests):
                for a in list(group):
                    if a.phrases and all(not p.pronoun and self._movable_words(p) for p in a.phrases):
                        self.notes.append(f"{a.phrases[0].text!r}: approaching an object, no proposition")
                        self.referents.extend(a.phrases)  # "go to the object ... and move it"
                        group.remove(a)
        if concept == "leave" and not dests and not sources:
            sources, dests = dests, []
        if (
            concept == "leave"
            and not dests
            and sources
            and not self.objects
            and all(
                not self.grounder.mentions_domain(p) or (p.head and not p.modifiers)  # type: ignore[union-attr]
                for p in sources[-1].phrases
            )
        ):
            # "leave this room": the room the agent is in, which names no proposition
            self.notes.append(f"{sources[-1].phrases[0].text!r}: where the agent is, no proposition")
            sources = []
        if concept != "leave" and sources:
            # "go from the blue room to the red room": where the motion starts is not a goal
            self.notes.append(
                f"source {' / '.join(np.text for a in sources for np in a.phrases)!r} is a "
                "starting point, not a goal"
            )
            sources = []
        for a in c.arguments:
            if a.role in ("prep:before", "prep:after") and self.relevant(a):
                # "go to the green room before the blue room", "... after the red room"
                if a.role == "prep:before":
                    dests.append(a)
                else:
                    paths.insert(0, a)
        for group in (sources, paths, dests):
            for a in group:
                if a.connective == "and" and len(a.phrases) > 1 and not any(p.negated for p in a.phrases):
                    parts = tuple(Reach(self.condition(Argument(a.role, [p]))[0]) for p in a.phrases)
                    steps.append(Both(parts))
                    final = parts[-1].condition
                    continue
                cond, negs = self.condition(a)
                guards.extend(f"G({neg(n)})" for n in negs)
                if group is dests:
                    self.places.update(id(p) for p in a.phrases)
                if cond:
                    steps.append(Reach(cond))
                    final = cond
        if concept == "leave" and not dests and sources:
            left = self.condition(sources[-1])[0]
            if left:  # "leave no box" names only what not to reach: its guard, above
                steps.append(Reach(neg(left)))
                final = neg(left)
        if not steps:
            if guards:
                return Meaning("achieve", None, None, guards, c)
            # "keep going", "come back", "stop": motion with no place says nothing to achieve
            self.notes.append(f"{c.verb.text!r} names no place: nothing to achieve")
            return Meaning("achieve", Nothing(), None, [], c)
        if c.count and len(steps) == 1 and final:
            return self._counted(c, final, guards)
        if "again" in c.adverbs and final:
            # "go there again": leave it, then come back
            steps[-1:] = [Reach(neg(final)), steps[-1]]
        task = steps[0]
        for s in steps[1:]:
            task = Seq(task, s)
        return Meaning("achieve", task, final, guards, c)

    def _kids(self, c: Clause) -> list:
        return getattr(c, "particles", [])

    def _takes_along(self, c: Clause) -> bool:
        return "get" in c.concepts and any(
            self._movable_words(np)
            for a in c.arguments
            if not a.preposition
            for np in a.phrases
            if not np.pronoun
        )

    def _is_way(self, args: list[Argument]) -> bool:
        """A way that does not say where it goes ("make your way to", "the shortest path to"); "the red path"
        names a place by its colour."""
        return any(
            np.head in ("way", "path", "route", "course")
            and not any(self.lexicon.is_colour(m) for m in np.modifiers)
            for a in args
            for np in a.phrases
        )

    def _counted(self, c: Clause, cond: str, guards: list[str]) -> Meaning:
        mode, n = c.count
        task: Task = Times(cond, n) if mode in ("at_least", "exactly") else Nothing()
        if mode in ("at_most", "exactly"):
            guards = [*guards, at_most(cond, n)]
        self.notes.append(f"count: {mode.replace('_', ' ')} {n} times {cond}")
        return Meaning("achieve", task, cond, guards, c)

    def _transfer(self, c: Clause, concept: str) -> Meaning:
        theme = self._theme(c)
        nexts = c.roles("Next_To")
        dests = c.roles("Destination", "Goal")
        lifted = theme.phrases[0].next_to
        if not nexts and lifted is not None and not theme.phrases[0].pronoun:
            # "put the ball on your right next to the key": the parser hung "next to" on the ball
            theme.phrases[0].next_to = None
            nexts = [Argument("Next_To", [lifted], "and", "next_to")]
        if self.objects:
            if nexts or dests:
                target = (nexts or dests)[0]
                m = self._resolve(theme.phrases[0], prefer_theme=True)
                f = self._resolve(target.phrases[0])
                atom = self.vocabulary.atom(
                    self._template("put_next_to"),  # type: ignore[attr-defined]
                    self.describe(m),
                    self.describe(f),
                )
                # BabyAI's verifier counts a drop only after the step its clause starts (it must have seen
                # the object carried before): the put event completes strictly later.
                return Meaning("achieve", Reach(atom, strict=True), atom, [], c)
            theme_np = self._resolve(theme.phrases[0], prefer_theme=True)
            self.themes.add(id(theme_np))
            cond = self.vocabulary.atom(self._template("carrying"), self.describe(theme_np))  # type: ignore
            if c.lemma in ("put_down", "drop", "set_down", "release", "let_go"):
                return Meaning("achieve", Reach(neg(cond)), neg(cond), [], c)
            return Meaning("maintain", None, cond, [], c)
        if not dests:
            if c.lemma in ("put_down", "drop", "release"):
                raise SemanticError(
                    f"{c.verb.text!r}: this domain has no proposition for dropping", [c.verb.id]
                )
            theme_np = self._resolve(theme.phrases[0], prefer_theme=True)
            if self._movable_words(theme_np):
                # "push the chair over", "push the chair across the red room": moving it nowhere in particular
                # names no proposition of its own; the places it goes through are reached
                self.notes.append(f"{theme_np.text!r} is moved, to no place: no proposition of its own")
                steps = [
                    Reach(self.condition(a)[0])
                    for a in c.arguments
                    if a is not theme and a.role == "Trajectory" and self.relevant(a)
                ]
                task: Task = steps[0] if steps else Nothing()
                for s in steps[1:]:
                    task = Seq(task, s)
                return Meaning("achieve", task, None, [], c)
            cond, _ = self.condition(theme)
            return Meaning("achieve", Reach(cond), cond, [], c)
        # caused motion in a plain domain: the destination with the theme in it ("blue room with chair")
        if theme in dests:
            # "locate the object, push to the green room": the object left out is the one handled before
            handled = [r for r in self.referents if self._movable_words(r)]
            if not handled:
                raise SemanticError(f"{c.verb.text!r}: {c.verb.text} what?", [c.verb.id])
            self.notes.append(f"{c.verb.text!r} has no object: {handled[-1].text!r}, handled before")
            theme = Argument("Theme", [handled[-1]])
        theme_np = self._resolve(theme.phrases[0], prefer_theme=True)
        words = (
            self._movable_words(theme_np)
            or self._moved_object(theme_np)
            or [w for w in theme_np.words() if not self.lexicon.is_colour(w)]
        )
        # where the theme is ("the chair in the red room", "from the red room") comes first
        before = [
            a
            for a in c.arguments
            if a is not dests[-1]
            and a is not theme
            and a.role in ("Destination", "Initial_Location", "Trajectory")
            and self.relevant(a)
        ]
        steps = [Reach(self.condition(a)[0]) for a in before]
        self.carried = None
        cond, _ = self.condition(dests[-1], extra=words)
        task: Task = Reach(cond)
        for s in reversed(steps):
            task = Seq(s, task)
        return Meaning("achieve", task, cond, [], c)

    def _polar(self, m: Meaning, c: Clause) -> Meaning:
        if c.negated or "never" in c.adverbs:
            cond = m.condition
            if cond is None:
                raise SemanticError(f"{c.verb.text!r}: not doing what?", [c.verb.id])
            if m.kind == "avoid":
                return Meaning("maintain", None, cond, m.guards, c)  # "do not avoid" - rare
            if "leave" in c.concepts and c.roles("Initial_Location", "Theme", "Destination", "Location"):
                # "don't leave the third floor": stay there
                place = self.condition(next(a for a in c.arguments if self.relevant(a)))[0]
                return Meaning("maintain", None, place, m.guards, c)
            paths = [self.condition(a)[0] for a in c.roles("Trajectory") if self.relevant(a)]
            dests = [a for a in c.roles("Destination", "Goal") if self.relevant(a)]
            if paths and dests and m.kind == "achieve":
                # "don't go through the red room towards the blue room": the way is negated, not the goal
                goal = self.condition(dests[-1])[0]
                return Meaning("achieve", Reach(goal), goal, [*m.guards, f"G({neg(disj(*paths))})"], c)
            # "never go through X", "do not go to X": every place the clause mentions is avoided
            places = [s.condition for s in _reaches(m.task)] if m.task else [cond]
            return Meaning("avoid", None, disj(*places) if places else cond, m.guards, c)
        return m

    # ---- combination ------------------------------------------------------------------------------------
    def combine(self, clauses: list[Clause]) -> Task:
        meanings = [self.clause_meaning(c) for c in clauses]
        any_order = self._any_order(clauses)
        groups: list[list[Meaning]] = []
        reverse: list[bool] = []
        immediate: list[bool] = []
        for m in meanings:
            c = m.clause
            adv = c.adverbs if c else set()
            starts = bool(groups) and (
                c.coordinator in ("then",) or adv & STEP_STARTERS or adv & {"first", "before_that"}
            )
            starts = starts and not c.subordinator
            if not groups or starts:
                groups.append([m])
                reverse.append(bool(groups[:-1]) and bool(adv & {"first", "before_that", "beforehand"}))
                immediate.append(bool(adv & {"immediately", "directly", "straight"}))
            else:
                groups[-1].append(m)
        tasks = [self._group(g, any_order) for g in groups]
        order = list(range(len(tasks)))
        for i in range(1, len(tasks)):
            if reverse[i]:
                order.remove(i)
                order.insert(order.index(i - 1) if i - 1 in order else 0, i)
        task = tasks[order[0]]
        for i in order[1:]:
            task = Seq(task, tasks[i], immediate[i])
        return task

    @staticmethod
    def _any_order(clauses: list[Clause]) -> bool:
        for c in clauses:
            for a in c.arguments:
                for np in a.phrases:
                    if np.head == "order" and "any" in np.text.lower():
                        return True
        return False

    def _group(self, group: list[Meaning], any_order: bool) -> Task:
        """A group between sequence markers: a main chain with subordinate chains."""
        if group[0].clause and group[0].clause.subordinator and len(group) > 1:
            # fronted subordinate: "whenever you see a ball, pick it up"; "after you open the door, go ..."
            sub, rest = group[0], group[1:]
            return self._subordinate(
                self._chain(rest, any_order), sub.clause.subordinator, [sub], any_order
            ).as_task()
        main: list[Meaning] = []
        i = 0
        while i < len(group) and not (group[i].clause and group[i].clause.subordinator and main):
            main.append(group[i])
            i += 1
        result = None
        while i < len(group):
            marker = group[i].clause.subordinator
            j = i + 1
            while j < len(group) and not group[j].clause.subordinator:
                j += 1
            # the subordinate clause modifies the clause its verb hangs off: the whole chain when that is the
            # chain's first clause ("A and B after you C"), else the later ones ("A and keep B until C")
            head = group[i].clause.verb.head
            k = next((n for n, m in enumerate(main) if m.clause and m.clause.verb.id == head), 0)
            if result is None and k > 0 and marker in LOW_ATTACHING:
                tail = self._subordinate(self._chain(main[k:], any_order), marker, group[i:j], any_order)
                result = self._chain([*main[:k], tail], any_order)
            else:
                base = result if result is not None else self._chain(main, any_order)
                result = self._subordinate(base, marker, group[i:j], any_order)
            i = j
        if result is None:
            result = self._chain(main, any_order)
        return result.as_task() if isinstance(result, Meaning) else result

    def _chain(self, ms: list[Meaning], any_order: bool) -> Meaning:
        """Clauses joined by "and" / "or" (or nothing)."""
        acc = ms[0]
        for m in ms[1:]:
            coord = (m.clause.coordinator if m.clause else "and") or self._juxtaposed(m)
            acc = self._coordinate(acc, m, coord, any_order)
        return acc

    @staticmethod
    def _juxtaposed(m: Meaning) -> str:
        """Clauses side by side with no conjunction ("go to the red room go to the green room") are
        successive instructions; after a comma alone, the Baby Language's list reading ("and") stays."""
        return "and" if m.clause and m.clause.after_comma else "then"

    def _sequential_and(self, a: Meaning, b: Meaning) -> bool:
        """Whether "A and B" is "A and then B" (the verb frames say so), rather than "both, any order"."""
        cb, ca = b.clause, a.clause
        if cb is None or ca is None:
            return False
        if not self.objects:
            # outside the Baby Language (whose "and" is defined as "both, in any order"), "and" between two
            # actions is read in order, as people mean "go into the red room and enter the green room"
            return True
        concepts_b = set(cb.concepts)
        if concepts_b & {"continue", "leave"} or cb.lemma in ("stop", "end", "finish", "exit", "proceed"):
            return True
        if any(np.pronoun for arg in cb.arguments for np in arg.phrases):
            return True
        if not self.objects and ({"carry", "put"} & concepts_b) and cb.roles("Destination"):
            return True  # caused motion starts where the previous motion ended
        if not self.objects and (self._takes_along(ca) or self._takes_along(cb)):
            return True  # "go to the red room and take the chair and go to the blue room"
        # a path, then where it leads
        return bool(ca.roles("Trajectory") and not ca.roles("Destination", "Goal"))

    def _coordinate(self, a: Meaning, b: Meaning, coord: str, any_order: bool) -> Meaning:
        if b.kind in ("avoid", "maintain") or a.kind in ("avoid", "maintain"):
            # a condition beside a task constrains the whole group
            task_side = [m for m in (a, b) if m.kind == "achieve"]
            guards: list[str] = []
            for m in (a, b):
                guards.extend(m.guards)
                if m.kind == "maintain" and m.condition:
                    guards.append(f"G({m.condition})")
                if m.kind == "avoid" and m.condition:
                    guards.append(f"G({neg(m.condition)})")
            tasks = [m.task for m in task_side if m.task is not None]
            task = tasks[0] if len(tasks) == 1 else (Both(tuple(tasks)) if tasks else None)
            return Meaning("achieve", task, task_side[0].condition if task_side else None, guards, b.clause)
        ta, tb = a.task or Nothing(), b.task or Nothing()
        guards = [*a.guards, *b.guards]
        if coord == "or":
            return Meaning(
                "achieve", Either((ta, tb)), disj(a.condition or TRUE, b.condition or TRUE), guards, b.clause
            )
        immediately = bool(b.clause and b.clause.adverbs & {"immediately", "directly"})
        if coord in ("but", "then") or immediately or (not any_order and self._sequential_and(a, b)):
            if coord not in ("but", "then") and not immediately:
                self.heuristic_ands += 1
            return Meaning(
                "achieve",
                Seq(ta, tb, "immediately" in (b.clause.adverbs if b.clause else ())),
                b.condition,
                guards,
                b.clause,
            )
        return Meaning("achieve", Both((ta, tb)), b.condition, guards, b.clause)

    def _subordinate(self, main: Meaning, marker: str, subs: list[Meaning], any_order: bool) -> Meaning:
        sub = self._chain(subs, any_order)
        sub_first = subs[0].clause
        if (
            marker == "when"
            and sub_first
            and ("VerbForm=Ger" in sub_first.verb.feats or "VerbForm=Part" in sub_first.verb.feats)
        ):
            marker = "while"  # "avoid the blue room when proceeding to the green room"
        if marker in ("to", "so", "in_order_to", "by", "after", "once", "before") and (
            sub.kind in ("avoid", "maintain")
            or (main.kind in ("avoid", "maintain") and marker not in ("after", "once", "before"))
        ):
            # "avoid the red room to reach the blue room", "get to the blue room by avoiding the green room"
            task_side, cond_side = (main, sub) if sub.kind in ("avoid", "maintain") else (sub, main)
            return Meaning(
                "achieve",
                task_side.as_task(),
                task_side.condition,
                [*cond_side.as_task_guards()],
                main.clause,
            )
        main_task = main.task or Nothing()
        sub_task = sub.task or (Reach(sub.condition) if sub.condition else Nothing())
        guards = [*main.guards, *sub.guards]
        immediate = bool(sub_first and sub_first.adverbs & {"immediately", "directly", "right"})
        if marker in ("after", "once", "when", "as_soon_as", "upon", "since"):
            if marker == "as_soon_as":
                immediate = True
            if main.kind in ("avoid", "maintain"):
                return Meaning(
                    "achieve", Seq(sub_task, main.as_task(), immediate), None, sub.guards, main.clause
                )
            only = main.clause and "only" in main.clause.adverbs
            if only and main.condition:
                guards.append(f"({neg(main.condition)}) U ({now(sub_task, TRUE)})")
            return Meaning(
                "achieve", Seq(sub_task, main_task, immediate), main.condition, guards, main.clause
            )
        if marker in ("before",):
            if main.kind == "avoid":
                return Meaning(
                    "achieve", Hold(neg(main.condition), sub_task), sub.condition, guards, main.clause
                )
            return Meaning("achieve", Seq(main_task, sub_task), sub.condition, guards, main.clause)
        if marker in ("until", "till"):
            if main.kind == "avoid":
                return Meaning(
                    "achieve", Hold(neg(main.condition), sub_task), sub.condition, guards, main.clause
                )
            if main.kind == "maintain":
                return Meaning("achieve", Hold(main.condition, sub_task), sub.condition, guards, main.clause)
            return Meaning("achieve", Seq(main_task, sub_task), sub.condition, guards, main.clause)
        if marker in ("while", "as", "whilst"):
            for m, other in ((sub, main), (main, sub)):
                # one that names nothing of the domain ("avoiding any other objects") guards nothing
                if m.kind in ("avoid", "maintain") and m.condition:
                    g = f"G({m.condition})" if m.kind == "maintain" else f"G({neg(m.condition)})"
                    return Meaning("achieve", other.task, other.condition, [*guards, g], main.clause)
            for first, second in ((main, sub), (sub, main)):
                way = first.clause and (
                    first.clause.roles("Trajectory")
                    or (first.clause.complement and first.clause.complement.roles("Trajectory"))
                )
                if way and second.task is not None:
                    # "go through the blue room while moving to the green room", "... while being sure to
                    # pass through the blue room": the way, then the goal
                    return Meaning(
                        "achieve",
                        Seq(first.task or Nothing(), second.task),
                        second.condition,
                        guards,
                        main.clause,
                    )
            if (
                main.condition
                and sub.condition
                and isinstance(main_task, Reach)
                and isinstance(sub_task, Reach)
            ):
                both = conj(main.condition, sub.condition)
                return Meaning("achieve", Reach(both), both, guards, main.clause)
            return Meaning("achieve", Both((main_task, sub_task)), main.condition, guards, main.clause)
        if marker == "unless":
            if main.kind in ("avoid", "maintain"):
                cond = neg(main.condition) if main.kind == "avoid" else main.condition
                s = now(sub_task, TRUE)
                guards.append(f"(({cond}) U ({s})) | G({cond})")
                return Meaning("achieve", None, None, guards, main.clause)
            return Meaning("achieve", Either((main_task, sub_task)), main.condition, guards, main.clause)
        if marker == "without":
            places = [r.condition for r in _reaches(sub.task)] if sub.task else []
            if sub.condition and not places:
                places = [sub.condition]
            if sub_first and "first" in sub_first.adverbs:
                return Meaning(
                    "achieve", Hold(neg(disj(*places)), main_task), main.condition, main.guards, main.clause
                )
            return Meaning(
                "achieve",
                main.task,
                main.condition,
                [*guards, *(f"G({neg(p)})" for p in places)],
                main.clause,
            )
        if marker in ("whenever", "if", "every_time", "each_time", "wherever"):
            # the trigger is what completes the clause: the event ("you pick up a key"), not its after-state
            trigger = sub.task.condition if isinstance(sub.task, Reach) else sub.condition
            if trigger is None:
                raise SemanticError("'whenever' needs a condition", sub_first.word_ids if sub_first else [])
            body = main.as_task()
            resp = (
                f"X({now(body, TRUE)})"
                if (immediate or (main.clause and "immediately" in main.clause.adverbs))
                else seq_formula(body)
            )
            return Meaning("achieve", None, None, [f"G(({trigger}) -> ({resp}))"], main.clause)
        if marker in ("to", "so", "in_order_to"):
            return Meaning("achieve", Seq(main_task, sub_task), sub.condition, guards, main.clause)
        if marker in ("by",):
            return Meaning("achieve", Seq(sub_task, main_task), main.condition, guards, main.clause)
        return Meaning("achieve", Seq(main_task, sub_task), sub.condition, guards, main.clause)


def _reaches(task: Task | None) -> list[Reach]:
    if task is None:
        return []
    if isinstance(task, Reach):
        return [task]
    out: list[Reach] = []
    for child in ("first", "second", "task"):
        if hasattr(task, child):
            out += _reaches(getattr(task, child))
    for p in getattr(task, "parts", ()):
        out += _reaches(p)
    return out
