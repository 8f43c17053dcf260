"""The restart runner shared by both surrogate MLPs: independent trainings, the best one kept."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..._common.validation import as_positive_int
from .threads import torch_threads

__all__ = ["run_restarts"]


def run_restarts(jobs, n_workers: int, score):
    """Run independent trainings and pick the best: the restart runner of both surrogate MLPs.

    Parameters
    ----------
    jobs : sequence of callable
        One zero-argument callable per restart, returning its :class:`TrainResult`.
    n_workers : int
        Threads (>= 1). With more than one, the jobs run side by side with every torch kernel on one thread
        (torch releases the GIL in its kernels), set once here for the process: the jobs must not set the
        thread count themselves (``num_threads=None``). With one, they run in order in the calling thread.
    score : callable
        ``score(result) -> float``; the lowest wins (the first of equal ones).

    Returns
    -------
    results : list of TrainResult
    scores : ndarray, shape (len(jobs),)
    best : int
        Index of the kept run.
    """
    n_workers = as_positive_int("n_workers", n_workers)
    if n_workers > 1 and len(jobs) > 1:
        with torch_threads(1), ThreadPoolExecutor(min(n_workers, len(jobs))) as pool:
            results = list(pool.map(lambda job: job(), jobs))
    else:
        results = [job() for job in jobs]
    scores = np.array([score(r) for r in results])
    best = min(range(len(results)), key=lambda i: scores[i])
    return results, scores, best
