"""Input checks shared by the modules (as scipy's ``integrate/_ivp/common.py``).

Each check returns the coerced value or raises a one-line :class:`ValueError` that names the
parameter, its value and the allowed range. Booleans are never accepted where numbers are meant.
"""

from __future__ import annotations

import importlib
import math

import numpy as np


class MissingExtraError(ImportError):
    """A part of cranelib needs an optional dependency (an *extra*) that is not installed."""


def require(module: str, extra: str, feature: str):
    """Import and return ``module``, or raise a one-line :class:`MissingExtraError` naming the extra to install.

    ``extra`` is the pyproject extra that provides it (``surrogates``, ``uq``, ``sweep``, ``figures``, ``book``,
    ``progress``); ``feature`` says what needs it (e.g. ``"cranelib.surrogate"``).
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(f"{feature} needs {module.split('.')[0]!r}, which is not installed; install the "
                                f"extra: pip install 'cranelib[{extra}]' (or 'cranelib[all]')") from None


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


def check_finite_rows(name: str, X) -> None:
    """Refuse a non-finite entry of the 2-D array ``X``: one line with its row and column."""
    if not np.all(np.isfinite(X)):
        bad = np.argwhere(~np.isfinite(X))[0]
        raise ValueError(f"{name} contains a non-finite value at row {bad[0]}, column {bad[1]}")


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


def as_real(name: str, value, lo=None, hi=None, lo_open=False, hi_open=False, unit: str = "") -> float:
    """Like :func:`check_real`, but refuses booleans, strings and non-finite values first.

    ``unit`` (e.g. ``"m"``) is written after the value in the message.
    """
    u = f" {unit}" if unit else ""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        allowed = _range(name, lo, hi, lo_open, hi_open)
        raise ValueError(f"{name} = {value!r}{u} is invalid; allowed: a real number{allowed}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is invalid; it must be a real number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r}{u} is invalid; allowed: a finite real number"
                         f"{_range(name, lo, hi, lo_open, hi_open)}")
    return check_real(name, v, lo, hi, lo_open, hi_open)


def _range(name, lo, hi, lo_open, hi_open) -> str:
    if lo is None and hi is None:
        return ""
    lo_s = "" if lo is None else f"{lo} {'<' if lo_open else '<='} "
    hi_s = "" if hi is None else f" {'<' if hi_open else '<='} {hi}"
    return f" in the range {lo_s}{name}{hi_s}"


_SEED_ALLOWED = "None, an integer >= 0, a sequence of such integers, or a numpy.random.Generator"


def as_seed(name: str, seed):
    """Check a seed for :func:`numpy.random.default_rng`; return it unchanged (ints as ``int``).

    Accepted: ``None``, an integer ``>= 0`` (not a bool), a non-empty sequence of such integers, a
    :class:`numpy.random.Generator`, ``BitGenerator`` or ``SeedSequence``.
    """
    if seed is None or isinstance(seed, (np.random.Generator, np.random.BitGenerator, np.random.SeedSequence)):
        return seed

    def ok(v):
        return not isinstance(v, (bool, np.bool_)) and isinstance(v, (int, np.integer)) and v >= 0

    if ok(seed):
        return int(seed)
    if isinstance(seed, (list, tuple, np.ndarray)) and len(seed) > 0 and np.ndim(seed) == 1 and all(map(ok, seed)):
        return seed
    raise ValueError(f"{name} = {seed!r} is invalid; allowed: {_SEED_ALLOWED}")


class InsufficientMemoryError(MemoryError, ValueError):
    """A computation was refused before it started because it would not fit in the available memory."""


def _meminfo_available():
    """``MemAvailable`` of /proc/meminfo (else ``SC_AVPHYS_PAGES`` pages), bytes; None if unknown."""
    import os

    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return None


def _address_space_left():
    """Bytes left under the soft ``RLIMIT_AS`` (``ulimit -v``): the limit less this process's virtual
    size (``VmSize`` of /proc/self/status); None when unlimited or unknown."""
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, OSError, ValueError):
        return None
    if soft == resource.RLIM_INFINITY or soft < 0:
        return None
    used = 0
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    used = int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return max(0, int(soft) - used)


def _read_int(path):
    try:
        with open(path) as f:
            text = f.read().strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _cgroup_left(root: str = "/sys/fs/cgroup", self_cgroup: str = "/proc/self/cgroup"):
    """Bytes left under this process's cgroup memory limit (v2 ``memory.max`` less ``memory.current``,
    or v1 ``memory.limit_in_bytes`` less ``memory.usage_in_bytes``, the tightest along the cgroup path);
    None when there is no limit or it cannot be read."""
    import os

    rel = []
    try:
        with open(self_cgroup) as f:
            for line in f:
                parts = line.rstrip("\n").split(":", 2)
                if len(parts) == 3 and (parts[1] == "" or "memory" in parts[1].split(",")):
                    rel.append((parts[1], parts[2].lstrip("/")))
    except OSError:
        rel = [("", "")]
    best = None
    for ctrl, path in rel or [("", "")]:
        v2 = ctrl == ""
        base = root if v2 else os.path.join(root, "memory")
        parts = path.split("/") if path else []
        for k in range(len(parts), -1, -1):  # the cgroup itself, then its parents
            d = os.path.join(base, *parts[:k])
            limit = _read_int(os.path.join(d, "memory.max" if v2 else "memory.limit_in_bytes"))
            usage = _read_int(os.path.join(d, "memory.current" if v2 else "memory.usage_in_bytes"))
            if limit is None or usage is None or limit >= 2**60:  # "max", or v1's "no limit" value
                continue
            left = max(0, limit - usage)
            best = left if best is None else min(best, left)
    return best


def available_memory_bytes():
    """Memory available to a new allocation, in bytes: the smallest of the system's available memory
    (``MemAvailable`` of /proc/meminfo, else ``os.sysconf('SC_AVPHYS_PAGES')`` pages), the address space
    left under ``RLIMIT_AS`` (``ulimit -v``) and the room left under the cgroup's memory limit (a
    container's); ``None`` where none of them can be read."""
    known = [v for v in (_meminfo_available(), _address_space_left(), _cgroup_left()) if v is not None]
    return min(known) if known else None


#: Fraction of the available memory that one call may plan to use.
MEMORY_FRACTION = 0.8


def format_bytes(n: float) -> str:
    """``n`` bytes in B, KiB, MiB, GiB or TiB, 3 significant digits."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024 or unit == "TiB":
            return f"{n:.3g} {unit}"
        n /= 1024.0


def check_memory(what: str, need: float, breakdown: str, advice: str, available=None) -> None:
    """Refuse (:class:`InsufficientMemoryError`) a call whose estimated need exceeds the available memory.

    Parameters
    ----------
    what : str
        The call, e.g. ``"simulate_batch"``.
    need : float
        Estimated bytes the call allocates.
    breakdown : str
        How ``need`` was estimated (shown in the message).
    advice : str
        The way out (chunks, fewer samples, ...).
    available : int, optional
        Bytes available (default :func:`available_memory_bytes`); the check is skipped where unknown.
    """
    avail = available_memory_bytes() if available is None else available
    if avail is None:
        return
    budget = MEMORY_FRACTION * avail
    if need > budget:
        raise InsufficientMemoryError(
            f"{what} would need about {format_bytes(need)} of memory ({breakdown}), more than the "
            f"{format_bytes(budget)} it may use ({MEMORY_FRACTION:.0%} of the {format_bytes(avail)} available); "
            f"{advice}"
        )
