"""How far is the KL expansion of a small sample from a converged one (chapter 12, :mod:`cranelib.studies.sweep.run`).

The distance of the eigenpairs of two expansions, the rate at which ``Cov(Ns)`` (Eq. 14) approaches its
large-sample value, and the words a chapter uses for them (each with its threshold, unit-tested on both
sides).
"""

from __future__ import annotations

import numpy as np

from ..._validation import as_positive_int

__all__ = ["compare_kl", "scatter_wording", "distance_slope", "slope_wording", "phi_wording", "comparison_wording"]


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


def slope_wording(slope: float) -> str:
    """``"consistent with"`` the Monte Carlo rate -1/2 when ``|slope + 1/2| <= 0.25``, else ``"unlike"``
    (``"so not comparable with"`` for NaN)."""
    if not np.isfinite(slope):
        return "so not comparable with"
    return "consistent with" if abs(slope + 0.5) <= 0.25 else "unlike"


def scatter_wording(eig_rel_max: float, scatter: float) -> str:
    """``"within"`` when the largest eigenvalue deviation is at most twice the Monte Carlo scatter, else ``"beyond"``."""
    return "within" if eig_rel_max <= 2.0 * scatter else "beyond"


def phi_wording(phi_dist_max: float) -> str:
    """``"agree closely with"`` when the largest eigenfunction distance (unit-norm functions) is at most 0.1,
    else ``"differ visibly from"`` (typically a pair of nearly equal eigenvalues whose functions mix)."""
    return "agree closely with" if phi_dist_max <= 0.1 else "differ visibly from"


def comparison_wording(value: float, reference: float, rtol: float = 0.1) -> str:
    """``"smaller than"``, ``"close to"`` (within ``rtol`` relative) or ``"larger than"`` ``reference``."""
    if abs(value - reference) <= rtol * abs(reference):
        return "close to"
    return "smaller than" if value < reference else "larger than"


def summarize(small, large, ns, cov_norms, k: int = 3, p: int = 10) -> tuple[dict, dict]:
    """Numbers and words of chapter 12: the KL ``small`` (few curves) against ``large`` (a sweep) and the
    covariance norms ``cov_norms`` of the sweep's first ``ns`` curves.

    Returns ``(numbers, texts)``: ``numbers`` has ``ns_near`` (the ``Ns`` nearest ``small.n_samples``),
    ``cov_dev`` (its relative distance from the last norm), ``k``, ``p``, ``eig_rel_max``, ``scatter``,
    ``phi_max``, ``err_small``, ``err_large``, ``err_ratio``, ``slope``; ``texts`` the words chosen from
    them (``slope``, ``slope_words``, ``scatter_words``, ``phi_words``, ``err_words``, ``err_note``) and the
    one-line ``verdict_box``.
    """
    ns, cov = np.asarray(ns), np.asarray(cov_norms, dtype=float)
    k = min(int(k), small.rank, large.rank)
    p = min(int(p), small.rank, large.rank)
    d = compare_kl(small, large, k=k)
    j = int(np.argmin(np.abs(ns - small.n_samples)))
    slope = distance_slope(ns, cov)
    e_small, e_large = float(small.err(p)), float(large.err(p))
    numbers = dict(ns_near=int(ns[j]), cov_dev=float(abs(cov[j] / cov[-1] - 1)), k=k, p=p,
                   eig_rel_max=float(d["eig_rel"].max()), scatter=d["scatter"], phi_max=float(d["phi_dist"].max()),
                   err_small=e_small, err_large=e_large, err_ratio=e_small / e_large, slope=slope)
    words = comparison_wording(e_small, e_large)
    texts = dict(slope=f"{slope:.2f}" if np.isfinite(slope) else "not measurable (too few sizes)",
                 slope_words=slope_wording(slope), scatter_words=scatter_wording(numbers["eig_rel_max"], d["scatter"]),
                 phi_words=phi_wording(numbers["phi_max"]), err_words=words, err_note="holds" if words == "close to" else "is best checked on more curves")
    texts["verdict_box"] = (f"the first {k} eigenvalues from {small.n_samples} curves are {texts['scatter_words']} twice "
                            f"the Monte Carlo scatter of the sweep's; Err({p}) is {words} the sweep's.")
    return numbers, texts
