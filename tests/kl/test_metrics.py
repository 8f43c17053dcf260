"""Tests for cranelib.kl.metrics."""

import numpy as np
import pytest

from cranelib.kl.expansion import KLExpansion
from cranelib.kl.metrics import (
    RegressionLine, error_split, max_abs_error, mse, r2_score, regression_line, relative_l2
)


def test_r2_perfect_and_mean_predictor():
    rng = np.random.default_rng(0)
    y = rng.standard_normal((50, 31))
    assert r2_score(y, y) == 1.0
    assert r2_score(y, np.full_like(y, y.mean())) == pytest.approx(0.0, abs=1e-15)
    # the per-time-step mean is a better predictor than the pooled mean: R² > 0
    assert r2_score(y + 3 * np.arange(31), np.broadcast_to((y + 3 * np.arange(31)).mean(axis=0), y.shape)) > 0.9


def test_r2_hand_computed():
    y = np.array([[1.0, 2.0], [3.0, 4.0]])  # pooled mean 2.5, SS_tot = 2.25+0.25+0.25+2.25 = 5
    yhat = np.array([[1.0, 2.5], [2.0, 4.0]])  # SS_res = 0.25 + 1 = 1.25
    assert r2_score(y, yhat) == pytest.approx(1 - 1.25 / 5)
    assert mse(y, yhat) == pytest.approx(1.25 / 4)
    np.testing.assert_allclose(mse(y, yhat, axis=-1), [0.125, 0.5])
    assert max_abs_error(y, yhat) == 1.0
    np.testing.assert_allclose(max_abs_error(y, yhat, axis=-1), [0.5, 1.0])
    assert relative_l2(y, yhat) == pytest.approx(np.sqrt(1.25 / 30))
    np.testing.assert_allclose(relative_l2(y, yhat, per_curve=True), [np.sqrt(0.25 / 5), np.sqrt(1 / 25)])


def test_regression_line():
    rng = np.random.default_rng(1)
    y = rng.standard_normal(1000)
    line = regression_line(y, 0.9 * y + 0.1)
    assert isinstance(line, RegressionLine)
    assert line.slope == pytest.approx(0.9) and line.intercept == pytest.approx(0.1) and line.r == pytest.approx(1.0)
    yhat = y + 0.5 * rng.standard_normal(1000)
    line = regression_line(y, yhat)
    slope, intercept = np.polyfit(y, yhat, 1)
    assert line.slope == pytest.approx(slope) and line.intercept == pytest.approx(intercept)
    assert line.r == pytest.approx(np.corrcoef(y, yhat)[0, 1])
    assert np.isnan(regression_line(y, np.ones_like(y)).r)


def test_error_split_with_kl():
    rng = np.random.default_rng(2)
    nt, ns, p = 80, 400, 5
    t = np.linspace(0.0, 1.0, nt)
    basis = np.array([np.sin((j + 1) * np.pi * t) for j in range(10)]).T
    x = (rng.standard_normal((ns, 10)) * 2.0 ** -np.arange(10)) @ basis.T
    kl = KLExpansion.fit(x, t)
    proj = kl.project(x, p)
    eta = kl.transform(x, p)
    pred = kl.reconstruct(eta + 0.05 * rng.standard_normal(eta.shape))  # imperfect "network"

    out = error_split(x, proj, pred)
    assert set(out) == {"truncation", "regression", "total", "cross_mse"}
    assert out["truncation"]["mse"] == pytest.approx(mse(x, proj))
    assert out["regression"]["mse"] == pytest.approx(mse(proj, pred))
    assert out["total"]["mse"] == pytest.approx(mse(x, pred))
    assert out["total"]["r2"] == pytest.approx(r2_score(x, pred))
    parts = out["truncation"]["mse"] + out["regression"]["mse"] + out["cross_mse"]
    assert out["total"]["mse"] == pytest.approx(parts, rel=1e-12)
    # unweighted: cross term small but not zero (trapezoid end weights)
    assert abs(out["cross_mse"]) < 0.05 * out["total"]["mse"]
    # weighted with the KL quadrature weights: exactly orthogonal up to rounding
    outw = error_split(x, proj, pred, weights=kl.weights)
    assert abs(outw["cross_mse"]) < 1e-12 * outw["total"]["mse"]
    assert outw["total"]["mse"] == pytest.approx(outw["truncation"]["mse"] + outw["regression"]["mse"], rel=1e-10)
    assert 0 < out["total"]["r2"] < out["truncation"]["r2"] < 1


def test_bad_input():
    y = np.ones((3, 4)) + np.arange(4)
    with pytest.raises(ValueError, match=r"prediction has shape \(3, 5\) but reference has shape \(3, 4\)"):
        r2_score(y, np.ones((3, 5)))
    nan = y.copy()
    nan[0, 0] = np.nan
    with pytest.raises(ValueError, match="prediction contains 1 NaN"):
        r2_score(y, nan)
    with pytest.raises(ValueError, match="reference contains 1 NaN"):
        mse(nan, y)
    with pytest.raises(ValueError, match=r"reference is constant \(all 5 points equal 1.0\)"):  # not np.float64(1.0)
        r2_score(np.ones(5), np.zeros(5))
    with pytest.raises(ValueError, match=r"reference is constant \(all 5 points equal 1.0\)"):
        regression_line(np.ones(5), np.arange(5.0))
    with pytest.raises(ValueError, match="reference is empty"):
        mse([], [])
    with pytest.raises(ValueError, match="identically zero"):
        relative_l2(np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match=r"reference curve at index \(1,\) is identically zero"):
        relative_l2(np.array([[1.0, 2.0], [0.0, 0.0]]), np.ones((2, 2)), per_curve=True)
    with pytest.raises(ValueError, match=r"kl_projection has shape"):
        error_split(y, y[:2], y)
    with pytest.raises(ValueError, match=r"weights must have shape \(4,\)"):
        error_split(y, y, y, weights=np.ones(3))
    with pytest.raises(ValueError, match="reference must be real"):
        mse(y + 1j, y)


# ----------------------------------------------------------------------------- fluctuation R² (issue 13)
def test_fluctuation_r2_of_the_own_mean_curve_is_zero_and_of_a_perfect_predictor_one():
    from cranelib.kl.metrics import r2_fluctuation

    rng = np.random.default_rng(5)
    t = np.linspace(0, 1, 40)
    Y = np.sin(np.pi * t) * (1 + 0.1 * rng.standard_normal((30, 1))) + 0.01 * rng.standard_normal((30, 40))
    assert r2_fluctuation(Y, np.broadcast_to(Y.mean(axis=0), Y.shape)) == pytest.approx(0.0, abs=1e-12)
    assert r2_fluctuation(Y, Y) == 1.0
    # the paper's R² of the same mean-curve "predictor" is far from 0: most spread is the mean's shape
    assert r2_score(Y, np.broadcast_to(Y.mean(axis=0), Y.shape)) > 0.5


def test_both_r2_agree_with_a_direct_numpy_computation():
    from cranelib.kl.metrics import r2_fluctuation

    rng = np.random.default_rng(9)
    Y = rng.standard_normal((7, 11)) + np.linspace(0, 3, 11)
    P = Y + 0.3 * rng.standard_normal(Y.shape)
    res = np.sum((Y - P) ** 2)
    assert r2_score(Y, P) == pytest.approx(1 - res / np.sum((Y - Y.mean()) ** 2), rel=1e-14)
    assert r2_fluctuation(Y, P) == pytest.approx(1 - res / np.sum((Y - Y.mean(axis=0)) ** 2), rel=1e-14)
    assert r2_fluctuation(Y, P) < r2_score(Y, P)
    with pytest.raises(ValueError, match="n_curves >= 2"):
        r2_fluctuation(Y[:1], P[:1])
