"""What the subcommands share about their output: one answer per line for streams (``rbp compile -``,
``rbp translate -``), and writing an answer to ``--out`` or standard output (:func:`write_answer`).

A line that fails with an :class:`~rbplatform.errors.RbpError` answers with its message; one that hits a
bug answers with :func:`internal_error` and the stream goes on; bytes the input's encoding cannot decode
fail their own line only (:func:`tolerate_undecodable`).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TextIO

from rbplatform.errors import RbpError


def internal_error(exc: Exception) -> str:
    """The error of a stream line that hit a bug (not an :class:`RbpError`): one line, no traceback."""
    detail = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    return f"internal error (please report it): {detail}"


def tolerate_undecodable(stream: TextIO) -> None:
    """Read bytes that are not valid in ``stream``'s encoding as lone surrogates, so that such a line fails
    on its own (an unexpected character) instead of ending the stream with a ``UnicodeDecodeError``."""
    if getattr(stream, "errors", None) == "strict" and hasattr(stream, "reconfigure"):
        stream.reconfigure(errors="surrogateescape")


def write_answer(text: str, out: Path | None) -> None:
    """``text`` to the file ``out`` (``--out``), or to standard output; a file that cannot be written is an
    :class:`RbpError` naming it."""
    if out is None:
        sys.stdout.write(text)
        return
    try:
        out.write_text(text)
    except OSError as exc:
        raise RbpError(f"cannot write {out}: {exc.strerror or exc}") from None
