"""How far is the KL expansion of a small sample from a converged one (chapter 12, :mod:`cranelib.studies.sweep.run`).

The distance of the eigenpairs of two expansions, the rate at which ``Cov(Ns)`` (Eq. 14) approaches its
large-sample value (the words chapter 12 uses for them are in :mod:`cranelib.book.chapters.ch12_scale`).
"""

from __future__ import annotations

import numpy as np

from ..._common.validation import as_positive_int

__all__ = ["compare_kl", "distance_slope", "summarize"]


def compare_kl(kl, reference, k: int = 3) -> dict:
    """Distance of the first ``k`` eigenpairs of ``kl`` from those of ``reference`` (same grid and weights).

    Returns ``{"eig_rel": |lambda_i / lambda_i^ref - 1|, "phi_dist": min_s ||phi_i - s phi_i^ref||_w``
    (s = ±1, the norm of Eq. 12, eigenfunctions having unit norm), ``"scatter": sqrt(2 / Ns)``}``, the
    relative standard error of an eigenvalue estimated from ``Ns = kl.n_samples`` curves with Gaussian
    coordinates (the Monte Carlo scatter to compare ``eig_rel`` with).
    """
    k = as_positive_int("k", k)
    if k > min(kl.rank, reference.rank):
        raise ValueError(f"k = {k} is out of range; allowed range: 1 <= k <= {min(kl.rank, reference.rank)} (the ranks)")
    if kl.nt != reference.nt or not np.array_equal(kl.weights, reference.weights):
        raise ValueError("kl and reference must share the grid and quadrature weights")
    lam, lam_ref = kl.eigenvalues[:k], reference.eigenvalues[:k]
    w = reference.weights
    phi, ref = kl.eigenfunctions[:, :k], reference.eigenfunctions[:, :k]
    dist = np.minimum(np.sqrt(w @ (phi - ref) ** 2), np.sqrt(w @ (phi + ref) ** 2))
    return {"eig_rel": np.abs(lam / lam_ref - 1.0), "phi_dist": dist, "scatter": float(np.sqrt(2.0 / kl.n_samples))}


def distance_slope(ns, cov_norms, upto: float = 0.1) -> float:
    """Least-squares slope of ``log |Cov(Ns)/Cov(N) - 1|`` against ``log Ns`` over ``Ns <= upto x N``
    (``N`` the largest ``Ns``; nearer to ``N`` the distance is small only because the samples overlap).
    A Monte Carlo estimate converges with slope -1/2. NaN when fewer than 3 points qualify."""
    ns = np.asarray(ns, dtype=float)
    cov = np.asarray(cov_norms, dtype=float)
    rel = np.abs(cov / cov[-1] - 1.0)
    keep = (ns <= upto * ns[-1]) & (rel > 0)
    if keep.sum() < 3:
        return float("nan")
    return float(np.polyfit(np.log(ns[keep]), np.log(rel[keep]), 1)[0])


def summarize(small, large, ns, cov_norms, k: int = 3, p: int = 10) -> dict:
    """Numbers of chapter 12: the KL ``small`` (few curves) against ``large`` (a sweep) and the covariance
    norms ``cov_norms`` of the sweep's first ``ns`` curves.

    Returns a dict: ``ns_near`` (the ``Ns`` nearest ``small.n_samples``), ``cov_dev`` (its relative distance
    from the last norm), ``k``, ``p`` (both capped by the ranks), ``eig_rel_max``, ``scatter``, ``phi_max``,
    ``err_small``, ``err_large``, ``err_ratio``, ``slope`` (:func:`distance_slope`, NaN when too few sizes).
    The chapter's words for them are :mod:`cranelib.book.chapters.ch12_scale`'s.
    """
    ns, cov = np.asarray(ns), np.asarray(cov_norms, dtype=float)
    k = min(int(k), small.rank, large.rank)
    p = min(int(p), small.rank, large.rank)
    d = compare_kl(small, large, k=k)
    j = int(np.argmin(np.abs(ns - small.n_samples)))
    slope = distance_slope(ns, cov)
    e_small, e_large = float(small.err(p)), float(large.err(p))
    return dict(ns_near=int(ns[j]), cov_dev=float(abs(cov[j] / cov[-1] - 1)), k=k, p=p,
                eig_rel_max=float(d["eig_rel"].max()), scatter=d["scatter"], phi_max=float(d["phi_dist"].max()),
                err_small=e_small, err_large=e_large, err_ratio=e_small / e_large, slope=slope)
