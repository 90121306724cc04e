"""The ``rvd`` command: ``rvd``, ``python -m rvd`` and ``python -m rvd.cli`` alike.

The sub-commands live in :mod:`rvd.commands`, one module each, and register themselves there
(see :func:`rvd.commands.command`); this module only builds the parser and runs one. Each
``run`` returns the process exit code. Errors in user input are raised as
:class:`rvd.errors.InputError` (exit 2) or :class:`rvd.errors.SolveError` (exit 3) and printed
as one line, never as a traceback.
"""

from __future__ import annotations

import argparse
import sys

from rvd import __version__
from rvd.commands import load_all
from rvd.errors import RvdError


def build_parser() -> argparse.ArgumentParser:
    commands = load_all()
    parser = argparse.ArgumentParser(
        prog="rvd",
        description="rvd: rendezvous, proximity operations and docking guidance "
        "(Henderson 1992 equations as CasADi Functions; fuel-optimal approach planning).",
    )
    parser.add_argument("--version", action="version", version=f"rvd {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (help_text, add_arguments, run) in commands.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        add_arguments(p)
        p.set_defaults(run=run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "run", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.run(args))
    except RvdError as exc:
        print(f"rvd {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:  # output piped into e.g. `head`: not an error of ours
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"rvd {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
