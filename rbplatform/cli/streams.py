"""What the streaming subcommands (``rbp compile -``, ``rbp translate -``) share: one answer per line, always.

A line that fails with an :class:`~rbplatform.errors.RbpError` answers with its message; one that hits a
bug answers with :func:`internal_error` and the stream goes on; bytes the input's encoding cannot decode
fail their own line only (:func:`tolerate_undecodable`).
"""

from __future__ import annotations

from typing import TextIO


def internal_error(exc: Exception) -> str:
    """The error of a stream line that hit a bug (not an :class:`RbpError`): one line, no traceback."""
    detail = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    return f"internal error (please report it): {detail}"


def tolerate_undecodable(stream: TextIO) -> None:
    """Read bytes that are not valid in ``stream``'s encoding as lone surrogates, so that such a line fails
    on its own (an unexpected character) instead of ending the stream with a ``UnicodeDecodeError``."""
    if getattr(stream, "errors", None) == "strict" and hasattr(stream, "reconfigure"):
        stream.reconfigure(errors="surrogateescape")
