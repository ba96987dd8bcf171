"""The errors a subcommand raises for what is not a bug of ours: one line each."""


class UsageError(Exception):
    """A user's mistake (a bad flag or value, a missing file): one line, exit status 2."""


class OutputError(Exception):
    """A file could not be written (a full disk, a read-only folder): one line, exit status 1.

    The message names the file; what was kept and how to go on follow it on the same line.
    """
