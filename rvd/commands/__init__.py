"""Sub-commands of the ``rvd`` command: the registry.

Each module of this package defines one sub-command and registers it with :func:`command`;
:func:`load_all` imports every module found here, so a new command is a new file
``rvd/commands/<name>.py`` and nothing else. ``COMMANDS`` maps a name to
``(help_text, add_arguments, run)``; ``run(args)`` returns the process exit code.

Every command runs inside the one error boundary of :func:`rvd.cli.main`, with nothing to do
to get it: errors in user input are raised as :class:`rvd.errors.InputError` (exit 2), a
problem that cannot be solved or verified as :class:`rvd.errors.SolveError` (exit 3), and
printed as one line; any other exception is an internal error (exit 4, one line and a report
file); SIGINT/SIGTERM end the command with exit 130 within a second. What a command uses from
:mod:`rvd.outputs`: :class:`~rvd.outputs.OutputSet` for the files it writes (all or none,
checked before the work), :func:`~rvd.outputs.check_interrupt` in long loops,
:func:`~rvd.outputs.printable` for user text it prints itself.

This package never imports :mod:`rvd.cli`, so ``python -m rvd.cli`` (which runs ``rvd/cli.py``
as ``__main__``, a second copy of that module) sees the same registry as ``import rvd.cli``.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
from collections.abc import Callable

CommandRunner = Callable[[argparse.Namespace], int]
ArgumentAdder = Callable[[argparse.ArgumentParser], None]

#: name -> (help text, function adding the sub-command's arguments, run(args) -> exit code)
COMMANDS: dict[str, tuple[str, ArgumentAdder, CommandRunner]] = {}


def command(name: str, help_text: str, add_arguments: ArgumentAdder):
    """Decorator registering ``run(args) -> int`` as sub-command ``name``."""

    def register(run: CommandRunner) -> CommandRunner:
        previous = COMMANDS.get(name)
        if previous is not None and previous[2].__module__ != run.__module__:
            raise RuntimeError(f"rvd sub-command {name!r} is defined twice: in "
                               f"{previous[2].__module__} and in {run.__module__}")
        COMMANDS[name] = (help_text, add_arguments, run)
        return run

    return register


def load_all() -> dict[str, tuple[str, ArgumentAdder, CommandRunner]]:
    """Import every module of this package (each registers its sub-command); return COMMANDS.

    Modules whose name starts with ``_`` are helpers and are not imported here.
    """
    for info in pkgutil.iter_modules(__path__):
        if not info.name.startswith("_"):
            importlib.import_module(f"{__name__}.{info.name}")
    return COMMANDS
