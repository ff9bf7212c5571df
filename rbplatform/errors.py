"""The one base class of errors meant for the user, not for a traceback."""


class RbpError(Exception):
    """An error the user can act on; the CLI prints its message and exits with status 2."""
