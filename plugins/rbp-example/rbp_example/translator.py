"""``visit the red cell, then the blue cell`` -> ``F(at_red & F at_blue)``: a translator in 30 lines."""

from __future__ import annotations

import re

from rbplatform.logic import parse
from rbplatform.translate import Reading, Translation, TranslationError
from rbplatform.vocabulary import Vocabulary

VERBS = re.compile(r"^(?:(?:visit|reach|go to|get to)\s+)?(?:the\s+)?", re.IGNORECASE)


class SequenceTranslator:
    """Ordered visits separated by "then": each clause names one proposition by one of its names."""

    name = "sequence"

    def translate(self, text: str, vocabulary: Vocabulary) -> Translation:
        atoms, offset = [], 0
        for clause in re.split(r"(,?\s+then\s+)", text):
            if re.fullmatch(r",?\s+then\s+", clause):
                offset += len(clause)
                continue
            words = VERBS.sub("", clause.strip()).strip(" .")  # as written: the error points at them
            if not words:
                end = offset + len(clause.rstrip())
                raise TranslationError("expected a place to visit", text, (end, end))
            phrase = words.lower()
            found = [a for a, names in vocabulary.propositions.items() if phrase in names or phrase == a]
            if len(found) != 1:
                start = offset + clause.find(words)
                why = "names nothing in the domain" if not found else f"is ambiguous: {', '.join(found)}"
                raise TranslationError(f"{words!r} {why}", text, (start, start + len(words)))
            atoms.append(found[0])
            offset += len(clause)
        formula = atoms[-1]
        for atom in reversed(atoms[:-1]):
            formula = f"{atom} & F({formula})"
        steps = (f"clauses: {atoms}", f"sequence: F({formula})")
        return Translation(text, (Reading(parse(f"F({formula})"), 1.0, steps),), self.name)
