"""Reading the TOML data files of rvd (problem, scenario, vehicle, gravity, atmosphere files):
one set of file checks, every error an :class:`rvd.errors.InputError` naming the file."""

from __future__ import annotations

import tomllib
from pathlib import Path

from rvd.errors import InputError

__all__ = ["MAX_FILE_BYTES", "read_toml"]

#: a data file is a few kB (a gravity field some hundred); anything above this is not one
#: (and is not read into memory)
MAX_FILE_BYTES = 1_000_000


def read_toml(path: str | Path, kind: str = "data") -> dict:
    """The raw TOML document (a dict) of a data file: it exists, is a regular file of at most
    :data:`MAX_FILE_BYTES`, UTF-8 text without NUL bytes (a leading byte-order mark dropped)
    and well-formed TOML; every error is an :class:`InputError` naming the file. ``kind``
    names the file in the messages ("vehicle file '...' does not exist")."""
    try:
        path = Path(path)
        label = str(path)
        if not path.exists():
            raise InputError(f"{kind} file {label!r} does not exist")
        if not path.is_file():
            raise InputError(f"{kind} file {label!r} is not a file")
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise InputError(f"{path}: {size} bytes is too large for a {kind} file (at most "
                             f"{MAX_FILE_BYTES})")
        with open(path, "rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except ValueError as exc:  # e.g. an embedded NUL in the path
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{kind} file {str(path)!r}: {exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise InputError(f"{path}: too large for a {kind} file (more than {MAX_FILE_BYTES} "
                         "bytes)")
    text = _decode(raw, path, kind)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: malformed TOML: {exc}") from None
    except RecursionError:  # deeply nested arrays or tables
        raise InputError(f"{path}: malformed TOML: nested too deeply") from None


def _decode(raw: bytes, path: Path, kind: str) -> str:
    """UTF-8 text of a data file; a leading byte-order mark is dropped (Windows editors
    write one), NUL bytes and invalid UTF-8 are refused with the offset of the first."""
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise InputError(f"{path}: UTF-16 text (it starts with a UTF-16 byte-order mark): save "
                         "it as UTF-8")
    nul = raw.find(b"\x00")
    if nul >= 0:
        raise InputError(f"{path}: not a text file (NUL byte at offset {nul}): a {kind} file "
                         "is UTF-8 TOML")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
                         f"{exc.start}): save it as UTF-8") from None
