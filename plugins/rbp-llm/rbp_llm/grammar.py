"""GBNF grammars (llama.cpp's constrained decoding) for the formulas the model may answer.

The formula rules follow ``rbplatform/logic/ltlf.lark`` (LTLf without LDLf's regular expressions) with the
same binding strengths, so every answer the server lets through parses; the atom rule is either any
proposition name (stage 1, open vocabulary) or exactly the domain's propositions (stage 2). A plain
vocabulary lists its propositions; an object vocabulary (BabyAI's) is spelled by its templates, so that
``at_red_ball_left`` is allowed without listing every combination.

>>> from rbplatform.vocabulary import Vocabulary
>>> print(atom_rules(Vocabulary.from_atoms(["red_room", "blue_room"])))
atom ::= "blue_room" | "red_room"
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from rbplatform.vocabulary import ObjectVocabulary, Vocabulary

#: the answer a model gives for an instruction the propositions cannot express
NONE_ANSWER = "NONE"

FORMULA_RULES = r"""
formula ::= implies (" <-> " implies)*
implies ::= disj (" -> " implies)?
disj ::= conj (" | " conj)*
conj ::= until (" & " until)*
until ::= unary ((" U " | " R ") until)?
unary ::= "!" unary | temporal " " unary | temporal "(" formula ")" | primary
temporal ::= "X" | "WX" | "F" | "G"
primary ::= atom | "true" | "false" | "(" formula ")"
"""

OPEN_ATOM = "atom ::= [a-z] [a-z0-9_]*"


def _literal(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _alternatives(words: Iterable[str]) -> str:
    return " | ".join(_literal(w) for w in sorted(set(words)))


def atom_rules(vocabulary: Vocabulary | None) -> str:
    """The ``atom`` rule (and what it uses): any name for ``None``, else the vocabulary's propositions."""
    if vocabulary is None:
        return OPEN_ATOM
    if isinstance(vocabulary, ObjectVocabulary) and vocabulary.templates:
        return _object_atom_rules(vocabulary)
    if not vocabulary.propositions:
        raise ValueError(f"the vocabulary {vocabulary.name} has no propositions to constrain answers to")
    return f"atom ::= {_alternatives(vocabulary.propositions)}"


def _object_atom_rules(vocabulary: ObjectVocabulary) -> str:
    """``atom`` as the templates over object descriptions ``[<color>_]<type>[_<loc>]``."""
    options = [_template_rule(t) for t in vocabulary.templates.values()]
    if vocabulary.propositions:
        options.append(_alternatives(vocabulary.propositions))
    lines = [f"atom ::= {' | '.join(options)}"]
    description = "type"
    if vocabulary.colors:
        description = '(color "_")? ' + description
        lines.append(f"color ::= {_alternatives(vocabulary.colors)}")
    if vocabulary.locations:
        description += ' ("_" loc)?'
        lines.append(f"loc ::= {_alternatives(vocabulary.locations)}")
    lines.append(f"type ::= {_alternatives(vocabulary.types)}")
    lines.append(f"object ::= {description}")
    return "\n".join(lines)


def _template_rule(template: str) -> str:
    """``at_{0}`` -> ``"at_" object``; ``{0}_next_to_{1}`` -> ``object "_next_to_" object``."""
    parts = []
    for piece in re.split(r"(\{\d+\})", template):
        if re.fullmatch(r"\{\d+\}", piece):
            parts.append("object")
        elif piece:
            parts.append(_literal(piece))
    return "(" + " ".join(parts) + ")"


def formula_grammar(vocabulary: Vocabulary | None, allow_none: bool = True) -> str:
    """The whole GBNF grammar of an answer: one formula (or ``NONE``) over ``vocabulary``'s atoms."""
    root = f"formula | {_literal(NONE_ANSWER)}" if allow_none else "formula"
    return f"root ::= {root}\n{FORMULA_RULES.strip()}\n{atom_rules(vocabulary)}\n"
