"""Error types whose message is meant for the user (the CLI prints it as one line)."""


class RvdError(Exception):
    """Base class; ``exit_code`` is what the ``rvd`` command returns."""

    exit_code = 1


class InputError(RvdError, ValueError):
    """Bad input: a file, key, type, value or argument. Exit code 2."""

    exit_code = 2


class SolveError(RvdError):
    """A well-formed problem that could not be solved (infeasible, solver failure). Exit 3."""

    exit_code = 3
