"""Input checks shared by the modules (as scipy's ``integrate/_ivp/common.py``).

Each check returns the coerced value or raises a one-line :class:`ValueError` that names the
parameter, its value and the allowed range. Booleans are never accepted where numbers are meant.
"""

from __future__ import annotations

import math

import numpy as np


def as_positive_int(name: str, value, minimum: int = 1) -> int:
    """Return ``value`` as an ``int >= minimum`` or raise a ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name} = {value!r} is invalid; allowed: an integer >= {minimum}")
    value = int(value)
    if value < minimum:
        raise ValueError(f"{name} = {value!r} is invalid; allowed range: {name} >= {minimum}")
    return value


def as_2d_finite(name: str, a, n_cols: int | None = None, dtype=np.float64) -> np.ndarray:
    """Return ``a`` as a finite 2-D float64 array, optionally with ``n_cols`` columns."""
    try:
        arr = np.asarray(a, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a 2-D array of real numbers ({exc})") from None
    if arr.ndim != 2:
        raise ValueError(f"{name} must be 2-D, got shape {arr.shape}")
    if n_cols is not None and arr.shape[1] != n_cols:
        raise ValueError(f"{name} must have {n_cols} columns, got shape {arr.shape}")
    if arr.shape[0] == 0:
        raise ValueError(f"{name} has no rows (shape {arr.shape}); at least one row is required")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(
            f"{name} contains a non-finite value ({arr[tuple(bad)]!r} at row {bad[0]}, column {bad[1]}); "
            "all entries must be finite"
        )
    return arr


def check_real(name, value, lo=None, hi=None, lo_open=False, hi_open=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is invalid; it must be a real number") from None
    ok = not math.isnan(v)
    if lo is not None:
        ok = ok and (v > lo if lo_open else v >= lo)
    if hi is not None:
        ok = ok and (v < hi if hi_open else v <= hi)
    if not ok:
        lo_s = "" if lo is None else f"{lo} {'<' if lo_open else '<='} "
        hi_s = "" if hi is None else f" {'<' if hi_open else '<='} {hi}"
        raise ValueError(f"{name} = {value!r} is invalid; allowed range: {lo_s}{name}{hi_s}")
    return v


def as_real_array(name: str, value) -> np.ndarray:
    """``value`` as a float64 array, refusing ragged, complex and non-numeric input by ``name``."""
    try:
        a = np.asarray(value)
    except ValueError as exc:  # ragged nested sequences
        raise ValueError(f"{name} must be a rectangular numeric array: {exc}") from None
    if np.iscomplexobj(a):
        raise ValueError(f"{name} must be real, got dtype {a.dtype}")
    try:
        return np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real numeric array, got dtype {a.dtype}") from None
