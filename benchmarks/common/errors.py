"""The one error a subcommand raises for a user's mistake."""


class UsageError(Exception):
    """A user's mistake (a bad flag or value, a missing file): one line, exit status 2."""
