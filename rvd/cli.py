"""The ``rvd`` command: ``rvd``, ``python -m rvd`` and ``python -m rvd.cli`` alike.

The sub-commands live in :mod:`rvd.commands`, one module each, and register themselves there
(see :func:`rvd.commands.command`); this module builds the parser and runs one inside the
error boundary that every command shares. Each ``run`` returns the process exit code; the
boundary maps what it raises to one line on stderr, never a traceback:

======  ====================================================================================
exit    meaning
======  ====================================================================================
0       success (also: stdout closed early by a pipe reader such as ``head``)
2       bad input: :class:`rvd.errors.InputError`, a file that is not UTF-8 text, an
        argparse error (with the usage)
3       well formed but not solved or not verified: :class:`rvd.errors.SolveError`
4       internal error: any other exception (``MemoryError`` too); the line names the
        exception and the report file written with the traceback, the command line and the
        versions (under ``$XDG_STATE_HOME/rvd/``, ``~/.local/state/rvd/`` or the temp dir)
130     interrupted: SIGINT or SIGTERM, honoured within a second in every phase
        (:func:`rvd.outputs.interrupt_guard`)
======  ====================================================================================

Every message is passed through :func:`rvd.outputs.printable` first (control characters in
file names, problem names or keys are escaped, not sent to the terminal).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys

from rvd import __version__, outputs
from rvd.errors import RvdError

EXIT_OK, EXIT_INPUT, EXIT_SOLVE, EXIT_INTERNAL = 0, 2, 3, 4
EXIT_INTERRUPTED = outputs.EXIT_INTERRUPTED


def build_parser() -> argparse.ArgumentParser:
    from rvd.commands import load_all

    commands = load_all()
    parser = argparse.ArgumentParser(
        prog="rvd",
        description="rvd: rendezvous, proximity operations and docking guidance "
        "(Henderson 1992 equations as CasADi Functions; fuel-optimal approach planning). "
        "Exit codes: 0 success, 2 bad input, 3 not solved or not verified, 4 internal error "
        "(a report file is written), 130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=f"rvd {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (help_text, add_arguments, run) in commands.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        add_arguments(p)
        p.set_defaults(run=run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one ``rvd`` command; return its exit code (see the module docstring)."""
    try:
        with outputs.interrupt_guard():
            return _run(argv)
    except KeyboardInterrupt:  # a signal while the guard installs or restores its handlers,
        return _interrupted()  # outside the boundary of _run: still exit 130, no traceback


def _run(argv: list[str] | None) -> int:
    args = None
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if getattr(args, "run", None) is None:
            parser.print_help()
            return EXIT_INPUT
        outputs.set_command(args.command)
        code = int(args.run(args))
        outputs.check_interrupt()  # an interrupt a library swallowed: still an interrupt
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except SystemExit:  # argparse: usage errors (2), --help and --version (0)
        if outputs.interrupted is not None:
            return _interrupted()
        raise
    except BaseException as exc:  # noqa: BLE001 - the one boundary: nothing escapes it
        return _failure(exc, args, argv)


def _label(args) -> str:
    command = getattr(args, "command", None)
    return f"rvd {command}" if command else "rvd"


def _say(line: str) -> None:
    with contextlib.suppress(OSError, ValueError):
        print(line, file=sys.stderr, flush=True)


def _interrupted() -> int:
    outputs.announce_interrupt()
    return EXIT_INTERRUPTED


def _failure(exc: BaseException, args, argv) -> int:
    label = _label(args)
    if outputs.interrupted is not None or isinstance(exc, KeyboardInterrupt):
        # a solver may turn the interrupt into its own error ("User_Requested_Stop")
        return _interrupted()
    if isinstance(exc, RvdError):
        _say(f"{label}: error: {outputs.printable(exc, newlines=True)}")
        return exc.exit_code
    if isinstance(exc, BrokenPipeError):  # stdout piped into e.g. `head`: not an error
        _silence_stdout()
        return EXIT_OK
    if isinstance(exc, UnicodeDecodeError):
        _say(f"{label}: error: {outputs.printable(_decode_message(exc, args))}")
        return EXIT_INPUT
    return _internal_error(exc, label, argv)


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush cannot fail again."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        fd = sys.stdout.fileno()
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, fd)
        os.close(devnull)


def _input_files(args) -> list[str]:
    """The input files named on the command line (positional FILE, --warm-start, --field)."""
    names = []
    for attr in ("file", "warm_start", "field"):
        value = getattr(args, attr, None)
        if isinstance(value, str) and value != "-" and os.path.isfile(value):
            names.append(value)
    return names


def _decode_message(exc: UnicodeDecodeError, args) -> str:
    what = f"not UTF-8 text ({exc.reason} at byte {exc.start})"
    files = _input_files(args)
    if len(files) == 1:
        return f"{files[0]}: {what}"
    if files:
        return f"one of the input files ({', '.join(files)}) is {what}"
    return f"an input is {what}"


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    lines = text.splitlines()
    line = lines[0] if lines else ""
    if len(lines) > 1 or len(line) > 300:
        line = line[:300] + " ..."
    return line


def _internal_error(exc: BaseException, label: str, argv) -> int:
    kind = type(exc).__name__
    message = _first_line(exc)
    what = f"{kind}: {message}" if message else kind
    try:
        where = f"report written to {write_report(exc, argv)}"
    except Exception as report_exc:  # noqa: BLE001 - the line is printed either way
        where = f"no report written ({type(report_exc).__name__}: {report_exc})"
    _say(f"{label}: internal error: {outputs.printable(what)}; {outputs.printable(where)}")
    return EXIT_INTERNAL


def report_folders() -> list[str]:
    """Where internal-error reports go, in order of preference (XDG base directories)."""
    state = os.environ.get("XDG_STATE_HOME", "")
    if not os.path.isabs(state):  # unset, empty or relative: ignored, as the spec says
        state = os.path.join(os.path.expanduser("~"), ".local", "state")
    import tempfile

    return [os.path.join(state, "rvd"), os.path.join(tempfile.gettempdir(), "rvd")]


def write_report(exc: BaseException, argv=None) -> str:
    """Write the traceback, command line and versions of an internal error; return the path."""
    import datetime
    import platform
    import traceback
    from importlib.metadata import PackageNotFoundError, version

    def version_of(name: str) -> str:
        try:
            return version(name)
        except PackageNotFoundError:
            return "not installed"

    now = datetime.datetime.now(datetime.UTC)
    command = [sys.argv[0], *argv] if argv is not None else list(sys.argv)
    text = "\n".join([
        "rvd internal error report",
        f"time (UTC): {now.isoformat(timespec='seconds')}",
        f"command line: {command!r}",
        f"working folder: {os.getcwd()!r}",
        f"rvd {__version__}; python {sys.version.split()[0]} ({sys.executable}); "
        f"casadi {version_of('casadi')}; numpy {version_of('numpy')}; "
        f"matplotlib {version_of('matplotlib')}",
        f"platform: {platform.platform()}",
        "",
        "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)),
    ])
    stem = f"crash-{now.strftime('%Y%m%dT%H%M%SZ')}-{os.getpid()}"
    error: OSError | None = None
    for folder in report_folders():
        try:
            os.makedirs(folder, mode=0o700, exist_ok=True)
        except OSError as err:
            error = err
            continue
        for n in range(1, 100):
            path = os.path.join(folder, f"{stem}.txt" if n == 1 else f"{stem}-{n}.txt")
            try:
                fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            except FileExistsError:
                continue
            except OSError as err:
                error = err
                break
            with os.fdopen(fd, "w", encoding="utf-8", errors="backslashreplace") as fh:
                fh.write(text)
            return path
    raise error if error is not None else OSError("no folder for the report")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
