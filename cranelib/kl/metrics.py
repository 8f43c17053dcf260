"""Accuracy metrics for KL / neural-network surrogates (Trinh 2023, Sec. 4.2, Figs. 7 and 9).

All metrics pool every point of the arrays they are given unless stated otherwise: for the
paper's Fig. 9, 50 curves x 1501 time points = 75050 points enter one R² value. Inputs may have
any shape, but ``reference`` and ``prediction`` must have the same shape, be real and finite.
Errors are in the unit of the curves (m for the girder displacement), squared for MSE.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._common.validation import as_real_array

__all__ = [
    "RegressionLine",
    "error_split",
    "max_abs_error",
    "mse",
    "r2_columns",
    "r2_fluctuation",
    "r2_score",
    "regression_line",
    "relative_l2",
]


def _as_real(name: str, value) -> np.ndarray:
    a = as_real_array(name, value)
    if a.size == 0:
        raise ValueError(f"{name} is empty (shape {a.shape}); at least one point is required")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains {int(np.sum(~np.isfinite(a)))} NaN/inf entries; all must be finite")
    return a


def _pair(reference, prediction, pred_name: str = "prediction", ref_name: str = "reference"):
    y = _as_real(ref_name, reference)
    yhat = _as_real(pred_name, prediction)
    if y.shape != yhat.shape:
        raise ValueError(f"{pred_name} has shape {yhat.shape} but {ref_name} has shape {y.shape}; they must match")
    return y, yhat


def _r2(y: np.ndarray, yhat: np.ndarray, ref_name: str = "reference") -> float:
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    if ss_tot == 0.0:
        raise ValueError(f"{ref_name} is constant (all {y.size} points equal {float(y.flat[0])!r}); R² is undefined")
    return 1.0 - float(np.sum((y - yhat) ** 2)) / ss_tot


def r2_score(reference, prediction) -> float:
    """Coefficient of determination over all points pooled.

    ``R² = 1 - sum (y - yhat)² / sum (y - mean(y))²`` with ``mean(y)`` the mean of *all* points of
    ``reference`` (not a per-time-step mean), as in the paper's Fig. 9 (R² = 0.9997 on 75050 points).

    Parameters
    ----------
    reference, prediction : array_like, same shape (any)
        Reference values ``y`` and predictions ``yhat``; finite.

    Returns
    -------
    float
        ``R² <= 1``; 1 for a perfect prediction, 0 for predicting the pooled mean, negative for
        worse. Not the square of :func:`regression_line`'s ``r`` in general.

    Raises
    ------
    ValueError
        Shape mismatch, NaN/inf, empty input, or a constant ``reference``.
    """
    y, yhat = _pair(reference, prediction)
    return _r2(y, yhat)


def r2_fluctuation(reference, prediction) -> float:
    """R² of the configuration-to-configuration fluctuation: against the pointwise mean curve.

    ``R²_fl = 1 - sum_ij (y_ij - yhat_ij)² / sum_ij (y_ij - ybar_j)²`` with ``ybar_j`` the mean over the
    curves (rows) of ``reference`` at time point ``j``. The paper's :func:`r2_score` divides by the
    spread around the single pooled mean instead, most of which is the shape of the mean curve itself:
    predicting the mean curve for every input, with no model at all, already scores ``r2_score`` ≈ 0.9
    on this problem, but ``r2_fluctuation`` = 0. This is the share of the variation between
    configurations that the prediction explains, the stricter of the two.

    Parameters
    ----------
    reference, prediction : array_like, shape (n_curves, nt)
        At least two curves; finite.

    Returns
    -------
    float
        1 for a perfect prediction, 0 for predicting ``reference``'s own pointwise mean curve.
    """
    y, yhat = _pair(reference, prediction)
    if y.ndim != 2 or y.shape[0] < 2:
        raise ValueError(f"reference must have shape (n_curves, nt) with n_curves >= 2, got {y.shape}")
    ss_tot = float(np.sum((y - y.mean(axis=0)) ** 2))
    if ss_tot == 0.0:
        raise ValueError(f"reference curves are all equal ({y.shape[0]} identical rows); R² of the fluctuation is undefined")
    return 1.0 - float(np.sum((y - yhat) ** 2)) / ss_tot


def mse(reference, prediction, *, axis=None):
    """Mean squared error ``mean((y - yhat)²)``, unit of the data squared.

    Parameters
    ----------
    reference, prediction : array_like, same shape
    axis : int or tuple of int, optional
        Axes to average over; default all points pooled. ``axis=-1`` gives one value per curve.

    Returns
    -------
    float or ndarray
    """
    y, yhat = _pair(reference, prediction)
    out = np.mean((y - yhat) ** 2, axis=axis)
    return float(out) if np.ndim(out) == 0 else out


def relative_l2(reference, prediction, *, per_curve: bool = False):
    """Relative L2 error ``||y - yhat|| / ||y||`` (Euclidean norms, dimensionless).

    Parameters
    ----------
    reference, prediction : array_like, same shape
    per_curve : bool, optional
        False (default): norms over all points pooled, one number. True: norms along the last
        axis (time), one value per curve, shape ``reference.shape[:-1]``.

    Returns
    -------
    float or ndarray

    Raises
    ------
    ValueError
        If a reference norm is zero (the relative error is undefined), or on bad input.
    """
    y, yhat = _pair(reference, prediction)
    if per_curve:
        if y.ndim < 1:
            raise ValueError(f"per_curve=True needs reference with ndim >= 1, got shape {y.shape}")
        num = np.linalg.norm(y - yhat, axis=-1)
        den = np.linalg.norm(y, axis=-1)
        if np.any(den == 0):
            k = np.argwhere(den == 0)[0]
            raise ValueError(f"reference curve at index {tuple(int(i) for i in k)} is identically zero; relative error undefined")
        return num / den
    den = float(np.linalg.norm(y))
    if den == 0.0:
        raise ValueError("reference is identically zero (||reference|| = 0); relative error undefined")
    return float(np.linalg.norm(y - yhat)) / den


def max_abs_error(reference, prediction, *, axis=None):
    """Maximum absolute error ``max |y - yhat|`` (unit of the data).

    Parameters
    ----------
    reference, prediction : array_like, same shape
    axis : int or tuple of int, optional
        Default: over all points; ``axis=-1`` gives one value per curve.
    """
    y, yhat = _pair(reference, prediction)
    out = np.max(np.abs(y - yhat), axis=axis)
    return float(out) if np.ndim(out) == 0 else out


def _weighted_mean_sq(a: np.ndarray, b: np.ndarray, w: np.ndarray | None) -> float:
    if w is None:
        return float(np.mean(a * b))
    return float(np.sum(a * b * w) / (w.sum() * (a.size // w.size)))


def error_split(reference, kl_projection, prediction, *, weights=None) -> dict:
    """Split the surrogate error into KL truncation and network regression parts.

    With ``y`` the reference curves, ``P`` their p-term KL projection
    (:meth:`cranelib.kl.KLExpansion.project`) and ``yhat`` the surrogate prediction
    (:meth:`~cranelib.kl.KLExpansion.reconstruct` of the network's ``eta``):

    * truncation: ``y`` vs ``P`` — what the truncated expansion alone loses;
    * regression: ``P`` vs ``yhat`` — what the network loses in predicting ``eta``;
    * total: ``y`` vs ``yhat``.

    Since ``y - yhat = (y - P) + (P - yhat)``,
    ``MSE_total = MSE_trunc + MSE_regr + cross`` with ``cross = 2 mean((y - P)(P - yhat))``,
    reported as ``"cross_mse"``. ``y - P`` is orthogonal to the span of the retained eigenfunctions
    *in the KL inner product* (quadrature weights ``w``), and ``P - yhat`` lies in that span when
    ``yhat`` is a KL reconstruction, so ``cross`` vanishes (to rounding) if the MSEs are computed with
    those weights (pass ``weights=kl.weights``). With the default uniform average over points it is
    only approximately zero (trapezoid weights differ at the end points), so it is reported, not
    assumed. The R² values do not add up.

    Parameters
    ----------
    reference, kl_projection, prediction : array_like, shape (Ns, nt) (or any common shape)
        Reference curves, their KL projection, and the surrogate prediction.
    weights : array_like, shape (nt,), optional
        Quadrature weights along the last axis for the MSEs (weighted mean over time, plain mean
        over curves). Default: every point counts equally. R² always pools points unweighted.

    Returns
    -------
    dict
        ``{"truncation": {"mse", "r2"}, "regression": {"mse", "r2"}, "total": {"mse", "r2"},
        "cross_mse": float}``. ``truncation.r2`` is R² of ``P`` against ``y``; ``regression.r2`` of
        ``yhat`` against ``P``; ``total.r2`` of ``yhat`` against ``y``. MSEs in unit².
    """
    y, proj = _pair(reference, kl_projection, "kl_projection")
    _, yhat = _pair(reference, prediction, "prediction")
    w = None
    if weights is not None:
        w = _as_real("weights", weights)
        if y.ndim < 1 or w.shape != (y.shape[-1],):
            raise ValueError(f"weights must have shape ({y.shape[-1] if y.ndim else 1},) matching the last axis of reference, got shape {w.shape}")
        if not np.all(w > 0):
            raise ValueError(f"weights must be > 0, got min(weights) = {float(w.min())!r}")
    d_trunc = y - proj
    d_regr = proj - yhat
    d_tot = y - yhat
    return {
        "truncation": {"mse": _weighted_mean_sq(d_trunc, d_trunc, w), "r2": _r2(y, proj)},
        "regression": {"mse": _weighted_mean_sq(d_regr, d_regr, w), "r2": _r2(proj, yhat, "kl_projection")},
        "total": {"mse": _weighted_mean_sq(d_tot, d_tot, w), "r2": _r2(y, yhat)},
        "cross_mse": 2.0 * _weighted_mean_sq(d_trunc, d_regr, w),
    }


class RegressionLine(NamedTuple):
    """Least-squares line ``prediction ≈ slope * reference + intercept`` and Pearson ``r``."""

    slope: float
    intercept: float
    r: float


def regression_line(reference, prediction) -> RegressionLine:
    """Regression of predictions on targets, as in MATLAB's ``plotregression`` (Fig. 7b–d).

    Fits ``prediction ≈ slope * reference + intercept`` by least squares over all points pooled
    and returns the correlation coefficient ``r`` ("R" in MATLAB's plots).

    Parameters
    ----------
    reference, prediction : array_like, same shape
        Targets and network outputs.

    Returns
    -------
    RegressionLine
        ``(slope, intercept, r)``; slope dimensionless, intercept in the data unit. ``r`` is NaN
        if ``prediction`` is constant (correlation undefined; the slope is then 0).

    Raises
    ------
    ValueError
        Constant ``reference`` (slope undefined), or bad input.
    """
    y, yhat = _pair(reference, prediction)
    yc = y - y.mean()
    pc = yhat - yhat.mean()
    syy = float(np.sum(yc * yc))
    if syy == 0.0:
        raise ValueError(f"reference is constant (all {y.size} points equal {float(y.flat[0])!r}); the regression slope is undefined")
    spp = float(np.sum(pc * pc))
    syp = float(np.sum(yc * pc))
    slope = syp / syy
    intercept = float(yhat.mean()) - slope * float(y.mean())
    r = float(np.clip(syp / np.sqrt(syy * spp), -1.0, 1.0)) if spp > 0.0 else float("nan")
    return RegressionLine(slope, intercept, r)


def r2_columns(reference, prediction) -> np.ndarray:
    """R² of each column (e.g. each KL coordinate) of ``prediction`` against ``reference``, shape ``(k,)``."""
    T, Y = _pair(reference, prediction)
    if T.ndim != 2 or T.shape[0] < 2:
        raise ValueError(f"reference must be 2-D with at least 2 rows, got shape {T.shape}")
    return 1 - ((T - Y) ** 2).sum(axis=0) / ((T - T.mean(axis=0)) ** 2).sum(axis=0)
