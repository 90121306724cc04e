"""Key-by-key reading of the rocket TOML files: every error an :class:`InputError` of one line
naming the file and the dotted key, unknown keys refused with the closest known one."""

from __future__ import annotations

import difflib
import math
from typing import Any

import numpy as np

from rvd.errors import InputError

__all__ = ["Reader"]


class Reader:
    """One TOML table of file ``path`` at dotted ``prefix``; :meth:`done` refuses keys that
    were never read."""

    def __init__(self, data: Any, path: str, prefix: str = ""):
        self.path, self.prefix = str(path), prefix
        if not isinstance(data, dict):
            raise InputError(f"{self.path}: {prefix or 'the file'} must be a table")
        self.data = data
        self.used: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.prefix}.{name}" if self.prefix else name

    def fail(self, name: str, what: str) -> InputError:
        return InputError(f"{self.path}: {self.key(name)}: {what}")

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = ...) -> Any:
        self.used.add(name)
        if name not in self.data:
            if default is ...:
                close = difflib.get_close_matches(name, [k for k in self.data
                                                         if isinstance(k, str)], n=1)
                hint = f" (did you mean it for {close[0]!r}?)" if close else ""
                raise self.fail(name, f"missing{hint}")
            return default
        return self.data[name]

    def table(self, name: str, required: bool = True) -> Reader | None:
        if not required and name not in self.data:
            self.used.add(name)
            return None
        value = self.raw(name)
        if not isinstance(value, dict):
            raise self.fail(name, "must be a table")
        return Reader(value, self.path, self.key(name))

    def text(self, name: str, default: Any = ..., choices: tuple[str, ...] | None = None) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise self.fail(name, f"must be a string, got {value!r}")
        if choices is not None and value not in choices:
            raise self.fail(name, f"must be one of {list(choices)}, got {value!r}")
        return value

    def flag(self, name: str, default: Any = ...) -> bool:
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise self.fail(name, f"must be true or false, got {value!r}")
        return value

    def number(self, name: str, default: Any = ..., *, lo: float = -math.inf,
               hi: float = math.inf, lo_open: bool = False, unit: str = "") -> float:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(name, f"must be a number{(' [' + unit + ']') if unit else ''}, "
                                  f"got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(name, f"must be finite, got {value}")
        if value < lo or (lo_open and value <= lo) or value > hi:
            left = "(" if lo_open else "["
            raise self.fail(name, f"must be in {left}{lo:g}, {hi:g}]{(' ' + unit) if unit else ''}"
                                  f", got {value:g}")
        return value

    def array(self, name: str, default: Any = ..., *, shape: tuple | None = None,
              lo: float = -math.inf, hi: float = math.inf) -> np.ndarray:
        value = self.raw(name, default)
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise self.fail(name, f"must be an array of numbers, got {value!r}") from None
        if arr.dtype == object or isinstance(value, str | bool):
            raise self.fail(name, f"must be an array of numbers, got {value!r}")
        if shape is not None:
            ok = arr.ndim == len(shape) and all(s is None or s == a
                                                 for s, a in zip(shape, arr.shape, strict=True))
            if not ok:
                want = " x ".join("n" if s is None else str(s) for s in shape)
                raise self.fail(name, f"must be an array of shape {want}, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise self.fail(name, "must hold finite numbers")
        if np.any(arr < lo) or np.any(arr > hi):
            raise self.fail(name, f"values must be in [{lo:g}, {hi:g}]")
        return arr

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            name = unknown[0]
            close = difflib.get_close_matches(name, sorted(self.used), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            known = ", ".join(sorted(self.used))
            raise self.fail(name, f"unknown key{hint}; known keys: {known}")
