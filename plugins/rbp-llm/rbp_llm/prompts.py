"""The two stages' chat messages (LIMP's decomposition, in this project's words and syntax).

Stage 1 turns the instruction into a formula over propositions the model names itself, shown how by the
retrieved examples; stage 2 rewrites that formula with the domain's propositions, described in English.
Corrections from a person and repairs of invalid answers continue the same conversation.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import TYPE_CHECKING

from rbplatform.vocabulary import ObjectVocabulary, Vocabulary

from .client import Message
from .grammar import NONE_ANSWER

if TYPE_CHECKING:
    from .examples import Example

OPERATORS = (
    "Operators: ! (not), & (and), | (or), -> (implies), X (in the next step), F (eventually), "
    "G (always), U (until: the left side holds until the right side does)."
)

STAGE1_SYSTEM = (
    "You translate a robot's instruction into a formula of linear temporal logic over finite traces. "
    f"{OPERATORS} Propositions are lowercase words joined by underscores that name a fact which becomes "
    f"true, such as at_red_ball or red_room. Answer with the formula alone, or {NONE_ANSWER} when the "
    "instruction asks for nothing a formula can state."
)

STAGE2_SYSTEM = (
    "You rewrite a temporal-logic formula so that it uses exactly the propositions of one domain. Keep the "
    "formula's structure; replace each proposition by the domain's proposition that means the same thing "
    f"in the instruction. {OPERATORS} Answer with the formula alone, or {NONE_ANSWER} when the domain has no "
    "proposition for something the instruction needs.\n\nThe domain's propositions:\n"
)


LIFTED_SYSTEM = (
    "You translate a robot's instruction into a formula of linear temporal logic over finite traces. "
    f"{OPERATORS} In the instruction, capital letters A, B, C, ... stand for the things it names; in the "
    "formula, write them as lowercase letters inside these propositions:\n"
)


def lifted(text: str, examples: Sequence[Example], vocabulary: Vocabulary) -> list[Message]:
    """The stage-1 conversation for a lifted sentence: the placeholders' propositions, lifted examples."""
    system = LIFTED_SYSTEM + describe_vocabulary(vocabulary)
    system += f"\nAnswer with the formula alone, or {NONE_ANSWER} when the instruction asks for nothing a "
    system += "formula can state."
    return [{"role": "system", "content": system}, *stage1(text, examples)[1:]]


def instruction(text: str) -> str:
    return f"Instruction: {text}"


def stage1(text: str, examples: Sequence[Example]) -> list[Message]:
    """System prompt, then the examples as earlier turns (the most similar last), then the instruction."""
    messages: list[Message] = [{"role": "system", "content": STAGE1_SYSTEM}]
    for example in reversed(examples):
        messages.append({"role": "user", "content": instruction(example.nl)})
        messages.append({"role": "assistant", "content": example.ltl})
    messages.append({"role": "user", "content": instruction(text)})
    return messages


def stage2(text: str, formula: str, vocabulary: Vocabulary) -> list[Message]:
    return [
        {"role": "system", "content": STAGE2_SYSTEM + describe_vocabulary(vocabulary)},
        {"role": "user", "content": f"{instruction(text)}\nFormula: {formula}"},
    ]


def correction(previous: str, said: str) -> list[Message]:
    """The turns that tell the model a person rejected its answer ``previous`` and why."""
    return [
        {"role": "assistant", "content": previous},
        {"role": "user", "content": f"That is not what I meant: {said}\nAnswer with the corrected formula."},
    ]


def repair(previous: str, error: str) -> list[Message]:
    """The turns that quote the parser's or the grounder's complaint about the answer ``previous``."""
    return [
        {"role": "assistant", "content": previous},
        {
            "role": "user",
            "content": f"That is not a valid formula: {error}\nAnswer with a corrected formula.",
        },
    ]


def describe_vocabulary(vocabulary: Vocabulary, limit: int = 200) -> str:
    """One line per proposition (``red_room: be in the red room``) or, for an object domain, per
    predicate template with the words its objects are made of."""
    if isinstance(vocabulary, ObjectVocabulary) and vocabulary.templates:
        return _describe_objects(vocabulary)
    atoms = sorted(vocabulary.propositions)
    lines = [f"- {a}: {_meaning(vocabulary, a)}" for a in atoms[:limit]]
    if len(atoms) > limit:
        lines.append(f"- … and {len(atoms) - limit} more of the same kind")
    return "\n".join(lines)


def _meaning(vocabulary: Vocabulary, atom: str) -> str:
    said = vocabulary.describe(atom)
    names = vocabulary.propositions.get(atom, ())
    if said.startswith("make ") and names:  # no predicate known: its English names say more
        return " or ".join(f"“{n}”" for n in names)
    return said


def _describe_objects(vocabulary: ObjectVocabulary) -> str:
    lines = []
    for predicate, template in vocabulary.templates.items():
        atom = re.sub(r"\{(\d+)\}", lambda m: "<object" + ("" if m.group(1) == "0" else "2") + ">", template)
        english = vocabulary.predicate_english.get(predicate, predicate.replace("_", " "))
        english = english.replace("{0}", "<object>").replace("{1}", "<object2>")
        lines.append(f"- {atom}: {english}")
    if not vocabulary.colors and not vocabulary.locations:
        lines.append(f"<object> is one of: {', '.join(vocabulary.types)}")
        return "\n".join(lines)
    parts = ["<object> is [color_]type[_location]"]
    if vocabulary.colors:
        parts.append(f"colors: {', '.join(vocabulary.colors)}")
    parts.append(f"types: {', '.join(vocabulary.types)}")
    if vocabulary.locations:
        parts.append(f"locations: {', '.join(vocabulary.locations)}")
    lines.append("; ".join(parts))
    lines += [f"- {a}: {_meaning(vocabulary, a)}" for a in sorted(vocabulary.propositions)]
    return "\n".join(lines)
