"""Errors meant for the user, not for a traceback: :class:`RbpError` and the ones several modules raise."""


class RbpError(Exception):
    """An error the user can act on; the CLI prints its message and exits with status 2."""


class BoltError(RbpError):
    """A bolt that cannot be built or stepped as asked."""
