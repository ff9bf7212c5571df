"""Clause segmentation and verb frames: from a dependency parse to clauses with connectives and arguments.

Every predicate (a verb, a copular predicate, or a root that the lexicon knows as a verb) heads a clause.
A clause has its verb's senses (VerbNet classes, from the shipped lexicon), polarity, adverbs, its
subordinator ("after", "until", "while", "without", "whenever", ...) and its arguments: noun phrases with the
thematic role their preposition or the verb's object slot gives them (Destination, Trajectory, Theme, ...).
Connective adverbs ("then", "first", "finally", "immediately") are read in text order: they belong to the next
predicate, which is robust to the parser attaching them one clause too high.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from rbp_nlp.grounding import LOCATIONS, GroundingError, NounPhrase
from rbp_nlp.lexicon import NUMBER_WORDS, PREPOSITION_ROLES, Lexicon, VerbSense
from rbp_nlp.syntax import Parse, Word

NEGATIONS = {"not", "n't", "never", "no", "nt"}
MAX_COUNT = 10  # "N times": the formula nests about 4 N operators deep (the logic core allows 128)
NP_NEGATIONS = NEGATIONS | {"non", "except"}
SEQUENCE_ADVERBS = {
    "then",
    "next",
    "afterwards",
    "afterward",
    "later",
    "finally",
    "subsequently",
    "lastly",
    "thereafter",
    "eventually",
}
BEFORE_ADVERBS = {"first", "beforehand", "initially"}
SUBORDINATORS = {
    "after",
    "before",
    "until",
    "till",
    "while",
    "unless",
    "without",
    "whenever",
    "when",
    "once",
    "if",
    "as",
    "by",
    "to",
    "whilst",
    "every_time",
    "each_time",
    "as_soon_as",
    "so",
    "because",
    "upon",
    "since",
}
AGENTS = {"you", "we", "i", "robot", "agent", "drone", "bot", "he", "she", "they", "u"}
AGENT_HEAD = "agent"  # the head of a place phrase the agent itself stands in ("between the two doors")
NOMINAL = {"NOUN", "PROPN", "PRON", "NUM", "X", "ADJ", "SYM", "DET"}
PRONOUNS = {"it", "them", "that", "this", "those", "these", "there", "him", "her", "itself"}
PART_NOUNS = {
    "way",
    "middle",
    "center",
    "centre",
    "end",
    "side",
    "corner",
    "inside",
    "edge",
    "part",
    "area",
    "entrance",
    "back",
    "front",
    "door",
    "doorway",
    "interior",
    "rest",
    "section",
}
TRANSPARENT = {
    "make",
    "try",
    "remember",
    "need",
    "have",
    "want",
    "be",
    "attempt",
    "manage",
    "begin",
    "start",
    "ensure",
    "please",
    "like",
    "let",
    "able",
    "sure",
    "going",
    "plan",
    "must",
}


@dataclass
class Argument:
    """A noun phrase (or its coordination) in a thematic role of a clause."""

    role: str
    phrases: list[NounPhrase]
    connective: str = "and"  # how several phrases combine: "and" / "or"
    preposition: str = ""


@dataclass
class Clause:
    """One predicate and what hangs off it."""

    verb: Word
    lemma: str  # phrasal lemma when there is a particle: "pick_up"
    senses: tuple[VerbSense, ...]
    negated: bool = False
    adverbs: set[str] = field(default_factory=set)
    subordinator: str | None = None
    coordinator: str | None = None  # "and" / "or" / "but" linking it to the previous clause
    arguments: list[Argument] = field(default_factory=list)
    count: tuple[str, int] | None = None  # ("at_least" | "at_most" | "exactly", n)
    complement: Clause | None = None  # the verb's clausal object ("avoid going through X", "keep going")
    subject: NounPhrase | None = None  # a non-agent subject ("until the door is open")
    copular: bool = False
    after_comma: bool = False  # a comma right before the clause (", then" / a Baby Language list)
    word_ids: list[int] = field(default_factory=list)

    @property
    def concepts(self) -> list[str]:
        return [s.concept for s in self.senses]

    def roles(self, *roles: str) -> list[Argument]:
        return [a for a in self.arguments if a.role in roles]


class Segmenter:
    """Turn a :class:`Parse` into clauses, in text order."""

    def __init__(self, lexicon: Lexicon):
        self.lexicon = lexicon
        self.trailing_adverbs: set[str] = set()

    # ---- predicates -------------------------------------------------------------------------------------
    def is_predicate(self, parse: Parse, w: Word) -> bool:
        if w.lem in ("next", "front") or w.rel in ("amod", "compound", "det", "case", "fixed", "flat"):
            return False
        kids = parse.children(w.id)
        if w.upos == "VERB":
            if w.deprel == "acl:relcl" and any(k.rel == "cop" for k in kids):
                return False
            return not (w.rel == "acl" and w.feats.find("VerbForm=Part") >= 0 and w.lem not in self._verbs())
        if any(k.rel == "cop" for k in kids) and w.rel in (
            "root",
            "advcl",
            "conj",
            "ccomp",
            "parataxis",
            "xcomp",
        ):
            return True
        if w.upos in ("NOUN", "PROPN", "NUM", "PRON", "DET") and w.id != 1:
            return False
        if self.lexicon.is_verb(w.lem) and w.rel in ("root", "conj", "parataxis", "advcl", "xcomp", "ccomp"):
            return any(k.rel in ("obj", "obl", "compound", "advmod", "mark", "nsubj") for k in kids) or (
                w.rel == "root" and w.id == 1
            )
        return False

    def _verbs(self) -> set[str]:
        return {"pass", "go", "cross", "enter", "use", "get", "avoid", "take", "leave", "reach", "visit"}

    # ---- clauses ----------------------------------------------------------------------------------------
    def clauses(self, parse: Parse) -> list[Clause]:
        preds = [w.id for w in parse if self.is_predicate(parse, w)]
        if not preds and len(parse) and self.lexicon.is_verb(parse.words[1].lem):
            preds = [1]
        pred_set = set(preds)
        owner = {}
        for w in parse:
            j = w.id
            while j and j not in pred_set:
                j = parse.words[j].head
            owner[w.id] = j
        clauses = {p: self._clause(parse, p, pred_set, owner) for p in preds}
        self._linear_connectives(parse, preds, clauses)
        # clausal complements ("avoid going", "keep going", "make sure to go") are folded into their verb
        out = []
        for p in preds:
            c = clauses[p]
            w = parse.words[p]
            head = parse.words[w.head] if w.head else None
            while (
                head is not None
                and head.id not in clauses
                and head.lem in TRANSPARENT
                and head.rel in ("xcomp", "ccomp")
                and head.head
            ):
                head = parse.words[head.head]  # "make sure to go": through the adjective to its verb
            if (
                head is not None
                and head.id in clauses
                and w.rel in ("xcomp", "ccomp")
                and c.subordinator in (None, "to")
                and (not clauses[head.id].senses or head.lem in TRANSPARENT or head.lem in ("avoid", "keep"))
            ):
                parent = clauses[head.id]
                if parent.complement is None and not (parent.arguments and head.lem == "avoid"):
                    parent.complement = c
                    continue
            if head is not None and w.rel == "acl" and c.subordinator is None and head.id not in clauses:
                c.subordinator = "while" if "VerbForm=Part" in w.feats else None
            out.append(c)
        return out

    def _clause(self, parse: Parse, p: int, preds: set[int], owner: dict[int, int]) -> Clause:
        v = parse.words[p]
        kids = parse.children(p)
        particle = next((k.lem for k in kids if k.deprel == "compound:prt"), None)
        lemma = v.lem
        senses = ()
        if particle:
            senses = self.lexicon.verb_senses(f"{lemma}_{particle}")
            if senses:
                lemma = f"{lemma}_{particle}"
        senses = senses or self.lexicon.verb_senses(lemma)
        clause = Clause(v, lemma, senses, word_ids=[i for i, o in owner.items() if o == p])
        clause.particles = [k for k in kids if k.deprel == "compound:prt"]  # type: ignore[attr-defined]
        clause.copular = any(k.rel == "cop" for k in kids)
        for k in kids:
            if k.lem in NEGATIONS and k.rel in ("advmod", "neg", "det", "aux", "discourse"):
                clause.negated = True
            elif k.rel == "advmod":
                clause.adverbs.add(k.lem)
                if k.lem in ("when", "whenever", "once", "wherever") and k.id < v.id:
                    clause.subordinator = k.lem
            elif k.rel == "mark":
                fixed = [f.lem for f in parse.children(k.id, "fixed")]
                mark = "_".join([k.lem, *fixed])
                if mark in SUBORDINATORS or k.lem in SUBORDINATORS:
                    new = mark if mark in SUBORDINATORS else k.lem
                    if clause.subordinator not in ("until", "till"):  # "until after you ...": until
                        clause.subordinator = new
            elif k.rel == "aux" and k.lem in NEGATIONS:
                clause.negated = True
            elif k.rel in ("cc",) and k.lem in ("and", "or", "but", "either", "then", "&"):
                clause.coordinator = "then" if k.lem == "then" else k.lem
        if clause.subordinator == "to" and v.rel not in ("advcl", "xcomp", "acl"):
            clause.subordinator = None
        self.trailing_adverbs = set()
        self._arguments(parse, clause, v, preds)
        clause.adverbs |= self.trailing_adverbs
        clause.count = self._count(parse, clause)
        return clause

    def _linear_connectives(self, parse: Parse, preds: list[int], clauses: dict[int, Clause]) -> None:
        """Sequence adverbs, negation and coordinators belong to the next predicate in the text."""
        pred_sorted = sorted(preds)
        for w in parse:
            nxt = next((p for p in pred_sorted if p >= w.id), None)
            if nxt is None:
                continue
            c = clauses[nxt]
            low = w.lem
            if low in (",", ";") and nxt != pred_sorted[0]:
                c.after_comma = True
            if low == "next" and w.id < len(parse) and parse.words[w.id + 1].lem == "to":
                continue  # "next to": a relation, not "next, ..."
            if (
                low in SEQUENCE_ADVERBS
                or low in BEFORE_ADVERBS
                or low in ("immediately", "directly", "always", "straight", "again", "also")
            ):
                head = parse.words[w.head] if w.head else None
                ordinal = w.rel in ("amod", "compound", "nummod") and head is not None and head.id > w.id
                if ordinal:
                    continue  # "the first floor", "the next room": an ordinal of the noun after it
                if low in BEFORE_ADVERBS | {"again", "too"} and w.head in clauses and w.head < w.id:
                    clauses[w.head].adverbs.add(low)  # "go through the purple room first, then ..."
                    continue
                if w.rel in ("advmod", "amod", "obl", "discourse", "cc", "mark", "dep", "compound"):
                    c.adverbs.add(low)
            elif low in NEGATIONS and w.rel in ("advmod", "neg", "aux", "discourse", "det") and w.head == nxt:
                c.negated = True
            elif low in ("and", "or", "but", "&") and w.id < nxt and c.coordinator is None:
                between = [parse.words[i] for i in range(w.id + 1, nxt)]
                if all(
                    b.upos in ("ADV", "PART", "AUX", "PRON", "PUNCT", "SCONJ", "ADP", "CCONJ")
                    for b in between
                ):
                    c.coordinator = low

    # ---- arguments --------------------------------------------------------------------------------------
    def _arguments(self, parse: Parse, clause: Clause, v: Word, preds: set[int]) -> None:
        obj_role = next((s.object_role for s in clause.senses if s.object_role), None)
        items: list[tuple[int, Argument]] = []
        if clause.copular and v.upos != "VERB":
            # "until you are in the green room", "until the door is open": the predicate is the phrase itself
            prep = self._preposition(parse, v)
            role = PREPOSITION_ROLES.get(prep, "Destination" if prep else "Attribute")
            np_args = self._noun_phrases(parse, v, preds, items, role)
            items.append((v.id, Argument(role, np_args[0], np_args[1], prep)))
            for k in parse.children(v.id, "nsubj"):
                if k.lem not in AGENTS:
                    clause.subject = self.noun_phrase(parse, k, preds, [])
        for k in parse.children(v.id):
            if k.id in preds:
                continue
            # "go between the two doors": where the agent is (rbp_nlp.spatial)
            if k.deprel.startswith("spatial:"):
                comparator = k.deprel.split(":", 1)[1]
                landmark = self.noun_phrase(parse, k, preds, items)
                if items and items[-1][1].preposition == comparator == "isbetween":
                    items[-1][1].phrases[0].relations[0][1].append(landmark)
                    continue
                place = NounPhrase(
                    AGENT_HEAD, [], [k.id], landmark.text, relations=[(comparator, [landmark])]
                )
                items.append((k.id, Argument("Destination", [place], "and", comparator)))
                continue
            if k.rel in ("obj", "iobj") and k.lem in AGENTS:
                # "move the robot to the red room": the agent itself; its PPs are the verb's
                self._noun_phrases(parse, k, preds, items, "Theme")
                continue
            if (
                k.rel in ("obj", "iobj")
                or (k.rel in ("xcomp", "advmod") and self.lexicon.is_colour(k.lem))
                or (k.rel == "nsubj" and k.lem not in AGENTS and k.deprel == "nsubj:pass")
            ):
                role = obj_role or "Theme"
                phrases, conn = self._noun_phrases(parse, k, preds, items, role)
                items.append((k.id, Argument(role, phrases, conn)))
            elif k.rel == "nsubj" and k.lem not in AGENTS:
                clause.subject = self.noun_phrase(parse, k, preds, [])
            elif k.rel == "conj" and k.upos in ("NOUN", "PROPN", "ADJ") and items:
                # "through either the yellow or the green room": the second conjunct hung off the verb
                prev = max(items, key=lambda t: t[0])[1]
                if self._sequenced(parse, k):
                    # "enter the blue room and then the green room": the verb is understood again
                    phrases, conn = self._noun_phrases(parse, k, preds, items, prev.role)
                    items.append((k.id, Argument(prev.role, phrases, conn, prev.preposition)))
                    continue
                prev.phrases.extend(self._noun_phrases(parse, k, preds, items, prev.role)[0])
                if any(x.lem in ("or", "nor") for x in parse.children(k.id, "cc")):
                    prev.connective = "or"
            elif k.lem == "next" or (k.rel in ("advmod", "xcomp", "obl") and k.lem in ("near", "beside")):
                for t in parse.children(k.id, "obl", "nmod"):
                    phrases, conn = self._noun_phrases(parse, t, preds, items, "Next_To")
                    items.append((t.id, Argument("Next_To", phrases, conn, "next_to")))
            elif k.lem in ("there", "here") and k.rel == "advmod":
                np = self.noun_phrase(parse, k, preds, items)
                np.pronoun = k.lem == "there"
                items.append((k.id, Argument("Destination", [np], "and", "")))
            elif k.rel in ("obl", "nmod", "advmod") and k.upos in NOMINAL:
                prep = self._preposition(parse, k)
                if prep in ("after", "before") and k.lem in ("that", "this", "which"):
                    clause.adverbs.add(f"{prep}_that")
                    continue
                if k.lem in LOCATIONS and prep in ("to", "on", "in"):
                    continue  # "turn to the left": no place
                if k.low in ("least", "most", "time", "times") or k.lem in ("time",):
                    continue
                role = PREPOSITION_ROLES.get(prep, "Destination" if prep == "" and k.rel == "obj" else "")
                if prep in ("except", "but", "besides", "excluding", "except_for", "other_than"):
                    role = "Except"
                if not role:
                    role = "Destination" if prep == "" and k.upos in ("NOUN", "PROPN") else f"prep:{prep}"
                phrases, conn = self._noun_phrases(parse, k, preds, items, role)
                items.append((k.id, Argument(role, phrases, conn, prep)))
        clause.arguments = [a for _, a in sorted(items, key=lambda t: t[0])]

    @staticmethod
    def _preposition(parse: Parse, w: Word) -> str:
        cases = [k for k in parse.children(w.id, "case") if k.id < w.id]
        words = []
        for c in cases:
            words.append(c.lem)
            words.extend(f.lem for f in parse.children(c.id, "fixed"))
        prep = "_".join(words)
        if len(cases) > 1 and prep not in PREPOSITION_ROLES:
            # stacked prepositions ("in from the red room", "over towards the blue room"): the last one,
            # next to the noun, says how the phrase relates to the motion
            last = "_".join([cases[-1].lem, *(f.lem for f in parse.children(cases[-1].id, "fixed"))])
            if last in PREPOSITION_ROLES:
                return last
        return {"in_front_of": "in_front_of", "out_of": "out_of", "next_to": "next_to"}.get(prep, prep)

    @staticmethod
    def _sequenced(parse: Parse, conjunct: Word) -> bool:
        """Whether a sequence adverb comes before a conjunct in its phrase ("and then green room", wherever
        the parser attached "then")."""
        return any(
            parse.words[i].lem in SEQUENCE_ADVERBS for i in parse.subtree(conjunct.id) if i < conjunct.id
        )

    @staticmethod
    def _preposition_before(parse: Parse, conjunct: Word) -> str:
        """The preposition right before a conjunct's words when the parser hung it elsewhere ("through the
        green and to the blue", with "to" attached to "green")."""
        first = min(i for i in parse.subtree(conjunct.id) if parse.words[i].rel not in ("cc", "punct"))
        i = first - 1
        while i > 0 and parse.words[i].upos == "DET":
            i -= 1
        w = parse.words[i] if i > 0 else None
        if (
            w is not None
            and w.upos == "ADP"
            and w.rel == "case"
            and w.head != conjunct.id
            and i > 1
            and parse.words[i - 1].upos == "CCONJ"
        ):
            return w.lem
        return ""

    def _noun_phrases(self, parse: Parse, w: Word, preds: set[int], items: list, role: str):
        """The phrases of a (possibly coordinated) noun phrase; nested prepositional phrases become their own
        arguments ("through the blue room to the green room" -> two arguments)."""
        head_prep = self._preposition(parse, w)
        conjuncts = [w]
        for c in parse.children(w.id, "conj"):
            if c.id in preds or c.upos not in NOMINAL:
                continue
            own = self._preposition(parse, c) or self._preposition_before(parse, c)
            if self._sequenced(parse, c):
                phrases, conn = self._noun_phrases(parse, c, preds, items, role)
                items.append((c.id, Argument(role, phrases, conn, own or head_prep)))
            elif own and own != head_prep:
                role = PREPOSITION_ROLES.get(own, f"prep:{own}")
                phrases, conn = self._noun_phrases(parse, c, preds, items, role)
                items.append((c.id, Argument(role, phrases, conn, own)))
            else:
                conjuncts.append(c)
        connective = "and"
        for c in conjuncts[1:]:
            cc = parse.children(c.id, "cc")
            if any(x.lem in ("or", "nor") for x in cc):
                connective = "or"
        if any(k.lem == "either" for k in parse.children(w.id)) or any(
            parse.words[i].lem == "either" for i in range(max(1, w.id - 3), w.id)
        ):
            connective = "or"
        phrases = [self.noun_phrase(parse, c, preds, items) for c in conjuncts]
        # adjective-only conjuncts borrow the head noun ("the red or the yellow room")
        heads = [p.head for p in phrases if p.head and not self.lexicon.is_colour(p.head)]
        for p in phrases:
            if (not p.head or self.lexicon.is_colour(p.head)) and heads:
                if p.head:
                    p.modifiers.append(p.head)
                p.head = heads[-1]
        # coordinated adjectives inside one phrase ("the red or yellow room")
        out = []
        for p in phrases:
            out.extend(p._variants if getattr(p, "_variants", None) else [p])
            if getattr(p, "_variant_conn", None) == "or":
                connective = "or"
        return out, connective

    def noun_phrase(self, parse: Parse, w: Word, preds: set[int], items: list) -> NounPhrase:
        if w.lem in BEFORE_ADVERBS | SEQUENCE_ADVERBS:
            # "through the purple room first", parsed with "first" as the phrase's head
            nouns = [k for k in parse.children(w.id) if k.upos in ("NOUN", "PROPN") and k.id < w.id]
            if nouns:
                self.trailing_adverbs.add(w.lem)
                return self.noun_phrase(parse, nouns[-1], preds, items)
        if w.lem in PART_NOUNS:
            whole = [k for k in parse.children(w.id, "nmod") if self._preposition(parse, k) == "of"]
            if whole:
                return self.noun_phrase(parse, whole[0], preds, items)
        ids = [w.id]
        mods: list[str] = []
        alt_mods: list[list[str]] = []
        alt_conn = "and"
        np = NounPhrase(head=w.lem, modifiers=mods, word_ids=ids, text="")
        if w.lem in PRONOUNS and w.upos in ("PRON", "DET", "ADV"):
            np.pronoun = True
        if w.upos == "ADJ" and self.lexicon.is_colour(w.lem):
            np.head, mods[:] = "", [w.lem]
        if w.lem.startswith("non") and len(w.lem) > 4:
            np.negated = True
            mods.append(w.lem[3:].lstrip("-"))
            np.head = ""
        if w.upos == "NUM" or w.lem in NUMBER_WORDS:
            np.head, mods[:] = "", [w.lem]
        for k in parse.children(w.id):
            if k.deprel.startswith("spatial:"):  # rbp_nlp.spatial: "the key to the left of the red door"
                comparator = k.deprel.split(":", 1)[1]
                landmark = self.noun_phrase(parse, k, preds, items)
                if np.relations and np.relations[-1][0] == comparator == "isbetween":
                    np.relations[-1][1].append(landmark)
                else:
                    np.relations.append((comparator, [landmark]))
                ids.append(k.id)
                continue
            if k.id in preds and k.rel not in ("acl", "acl:relcl"):
                continue
            if k.id > w.id and k.lem in BEFORE_ADVERBS | SEQUENCE_ADVERBS | {"again", "only", "too"}:
                self.trailing_adverbs.add(k.lem)  # "through landmark one first": the clause's adverb
                continue
            if (
                k.rel in ("amod", "compound", "nummod", "flat", "nmod:npmod", "obl:npmod")
                and k.lem not in NP_NEGATIONS
                and k.lem != "next"
            ):
                sub = [k.lem] + [g.lem for g in parse.children(k.id, "compound", "amod")]
                if k.lem.startswith("non") and len(k.lem) > 4:
                    np.negated = True
                    sub = [k.lem[3:].lstrip("-")]
                if any(g.lem in NEGATIONS for g in parse.children(k.id)):
                    np.negated = True
                ors = [c for c in parse.children(k.id, "conj")]
                if ors:
                    alt_mods.append(sub)
                    for c in ors:
                        alt_mods.append([c.lem])
                        if any(x.lem in ("or", "nor") for x in parse.children(c.id, "cc")):
                            alt_conn = "or"
                    ids.extend(c.id for c in ors)
                else:
                    mods.extend(sub)
                ids.append(k.id)
            elif k.lem in NP_NEGATIONS and k.rel in ("det", "advmod", "amod", "compound", "cc"):
                np.negated = True
                ids.append(k.id)
            elif k.rel == "det" and k.lem in ("that", "this") and k.id < w.id:
                np.anaphoric = True  # "continue through that room"
                ids.append(k.id)
            elif k.rel == "det" and k.lem in ("any", "every", "each", "all"):
                np.quantifier = k.lem
                ids.append(k.id)
            elif k.rel in ("nmod", "obl", "acl", "acl:relcl", "advmod") or k.lem == "next":
                self._np_modifier(parse, np, k, preds, items)
            elif k.rel in ("det", "case", "punct", "cc", "nmod:poss"):
                ids.append(k.id)
        # "the red or yellow room" parsed as two amods, the second with "or": alternatives
        colour_mods = [k for k in parse.children(w.id, "amod") if self.lexicon.is_colour(k.lem)]
        if len(colour_mods) > 1 and any(parse.children(k.id, "cc") for k in colour_mods[1:]) and not alt_mods:
            for k in colour_mods:
                if k.lem in mods:
                    mods.remove(k.lem)
                alt_mods.append([k.lem])
                if any(x.lem in ("or", "nor") for x in parse.children(k.id, "cc")):
                    alt_conn = "or"
        # location phrases right after the noun, however the parser attached them ("the ball on your left")
        self._location_after(parse, np, w)
        np.word_ids = sorted(set(ids))
        np.text = " ".join(parse.words[i].text for i in np.word_ids)
        if alt_mods:
            variants = []
            for alt in alt_mods:
                variants.append(dataclasses.replace(np, modifiers=[*mods, *alt], extra=list(np.extra)))
            np._variants = variants  # type: ignore[attr-defined]
            np._variant_conn = alt_conn  # type: ignore[attr-defined]
        return np

    def _np_modifier(self, parse: Parse, np: NounPhrase, k: Word, preds: set[int], items: list) -> None:
        if k.low in ("least", "most", "times", "time"):
            return  # "at least/most N times" is a count (see _count), not a place
        prep = self._preposition(parse, k)
        if k.lem == "front":
            whole = [t for t in parse.children(k.id, "nmod") if t.lem not in AGENTS]
            if whole:  # "push the chair in front of the blue room": a destination of the verb
                phrases, conn = self._noun_phrases(parse, whole[0], preds, items, "Destination")
                items.append((whole[0].id, Argument("Destination", phrases, conn, "in_front_of")))
            return
        if k.lem in LOCATIONS:
            return  # handled by _location_after
        if k.lem == "next" or prep in ("next_to", "beside", "near"):
            targets = parse.children(k.id, "obl", "nmod") if k.lem == "next" else [k]
            for t in targets:
                np.next_to = self.noun_phrase(parse, t, preds, items)
            return
        if k.rel in ("acl", "acl:relcl"):
            # relative clause: "the room that is not yellow", "the box that is next to the key"
            kids = parse.children(k.id)
            if any(c.lem in NEGATIONS for c in kids):
                np.negated = True
            if k.upos in ("ADJ", "NOUN") and any(c.rel == "cop" for c in kids):
                np.modifiers.append(k.lem)
            for c in kids:
                if c.lem == "next":
                    for t in parse.children(c.id, "obl", "nmod"):
                        np.next_to = self.noun_phrase(parse, t, preds, items)
            if k.lem == "next":
                for t in parse.children(k.id, "obl", "nmod"):
                    np.next_to = self.noun_phrase(parse, t, preds, items)
            for t in parse.children(k.id, "obl", "nmod"):
                # "through the room that is not yellow to the green room": the PP belongs to the verb
                prep = self._preposition(parse, t)
                if k.lem != "next" and k.id not in preds and prep in PREPOSITION_ROLES:
                    phrases, conn = self._noun_phrases(parse, t, preds, items, PREPOSITION_ROLES[prep])
                    items.append((t.id, Argument(PREPOSITION_ROLES[prep], phrases, conn, prep)))
            return
        if prep == "with":
            np.extra.extend(["with", k.lem, *[m.lem for m in parse.children(k.id, "amod", "compound")]])
            return
        if prep in ("of",) and k.lem in ("you",):
            return
        role = PREPOSITION_ROLES.get(prep, f"prep:{prep}")
        if prep in ("except", "but", "besides", "excluding"):
            role = "Except"
        if k.upos in NOMINAL and role:
            phrases, conn = self._noun_phrases(parse, k, preds, items, role)
            items.append((k.id, Argument(role, phrases, conn, prep)))

    @staticmethod
    def _location_after(parse: Parse, np: NounPhrase, w: Word) -> None:
        nxt = [parse.words[i] for i in range(w.id + 1, min(len(parse) + 1, w.id + 5))]
        text = " ".join(x.low for x in nxt)
        for phrase, loc in (
            ("on your left", "left"),
            ("to your left", "left"),
            ("on the left", "left"),
            ("on your right", "right"),
            ("to your right", "right"),
            ("on the right", "right"),
            ("in front of you", "front"),
            ("behind you", "behind"),
            ("in front", "front"),
        ):
            if text.startswith(phrase):
                taken = nxt[: len(phrase.split())]
                after = nxt[len(taken)] if len(nxt) > len(taken) else None
                if after is not None and after.low == "of":  # "on the left of the door": a relation
                    return
                np.location = loc
                np.word_ids.extend(x.id for x in taken)
                for x in taken:  # the parser may have made "left" a modifier of the noun
                    if x.lem in np.modifiers:
                        np.modifiers.remove(x.lem)
                return

    def _count(self, parse: Parse, clause: Clause) -> tuple[str, int] | None:
        words = [parse.words[i] for i in sorted(clause.word_ids)]
        n, mode = None, "at_least"
        for i, w in enumerate(words):
            if w.lem in ("twice", "thrice") or (
                w.lem == "once" and clause.subordinator != "once" and w.rel != "mark"
            ):
                n = NUMBER_WORDS[w.lem]
            elif w.lem in ("time", "times") and i > 0:
                prev = words[i - 1].lem
                if prev in NUMBER_WORDS or prev.isdecimal():  # not isdigit: int() rejects "²"
                    n = int(prev) if prev.isdecimal() else NUMBER_WORDS[prev]
                    if n > MAX_COUNT:
                        raise GroundingError(
                            f"'{words[i - 1].text} times': counts above {MAX_COUNT} are not supported",
                            [words[i - 1].id],
                        )
            if w.low == "most" or (w.low == "more" and i > 0 and words[i - 1].low == "no"):
                mode = "at_most"
            elif w.lem in ("exactly", "precisely", "only"):
                mode = "exactly"
        return (mode, n) if n else None
