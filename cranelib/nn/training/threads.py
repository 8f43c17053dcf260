"""Threads of the trainers: the usable cores, a scoped torch thread count and the ``"auto"`` rule."""

from __future__ import annotations

import os
from contextlib import contextmanager

import torch

from ..._common.validation import as_positive_int
from ..network import MLP

__all__ = ["AUTO_THREADS_MIN_SIZE", "resolve_threads", "torch_threads", "usable_cores"]


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1.

    The trainers' threads never spin while they wait (the waits are Python futures and every torch
    kernel runs on one thread), so using all of them on a loaded machine costs nothing measurable.
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)



#: With ``num_threads="auto"``, problems with fewer Jacobian entries (N * n_out * n_params) than
#: this train on one thread: their BLAS calls are too small to gain from a second thread.
AUTO_THREADS_MIN_SIZE = 1_000_000


def resolve_threads(num_threads, net: MLP, n_rows: int):
    """Number of torch threads for a training call (None: leave the setting alone).

    ``"auto"``: 2 threads (at most the current setting and the CPUs available) for problems with
    at least :data:`AUTO_THREADS_MIN_SIZE` Jacobian entries *and* an idle machine (1-minute load
    average below ``n_cpu - 1.5``, i.e. 0.5 on 2 CPUs), else 1. On a busy machine every
    multi-threaded BLAS call can wait a scheduler time slice for its partner thread, which makes
    two threads many times slower than one.
    """
    if num_threads is None:
        return None
    if isinstance(num_threads, str):
        if num_threads != "auto":
            raise ValueError(f"num_threads = {num_threads!r} is invalid; allowed: 'auto', None or an integer >= 1")
        if n_rows * net.n_out * net.n_params < AUTO_THREADS_MIN_SIZE:
            return 1
        n_cpu = usable_cores()
        n = max(1, min(2, torch.get_num_threads(), n_cpu))
        try:
            load = os.getloadavg()[0]
        except (AttributeError, OSError):
            load = 0.0
        return n if load < n_cpu - n + 0.5 else 1
    return as_positive_int("num_threads", num_threads)


@contextmanager
def torch_threads(n):
    """Context manager: torch intra-op threads set to ``n`` inside (restored after); ``None`` leaves them alone."""
    if n is None:
        yield
        return
    old = torch.get_num_threads()
    if n != old:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        if n != old:
            torch.set_num_threads(old)

