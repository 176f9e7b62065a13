"""The error every ``pyrobocop`` command raises for a command line it cannot run."""


class UsageError(Exception):
    """A command line that cannot be run; the message goes to stderr and the exit code is 2."""
