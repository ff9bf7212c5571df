"""The fluent-extractor interface: what a ``rbplatform.fluents`` plugin provides.

A fluent extractor turns the state of one environment into the truth values of a formula's atoms. The
environment calls ``reset`` after each reset and ``step`` after each step; the extractor may remember what it
needs of the previous state (event fluents such as ``picked_up_key`` compare the two). One instance serves one
sub-environment; a batched environment holds one per sub-environment.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

if TYPE_CHECKING:
    import numpy as np

    from rbplatform.vocabulary import Vocabulary


@runtime_checkable
class FluentExtractor(Protocol):
    """Grounds exactly ``atoms``; an atom it cannot ground raises ``UnknownAtomError`` at construction."""

    atoms: tuple[str, ...]

    def reset(self, env: Any) -> np.ndarray:
        """Bool array ``[len(atoms)]`` for the state just after reset."""
        ...

    def step(self, env: Any, action: Any) -> np.ndarray:
        """Bool array ``[len(atoms)]`` for the state just after ``action`` was taken."""
        ...


class FluentExtractorFactory(Protocol):
    """The object a ``rbplatform.fluents`` entry point names: build an extractor for some atoms.

    It may also have ``can_satisfy(atoms) -> Callable[[env], bool] | None``: a check, called on each freshly
    reset sub-environment, of whether its level can satisfy a bolt over ``atoms`` at all (None: every level
    can); training then reports satisfaction over the possible episodes (:mod:`rbplatform.presence`).
    """

    def __call__(self, atoms: Sequence[str]) -> FluentExtractor: ...

    def vocabulary(self) -> Vocabulary:
        """The domain's propositions and their English, for translators, explanations and error messages."""
        ...
