"""Validation of numeric user input: one checker for vectors, raising :class:`InputError`.

A *vector of length n* is a 1-D array-like of ``n`` numbers, or a 2-D one with a single row or
column (a ``casadi.DM`` column, a ``(1, n)`` row), or a scalar when ``n == 1``; with
``broadcast`` a single number also stands for ``n`` equal entries. Messages name the argument
(``label``) and say what was expected, so that a caller can pass them on to the user as they
are.
"""

from __future__ import annotations

import numpy as np

from rvd.errors import InputError

__all__ = ["vector"]


def vector(values, n: int, label: str, *, finite: bool = True, positive: bool = False,
           broadcast: bool = True) -> np.ndarray:
    """``values`` as a new float array of shape ``(n,)``, or :class:`InputError` naming ``label``.

    Args:
        values: array-like (list, numpy array, ``casadi.DM``, number).
        n: required length (a non-negative int).
        label: the argument's name in messages (``"x0"``, ``"variable 'x' scale"``).
        finite: reject NaN and infinite entries (leave False for bounds, where ``±inf`` means
            no bound).
        positive: reject entries that are not ``> 0`` (NaN included).
        broadcast: a single number is repeated ``n`` times.

    Raises:
        InputError: not numeric, not a vector of length ``n`` (or a scalar, with ``broadcast``),
            not finite or not positive as asked.
    """
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{label} must be a numeric vector of length {n}: {exc}") from None
    if broadcast and arr.size == 1:
        arr = np.full(n, float(arr.reshape(-1)[0]))
    is_vector = arr.ndim <= 1 or (arr.ndim == 2 and 1 in arr.shape)
    if not is_vector or arr.size != n:
        scalar = " (or a scalar)" if broadcast else ""
        raise InputError(
            f"{label} must be a vector of length {n}{scalar}; got shape {arr.shape}")
    arr = arr.reshape(n)
    if finite and not np.all(np.isfinite(arr)):
        raise InputError(f"{label} must be finite; got {arr.tolist()}")
    if positive and not np.all(arr > 0.0):
        raise InputError(f"{label} must be positive; got {arr.tolist()}")
    return arr
