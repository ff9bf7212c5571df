"""The translator interface: English sentence -> LTLf formula over a domain's propositions.

A translator plugin (entry-point group ``rbplatform.translators``) is a callable that takes keyword options
and returns an object with ``name`` and ``translate(text, vocabulary) -> Translation``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from rbplatform.errors import RbpError

if TYPE_CHECKING:
    from rbplatform.logic import Formula
    from rbplatform.vocabulary import Vocabulary


MAX_MERGE_ATOMS = 12  # above this, readings are kept apart rather than compared (too costly to decide)


def same_meaning(a: Formula | str, b: Formula | str) -> bool:
    """Whether two readings' formulas accept the same non-empty finite traces, so that they merge into one
    reading; False (keep both) over :data:`MAX_MERGE_ATOMS` atoms or past the compiler's bounds."""
    from rbplatform.logic import equivalent, parse

    a, b = (parse(f) if isinstance(f, str) else f for f in (a, b))
    if a is b:
        return True
    if len(a.atoms | b.atoms) > MAX_MERGE_ATOMS:
        return False
    try:
        return equivalent(a, b)
    except RbpError:  # e.g. over the compiler's state budget
        return False


class TranslationError(RbpError):
    """A sentence the translator could not handle, pointing at the word or span that failed."""

    def __init__(self, reason: str, text: str, span: tuple[int, int] | None = None):
        self.reason = reason
        self.text = text
        self.span = span
        super().__init__(self._render())

    @property
    def word(self) -> str | None:
        return self.text[self.span[0] : self.span[1]] if self.span else None

    def _render(self) -> str:
        if self.span is None:
            return f"{self.reason}\n  {self.text}"
        start, end = self.span
        caret = " " * start + "^" * max(1, end - start)
        where = f"{self.word!r}" if self.word else "at the end"
        return f"{self.reason} (column {start + 1}, {where})\n  {self.text}\n  {caret}"


@dataclass(frozen=True)
class Reading:
    """One meaning of a sentence: its formula, a score (higher is likelier) and how it was derived."""

    formula: Formula
    score: float = 1.0
    derivation: tuple[str, ...] = ()


@dataclass(frozen=True)
class Translation:
    """The result of translating one sentence; ``readings`` are best first, merged up to DFA equivalence."""

    text: str
    readings: tuple[Reading, ...]
    translator: str
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.readings:
            raise ValueError("a Translation needs at least one reading")

    @property
    def formula(self) -> Formula:
        return self.readings[0].formula

    @property
    def atoms(self) -> list[str]:
        return sorted(self.formula.atoms)

    @property
    def derivation(self) -> tuple[str, ...]:
        return self.readings[0].derivation

    @property
    def ambiguous(self) -> bool:
        return len(self.readings) > 1

    def as_dict(self) -> dict[str, Any]:
        """The JSON form of ``rbp translate --format json``."""
        return {
            "text": self.text,
            "formula": str(self.formula),
            "atoms": self.atoms,
            "readings": [{"formula": str(r.formula), "score": r.score} for r in self.readings],
            "translator": self.translator,
            "derivation": list(self.derivation),
            **self.extra,
        }


@runtime_checkable
class Translator(Protocol):
    """What a translator plugin's factory returns.

    A translator may also offer ``revise(text, vocabulary, history) -> Translation`` (optional, not part of
    the protocol's checks): ``rbp translate --interactive`` calls it with the sentence ``text`` and
    ``history``, the earlier translations of the dialogue each with the correction the person gave to it
    (a sequence of ``(Translation, str)``, oldest first, the latest correction last), so that it can take
    the whole exchange into account (an LLM re-prompted with it). Without ``revise`` the latest correction
    is translated as a rephrased sentence.
    """

    name: str

    def translate(self, text: str, vocabulary: Vocabulary) -> Translation: ...
