"""Calling numba-compiled code: numba imported on first use, a notice before a compilation, a damaged cache repaired.

numba takes about 0.2 s to import and seconds to compile a kernel, so nothing of it is touched until a kernel
runs. :func:`call` runs a jitted dispatcher the first time in a process:

- when the kernel is not in numba's cache for these argument types (a fresh install, an upgrade that changed the
  source, an empty ``NUMBA_CACHE_DIR``), it says so first, in one line on stderr
  (``cranelib: compiling the solver (...), once: ~N s``), so that a first call does not wait without a word;
- when the cache cannot be read (a truncated ``.nbc``, a scrambled ``.nbi``: numba fails with an unpickling
  error, every call again), the cranelib cache files of that folder are removed, the kernel recompiled (numba
  writes the cache anew) and one :class:`RuntimeWarning` says what was removed.

:func:`lazy_njit` is ``numba.njit`` for helpers called from Python only: the dispatcher is made (and numba
imported) on the first call, which goes through :func:`call`.
"""

from __future__ import annotations

import functools
import os
import sys

#: Folders (by the module names of their files) whose numba cache files cranelib may remove when they are damaged.
CACHE_PREFIXES = ("newmark.", "lanes.", "model.", "covariance.", "expansion.")


def _sig_key(disp, args):
    """numba's cache key for calling ``disp`` with ``args`` (the argument types as the dispatcher types them)."""
    sig = tuple(disp.typeof_pyval(a) for a in args)
    return disp._cache._index_key(sig, disp.targetctx.codegen())


def cache_state(disp, args) -> str:
    """``"cached"``, ``"missing"`` (it will compile), ``"damaged"`` (the index cannot be read) or ``"unknown"``.

    Reads numba's index of ``disp`` (private API of numba 0.61, guarded: ``"unknown"`` if it moved).
    """
    cache = getattr(disp, "_cache", None)
    index = getattr(cache, "_cache_file", None)
    if index is None or not hasattr(index, "_load_index"):
        return "unknown"
    try:
        key = _sig_key(disp, args)
    except Exception:  # noqa: BLE001 - an argument numba cannot type: the call itself will say so
        return "unknown"
    try:
        overloads = index._load_index()
    except Exception:  # noqa: BLE001 - a damaged index fails with many types (pickle, EOF, ValueError, ...)
        return "damaged"
    return "cached" if key in overloads else "missing"


def cache_folder(disp) -> str | None:
    """The folder holding ``disp``'s numba cache files (``None`` without a cache)."""
    return getattr(getattr(disp, "_cache", None), "_cache_path", None)


def remove_cache_files(folder) -> list[str]:
    """Remove cranelib's numba cache files (``.nbi``, ``.nbc``) in ``folder``; return the paths removed."""
    try:
        names = sorted(os.listdir(folder))
    except (OSError, TypeError):
        return []
    removed = []
    for name in names:
        if name.startswith(CACHE_PREFIXES) and name.endswith((".nbi", ".nbc")):
            path = os.path.join(folder, name)
            try:
                os.remove(path)
            except FileNotFoundError:  # another process repaired it first
                continue
            except OSError:
                return removed
            removed.append(path)
    return removed


def load_factor() -> float:
    """How much slower than on a quiet core a compilation runs now: the 1-minute load per core (with this process),
    to the power 0.6, at least 1 (on the project's 2-core machine at load 7 to 8 a compile ran 2 to 3 times slower
    than the estimates of a quiet core: ``benchmarks/bench_first_minute.py``)."""
    try:
        return max(1.0, (os.getloadavg()[0] + 1.0) / (os.cpu_count() or 1)) ** 0.6
    except OSError:
        return 1.0


_NOTIFIED = set()


def notice(what: str, seconds: float) -> None:
    """The one line on stderr before a compilation (once per process for each ``what``)."""
    if what in _NOTIFIED:
        return
    _NOTIFIED.add(what)
    n = max(1, round(seconds * load_factor()))
    print(f"cranelib: compiling {what}, once: ~{n} s (numba; cached for the next runs)", file=sys.stderr, flush=True)


def call(disp, args, what: str, seconds: float):
    """``disp(*args)``, with a notice before a compilation and a damaged cache repaired (see the module).

    ``what`` names the code (``"the solver (simulate, implicit scheme)"``), ``seconds`` its compile time on a
    quiet core (scaled by :func:`load_factor` in the notice).
    """
    if disp.signatures:  # compiled or loaded already in this process
        return disp(*args)
    state = cache_state(disp, args)
    problem = None
    if state == "damaged":
        problem = "its index could not be read", remove_cache_files(cache_folder(disp))
    if state != "cached":
        notice(what, seconds)
    try:
        result = disp(*args)
    except Exception as exc:  # noqa: BLE001 - a cache file fails to load with many types (pickle, EOF, ...)
        if disp.signatures or problem:  # it ran (the error is the kernel's own), or it was repaired already
            raise
        from numba.core.errors import NumbaError

        # numba's typing error is a compilation error, unless it reports a callee's unreadable cache
        if isinstance(exc, NumbaError) and not any(w in str(exc) for w in ("pickle", "EOFError", "truncated")):
            raise
        removed = remove_cache_files(cache_folder(disp))
        if not removed:
            raise
        if state == "cached":
            notice(what, seconds)
        problem = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}", removed
        result = disp(*args)  # a genuine error raises again here
    if problem:
        import warnings

        reason, removed = problem
        where = os.path.dirname(removed[0]) if removed else cache_folder(disp)
        warnings.warn(f"numba's cache of cranelib was unreadable ({reason}); removed {len(removed)} cache file(s) "
                      f"in {where!r} and recompiled {what}", RuntimeWarning, stacklevel=3)
    return result


def lazy_njit(what: str, seconds: float = 1.0, **options):
    """``numba.njit(**options)`` made on the first call (numba imported then), called through :func:`call`.

    For helpers called from Python only (a jitted caller needs the dispatcher itself).
    """
    def decorate(fn):
        made = []

        @functools.wraps(fn)
        def run(*args):
            if not made:
                from numba import njit

                made.append(njit(**options)(fn))
            return call(made[0], args, what, seconds)

        run.py_func = fn
        run.dispatcher = lambda: made[0] if made else None
        return run

    return decorate
