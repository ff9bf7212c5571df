"""The derivation of a sentence for people: its parse tree, each node with its words and its meaning."""

from __future__ import annotations

from rbp_cfg.semantics import Clause, Conjunction, Description, Sentence

GRAMMAR_SYMBOL = {Sentence: "Sent", Conjunction: "Sent1", Clause: "Clause", Description: "Descr"}
ORDINAL = {0: "first", 1: "second"}


def derivation(sentence: Sentence) -> tuple[str, ...]:
    """One line per node, indented by depth: ``Clause -> go_to 'go to a box' ⇒ at_box``."""
    lines: list[str] = []
    _node(sentence, 0, "", lines)
    return tuple(lines)


def _node(node, depth: int, note: str, lines: list[str]) -> None:
    head = f"{GRAMMAR_SYMBOL[type(node)]} -> {node.rule}"
    lines.append(f"{'  ' * depth}{head} {node.words!r} ⇒ {node.meaning}{note}")
    if isinstance(node, Sentence):
        for i, part in enumerate(node.parts):
            step = f"  (completes {ORDINAL[node.order.index(i)]})" if len(node.parts) > 1 else ""
            _node(part, depth + 1, step, lines)
    elif isinstance(node, Conjunction):
        for clause in node.clauses:
            _node(clause, depth + 1, "", lines)
    elif isinstance(node, Clause):
        for obj in node.objects:
            _node(obj, depth + 1, "", lines)
