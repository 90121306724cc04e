"""What ``rvd`` commands write and print: output files as one atomic set, text made safe for
a terminal, and the interrupt (SIGINT, SIGTERM) that may cancel both.

Outputs (:class:`OutputSet`): every requested file is written, or none is and the files that
were there stay untouched. Checked up front, before any work: an output that names an input
or another output (compared by resolved real path, hard links too), a folder, a device, a
missing or unwritable destination folder, a figure extension matplotlib cannot write as
asked (:data:`FIGURE_FORMATS`). Each output is then produced in a temporary file in its
destination folder (created up front: that is the writability check that holds for root,
ACLs and read-only mounts alike) and only once all of them exist are they renamed into place
(:func:`os.replace`). A failure at any step removes every temporary.

- A symlink at an output path is written *through*: the link's target (resolved with
  :func:`os.path.realpath`) is replaced, the link stays.
- Mode: a new file gets ``0o666 & ~umask`` (what ``open()`` would give, not mkstemp's
  0600); a file that is replaced keeps its permission bits.
- ``-`` for an output that allows it (``--json``) means stdout, printed after the files are
  in place.

Interrupts (:func:`interrupt_guard`, installed by :func:`rvd.cli.main` around every
command): SIGINT and SIGTERM raise :class:`KeyboardInterrupt` in the main thread and set
:data:`interrupted`; long loops call :func:`check_interrupt`. Because the main thread may be
inside a long C call (IPOPT, CasADi's Function construction) where Python handlers do not run,
or a library may swallow the exception, a watchdog thread woken from C by the signal itself
(:func:`signal.set_wakeup_fd`) gives the process :data:`GRACE_S` seconds to unwind; then it
removes every temporary output file registered so far, prints ``rvd <cmd>: interrupted`` and
ends the process with exit code 130 (:func:`os._exit`).
"""

from __future__ import annotations

import contextlib
import os
import signal
import stat
import sys
import tempfile
import threading
import unicodedata
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from rvd.errors import InputError

#: figure extension (lower case) -> matplotlib format
FIGURE_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}

#: an output path meaning standard output (only where an output allows it)
STDOUT = "-"

#: seconds the process has after SIGINT/SIGTERM before the watchdog ends it (exit 130)
GRACE_S = 0.8

EXIT_INTERRUPTED = 130


# --------------------------------------------------------------------------------------------
# Text for a terminal
# --------------------------------------------------------------------------------------------

#: format characters that reorder or hide text on a terminal (bidirectional overrides,
#: zero-width characters): escaped like control characters
_INVISIBLE = frozenset("\u200b\u200c\u200d\u200e\u200f\u202a\u202b\u202c\u202d\u202e"
                       "\u2060\u2066\u2067\u2068\u2069\ufeff")


def printable(text: object, *, newlines: bool = False) -> str:
    r"""``text`` with every control character escaped, ready to print on a terminal.

    C0/C1 control characters and DEL become ``\xNN`` (``\t`` too); line and paragraph
    separators, bidirectional overrides, zero-width characters and lone surrogates (from a
    file name that is not valid UTF-8) become ``\uNNNN``. ``newlines=True`` keeps ``\n`` (a
    message that is meant to span lines). Everything else, backslashes and non-ASCII letters
    included, is kept, so that the function is idempotent.
    """
    text = str(text)
    out = []
    for ch in text:
        if ch == "\n" and newlines:
            out.append(ch)
            continue
        cat = unicodedata.category(ch)
        if cat in ("Cc", "Cs", "Zl", "Zp") or ch in _INVISIBLE:
            code = ord(ch)
            out.append(f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}")
        else:
            out.append(ch)
    return "".join(out)


# --------------------------------------------------------------------------------------------
# Temporaries and interrupts (module state: one process runs one command)
# --------------------------------------------------------------------------------------------

#: the signal number once SIGINT or SIGTERM arrived inside :func:`interrupt_guard`, else None
interrupted: int | None = None

_LOCK = threading.Lock()  # temporaries: creation, renaming and removal vs the watchdog
_SAY_LOCK = threading.Lock()
_TEMPORARIES: set[str] = set()
_state = {"command": "rvd", "announced": False, "critical": 0, "deferred": False}


def check_interrupt() -> None:
    """Raise :class:`KeyboardInterrupt` if SIGINT/SIGTERM arrived (for long loops, and after
    a C call that may have swallowed the interrupt)."""
    if interrupted is not None:
        raise KeyboardInterrupt


def set_command(name: str) -> None:
    """The command named in the interrupt message (``rvd <name>: interrupted``)."""
    _state["command"] = f"rvd {name}"


def announce_interrupt() -> None:
    """Print ``rvd <cmd>: interrupted`` on stderr, once per process run."""
    with _SAY_LOCK:
        if _state["announced"]:
            return
        _state["announced"] = True
    with contextlib.suppress(OSError, ValueError):
        print(f"{_state['command']}: interrupted", file=sys.stderr, flush=True)


@contextlib.contextmanager
def _critical() -> Iterator[None]:
    """Renames and clean-up run to the end: a signal arriving inside is raised after it."""
    _state["critical"] += 1
    try:
        with _LOCK:
            yield
    finally:
        _state["critical"] -= 1
        if not _state["critical"] and _state["deferred"]:
            _state["deferred"] = False
            raise KeyboardInterrupt


def _on_signal(signum, frame) -> None:
    global interrupted
    first = interrupted is None
    interrupted = signum
    if first:  # later signals: the watchdog is already counting down
        if _state["critical"]:
            _state["deferred"] = True
        else:
            raise KeyboardInterrupt


def _remove_temporaries() -> None:
    for tmp in list(_TEMPORARIES):
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        _TEMPORARIES.discard(tmp)


def _watchdog(read_fd: int, finished: threading.Event) -> None:
    """Wait for SIGINT/SIGTERM (a byte on the wake-up pipe, written by the C-level signal
    handler whatever the main thread is doing); then give the main thread GRACE_S to finish,
    else remove the temporaries and end the process with exit code 130."""
    try:
        while True:
            try:
                data = os.read(read_fd, 64)
            except InterruptedError:
                continue
            except OSError:
                return
            if not data or finished.is_set():
                return
            if signal.SIGINT in data or signal.SIGTERM in data:
                break
        if finished.wait(GRACE_S):
            return
        _LOCK.acquire(timeout=0.3)  # let a rename in progress finish; never released
        _remove_temporaries()
        with _SAY_LOCK:
            say = not _state["announced"]
            _state["announced"] = True
        if say:
            with contextlib.suppress(OSError):
                os.write(2, f"{printable(_state['command'])}: interrupted\n".encode())
        os._exit(EXIT_INTERRUPTED)
    except BaseException:  # noqa: BLE001 - never a traceback from the watchdog
        if not finished.is_set():
            os._exit(EXIT_INTERRUPTED)
    finally:
        with contextlib.suppress(OSError):
            os.close(read_fd)


@contextlib.contextmanager
def interrupt_guard() -> Iterator[None]:
    """SIGINT and SIGTERM handlers and the watchdog for one command run (:func:`rvd.cli.main`).

    Outside the main thread (where Python cannot install handlers) nothing is installed; a
    signal that the parent process set to be ignored (``nohup``, a background job of a
    non-interactive shell: SIGINT) stays ignored, as Python itself does at start-up. The
    previous handlers and wake-up fd are restored on exit.
    """
    global interrupted
    interrupted = None
    _state.update(command="rvd", announced=False, critical=0, deferred=False)
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)
    finished = threading.Event()
    previous = {}
    old_wakeup = -1
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(sig) is not signal.SIG_IGN:  # the parent's "ignore" stands
                previous[sig] = signal.signal(sig, _on_signal)
        old_wakeup = signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
        threading.Thread(target=_watchdog, args=(read_fd, finished), name="rvd-interrupt",
                         daemon=True).start()
        read_fd = -1  # the watchdog closes it
        yield
    finally:
        with contextlib.suppress(ValueError, OSError):
            signal.set_wakeup_fd(old_wakeup)
        for sig, handler in previous.items():
            with contextlib.suppress(ValueError, OSError, TypeError):
                signal.signal(sig, handler)
        finished.set()
        for fd in (write_fd, read_fd):  # closing the write end wakes the watchdog (EOF)
            if fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------


def critical():
    """A block whose renames and clean-up run to the end: a SIGINT/SIGTERM arriving inside is
    raised after it (for writers of output sets other than :class:`OutputSet`)."""
    return _critical()


def umask() -> int:
    """The process's umask, read without changing it where /proc allows."""
    return _umask()


def _umask() -> int:
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # no /proc: read it the only portable way (and put it back)
    os.umask(mask)
    return mask


def _new_mode(target: Path) -> int:
    """The permission bits of the file that will be at ``target``."""
    try:
        st = os.stat(target)
    except OSError:
        return 0o666 & ~_umask()
    return stat.S_IMODE(st.st_mode)


def _make_temporary(folder: Path, name: str, owner: set[str]) -> str:
    """An empty temporary file in ``folder``, registered for the watchdog's clean-up and in
    ``owner`` (the caller's set: an interrupt right after creation cannot leak it)."""
    with _critical():
        fd, tmp = tempfile.mkstemp(prefix=f".{name[:80]}.", suffix=".rvd-tmp", dir=folder)
        os.close(fd)
        _TEMPORARIES.add(tmp)
        owner.add(tmp)
    return tmp


def _discard(tmp: str) -> None:
    with contextlib.suppress(OSError):
        os.unlink(tmp)
    _TEMPORARIES.discard(tmp)


def _sync(tmp: str, mode: int) -> None:
    os.chmod(tmp, mode)
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def figure_format(path: str | os.PathLike, option: str = "figure") -> str:
    """The matplotlib format of a figure file, from its extension; :class:`InputError` for
    any extension but those of :data:`FIGURE_FORMATS`."""
    suffix = Path(path).suffix.lower()
    if suffix not in FIGURE_FORMATS:
        supported = ", ".join(FIGURE_FORMATS)
        got = f"extension {suffix!r}" if suffix else "no extension"
        raise InputError(f"{option} {os.fspath(path)!r}: {got}: a figure is written as "
                         f"{supported} (the extension chooses the format)")
    return FIGURE_FORMATS[suffix]


def _target(option: str, path: str) -> Path:
    """The resolved file an output path names (through symlinks), checked: not empty, not
    a folder, not a device or FIFO, in a folder that exists."""
    try:
        return _checked_target(option, path)
    except OSError as exc:  # a name too long, a folder that cannot be searched, a loop ...
        raise InputError(f"{option} {path!r}: {exc.strerror or exc}") from None


def _checked_target(option: str, path: str) -> Path:
    if path == "":
        raise InputError(f"{option}: empty file name")
    if path.endswith(("/", os.sep)):
        raise InputError(f"{option} {path!r} names a folder, not a file")
    target = Path(os.path.realpath(path))
    if target.is_symlink():  # realpath stops at a loop
        raise InputError(f"{option} {path!r} is a symlink that does not resolve (a loop)")
    if target.is_dir():
        raise InputError(f"{option} {path!r} is a folder, not a file")
    if target.exists() and not target.is_file():
        raise InputError(f"{option} {path!r} is not a regular file (a device, FIFO or "
                         "socket): refusing to replace it")
    folder = target.parent
    if not folder.exists():
        raise InputError(f"{option} {path!r}: folder {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise InputError(f"{option} {path!r}: {str(folder)!r} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{option} {path!r}: folder {str(folder)!r} is not writable")
    return target


def _same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)  # hard links
    except OSError:
        return False


def atomic_write(path: str | os.PathLike, write: Callable[[str], None]) -> None:
    """Write one file through a temporary in its folder, then rename: never a half file.

    ``write(tmp)`` writes the content to the path ``tmp``. A symlink at ``path`` is written
    through to its target; the mode follows the umask (a replaced file keeps its own). If
    ``path`` is itself a temporary of an :class:`OutputSet` (a command producing its set),
    ``write`` writes it directly: the set renames it."""
    path = os.fspath(path)
    if path in _TEMPORARIES:
        write(path)
        return
    target = _target("output", path)
    mine: set[str] = set()
    try:
        try:
            tmp = _make_temporary(target.parent, target.name, mine)
        except OSError as exc:
            raise InputError(f"cannot write {path!r}: {exc.strerror}") from None
        write(tmp)
        _sync(tmp, _new_mode(target))
        with _critical():
            os.replace(tmp, target)
            _TEMPORARIES.discard(tmp)
            mine.clear()
    except BaseException:
        for tmp in mine:
            _discard(tmp)
        raise


@dataclass
class Output:
    """One requested output: ``option`` (``--json``), the ``path`` as given, the resolved
    ``target`` (None: stdout) and, once the set is open, its temporary file."""

    option: str
    path: str
    figure: bool = False
    target: Path | None = None
    format: str | None = None
    tmp: str | None = None
    text: str | None = None  # stdout content
    written: bool = False

    @property
    def stdout(self) -> bool:
        return self.target is None


@dataclass
class OutputSet:
    """The output files of one command run, written as one atomic set.

    ``OutputSet({"--json": args.json, "--plot": args.plot}, inputs={"FILE.toml": args.file},
    figures={"--plot"}, stdout={"--json"})`` checks every path (None: not requested) and
    raises :class:`InputError` naming the options; ``with outputs:`` creates the temporaries
    (and so proves the folders writable), :meth:`write_text` / :meth:`write` produce each,
    :meth:`commit` renames them all into place; leaving the ``with`` block without a commit
    (an error, an interrupt, a result not worth writing) removes every temporary.
    """

    requested: Mapping[str, str | os.PathLike | None]
    inputs: Mapping[str, str | os.PathLike | None] = field(default_factory=dict)
    figures: frozenset[str] | set[str] = frozenset()
    stdout: frozenset[str] | set[str] = frozenset()
    outputs: dict[str, Output] = field(init=False, default_factory=dict)
    committed: bool = field(init=False, default=False)
    _temporaries: set[str] = field(init=False, default_factory=set, repr=False)

    def __post_init__(self) -> None:
        for option, path in self.requested.items():
            if path is None:
                continue
            path = os.fspath(path)
            out = Output(option, path, figure=option in self.figures)
            if path == STDOUT:
                if option not in self.stdout:
                    raise InputError(f"{option} -: standard output is for "
                                     f"{' / '.join(sorted(self.stdout)) or 'no option'} "
                                     "only; give a file name")
                self.outputs[option] = out
                continue
            for label, inp in self.inputs.items():
                if inp is not None and os.fspath(inp) != STDOUT and _same_file(path, inp):
                    raise InputError(f"{option} {path!r} is the input {label} "
                                     f"{os.fspath(inp)!r}: refusing to overwrite an input")
            for other in self.outputs.values():
                if not other.stdout and _same_file(path, other.path):
                    raise InputError(f"{other.option} {other.path!r} and {option} {path!r} "
                                     "name the same file: give each output its own")
            out.target = _target(option, path)
            self.outputs[option] = out
        for out in self.outputs.values():  # after the clashes: they name both options
            if out.figure and not out.stdout:
                out.format = figure_format(out.path, out.option)

    # -- the set ----------------------------------------------------------------------------

    def __contains__(self, option: str) -> bool:
        return option in self.outputs

    @property
    def uses_stdout(self) -> bool:
        """Some output goes to stdout (so anything else a command prints goes to stderr)."""
        return any(o.stdout for o in self.outputs.values())

    def format(self, option: str) -> str | None:
        return self.outputs[option].format

    def __enter__(self) -> OutputSet:
        try:
            for out in self.outputs.values():
                if out.stdout:
                    continue
                try:
                    out.tmp = _make_temporary(out.target.parent, out.target.name,
                                              self._temporaries)
                except OSError as exc:
                    raise InputError(f"{out.option} {out.path!r}: cannot write in folder "
                                     f"{str(out.target.parent)!r}: {exc.strerror}") from None
        except BaseException:
            self.discard()
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if not self.committed:
            self.discard()

    def write_text(self, option: str, text: str) -> None:
        """The content of ``option`` (kept for stdout, written to the temporary else)."""
        out = self.outputs[option]
        if out.stdout:
            out.text = text
        else:
            self.write(option, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
        out.written = True

    def write(self, option: str, write: Callable[[str], None]) -> None:
        """``write(tmp)`` produces the file of ``option`` at the path ``tmp``."""
        out = self.outputs[option]
        if out.stdout:
            raise ValueError(f"{option} goes to stdout: use write_text")
        try:
            write(out.tmp)
        except OSError as exc:
            if exc.filename is not None and os.fspath(exc.filename) != out.tmp:
                raise
            raise InputError(f"{option} {out.path!r}: cannot write: {exc.strerror}") from None
        out.written = True

    def write_record(self, json_text: Callable[[], str],
                     plot: Callable[[str, str | None], None], *, json_option: str = "--json",
                     figure_option: str = "--plot") -> None:
        """Write what was asked for of a command's record: ``json_text()`` as ``json_option``
        and ``plot(tmp, fmt)`` as ``figure_option`` (each only when given)."""
        if json_option in self:
            self.write_text(json_option, json_text())
        if figure_option in self:
            self.write(figure_option, lambda tmp: plot(tmp, self.format(figure_option)))

    def print_summary(self, text: str) -> None:
        """Print a command's summary: on stderr when an output goes to stdout (stdout then
        carries that output alone), else on stdout."""
        print(printable(text, newlines=True),
              file=sys.stderr if self.uses_stdout else sys.stdout)

    def commit(self) -> None:
        """Rename every temporary into place (all or, on a failure, none: a file already
        replaced is put back), then print the stdout output."""
        check_interrupt()
        files = [o for o in self.outputs.values() if not o.stdout]
        missing = [o.option for o in self.outputs.values() if not o.written]
        if missing:
            raise RuntimeError(f"outputs {missing} were requested but never produced")
        for out in files:
            try:
                _sync(out.tmp, _new_mode(out.target))
            except OSError as exc:
                raise InputError(f"{out.option} {out.path!r}: cannot write: "
                                 f"{exc.strerror}") from None
        with _critical():
            done: list[tuple[Output, str | None]] = []
            try:
                for out in files:
                    backup = None
                    if out.target.exists():  # kept until the whole set is in place
                        backup = f"{out.tmp}.old"
                        try:
                            os.link(out.target, backup)
                        except OSError:
                            backup = None
                    os.replace(out.tmp, out.target)
                    done.append((out, backup))
            except OSError as exc:
                for out, backup in reversed(done):
                    with contextlib.suppress(OSError):
                        if backup is not None:
                            os.replace(backup, out.target)
                        else:
                            os.unlink(out.target)
                raise InputError(f"{out.option} {out.path!r}: cannot write: "
                                 f"{exc.strerror}") from None
            finally:
                for _, backup in done:
                    if backup is not None:
                        with contextlib.suppress(OSError):
                            os.unlink(backup)
            for out in files:
                _TEMPORARIES.discard(out.tmp)
            self._temporaries.clear()
            self.committed = True
        for out in self.outputs.values():
            if out.stdout:
                sys.stdout.write(out.text if out.text.endswith("\n") else out.text + "\n")
                sys.stdout.flush()

    def discard(self) -> None:
        """Remove every temporary (nothing of this set is left behind)."""
        if self.committed:
            return
        with _critical():
            for tmp in list(self._temporaries):
                _discard(tmp)
                with contextlib.suppress(OSError):
                    os.unlink(f"{tmp}.old")
            self._temporaries.clear()
