"""Generate C for a CasADi Function, compile it once, load it back (cached on disk).

``compiled(f)`` returns a ``casadi.Function`` with ``f``'s name, inputs and outputs whose
evaluation runs generated C instead of CasADi's virtual machine (same operations in the same
order: the same numbers), or ``None`` with the reason in :func:`last_failure` when no C
compiler is available or compiling fails; callers then use ``f`` itself.

The shared library is cached under :func:`cache_dir` by the SHA-256 of the generated C
source, the compiler and its flags: a second run, or a second process, loads it in
milliseconds. It is written to a temporary name and renamed into place, so that concurrent
processes and interrupted compilations never leave a half-written library behind.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca

from rvd import outputs

__all__ = ["DEFAULT_FLAGS", "c_source", "cache_dir", "compiled", "compiler", "last_failure"]

#: -O1: most of -O2's speed on generated straight-line code at half the compile time
#: (measured on the docking period Function: 9 s vs 15 s to compile, the same run time)
DEFAULT_FLAGS = ("-O1", "-fPIC", "-shared")

_LOADED: dict[str, ca.Function] = {}
#: (id(f), flags) -> (f, its compiled twin): a Function asked for again with the same flags (the
#: cached period Function of a structure) is not generated again just to hash its source (~0.1 s
#: for the large ones)
_BY_FUNCTION: dict[tuple[int, tuple[str, ...]], tuple[ca.Function, ca.Function]] = {}
_FAILURE: list[str] = [""]


def cache_dir() -> Path:
    """``$RVD_CACHE_DIR``, else ``$XDG_CACHE_HOME/rvd/c``, else ``~/.cache/rvd/c``."""
    if os.environ.get("RVD_CACHE_DIR"):
        return Path(os.environ["RVD_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "rvd" / "c"


def compiler() -> str | None:
    """The C compiler: ``$CC`` if set, else ``cc``, ``gcc`` or ``clang`` on the PATH."""
    names = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    return None


def last_failure() -> str:
    """Why the last :func:`compiled` call returned ``None`` ("" if it did not)."""
    return _FAILURE[0]


def c_source(f: ca.Function) -> str:
    """Self-contained C of ``f`` (CasADi's code generator; no header, no main)."""
    cg = ca.CodeGenerator(f"{f.name()}.c", {"with_header": False})
    cg.add(f)
    return cg.dump()


def compiled(f: ca.Function, flags: tuple[str, ...] = DEFAULT_FLAGS,
             timeout_s: float = 600.0) -> ca.Function | None:
    """``f`` as compiled C (see the module text), or ``None`` (reason: :func:`last_failure`).

    Interrupts (SIGINT/SIGTERM) are honoured while the compiler runs: it is killed and the
    interrupt raised."""
    _FAILURE[0] = ""
    known = _BY_FUNCTION.get((id(f), tuple(flags)))
    if known is not None and known[0] is f:
        return known[1]
    cc = compiler()
    if cc is None:
        _FAILURE[0] = "no C compiler on the PATH (set CC)"
        return None
    source = c_source(f)
    key = hashlib.sha256("\0".join((source, cc, *flags)).encode()).hexdigest()[:20]
    if key in _LOADED:
        return _LOADED[key]
    folder = cache_dir()
    library = folder / f"{f.name()}_{key}.so"
    try:
        if not library.exists():
            folder.mkdir(parents=True, exist_ok=True)
            _compile(cc, flags, source, library, timeout_s)
        loaded = ca.external(f.name(), str(library))
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        _FAILURE[0] = f"compiling {f.name()} failed: {str(exc).strip().splitlines()[0][:300]}"
        return None
    _LOADED[key] = loaded
    _BY_FUNCTION[(id(f), tuple(flags))] = (f, loaded)
    return loaded


def _compile(cc: str, flags, source: str, library: Path, timeout_s: float) -> None:
    folder = library.parent
    with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
        c_file = Path(tmp) / "source.c"
        c_file.write_text(source, encoding="utf-8")
        out = Path(tmp) / library.name
        log = Path(tmp) / "cc.log"  # a file, not a pipe: a long warning list cannot block
        with open(log, "w", encoding="utf-8") as log_fh:
            proc = subprocess.Popen([cc, *flags, str(c_file), "-o", str(out), "-lm"],
                                    stdout=log_fh, stderr=subprocess.STDOUT)
        start = time.monotonic()
        try:
            while proc.poll() is None:
                outputs.check_interrupt()
                if time.monotonic() - start > timeout_s:
                    raise subprocess.TimeoutExpired(cc, timeout_s)
                time.sleep(0.05)
        except BaseException:
            proc.kill()
            with contextlib.suppress(Exception):
                proc.wait(5)
            raise
        if proc.returncode != 0:
            message = log.read_text(encoding="utf-8", errors="replace")
            raise RuntimeError(f"{Path(cc).name} exit {proc.returncode}: {message}")
        os.replace(out, library)
