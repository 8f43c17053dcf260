"""A ``gp`` surrogate saved before the shared-kernel GP (issue 21; tests/data/make_surrogate_gp_v2.py, commit
f3109d8) still loads and predicts as it did (within the rounding bound of its sums on another CPU), and keeps its predictions when saved again."""

import os

import numpy as np
import pytest

from cranelib.surrogate import Surrogate

DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
OLD = os.path.join(DATA, "surrogate_v2_gp.npz")




def rounding_bound(s, X):
    """Bounds on the rounding error of the stored predictions' (eta, curves) when recomputed on another CPU, whose
    BLAS sums in another order: ``eta_j = y_mean + y_std (k_j(x, Z) @ alpha_j)`` is a dot product of n terms, error
    at most ``gamma_n sum_i |k_ij alpha_ij|`` (``gamma_n = n eps / (1 - n eps)``; the weights alpha are large and
    of both signs, so the sum's terms far exceed it), doubled for the kernel values' own rounding; the curves
    ``[eta, 1] @ B`` add ``|eta error| @ |B|`` and their own sum's bound."""
    r = s.regressor
    Z = (np.asarray(X, dtype=np.float64) - r.x_mean) / r.x_std
    n = r.Z_train.shape[0]
    g = n * np.finfo(float).eps / (1 - n * np.finfo(float).eps)
    terms = np.column_stack([np.abs(k(Z, r.Z_train)) @ np.abs(r.alpha[:, j]) for j, k in enumerate(r._kernels)])
    e_eta = 2 * g * terms * r.y_std + 4 * np.finfo(float).eps * np.abs(r.y_mean)
    B = s._recon
    eta = s.predict_eta(X, warn=False)
    gp1 = (s.p + 1) * np.finfo(float).eps * 2
    e_curve = e_eta @ np.abs(B[: s.p]) + gp1 * (np.abs(eta) @ np.abs(B[: s.p]) + np.abs(B[s.p]))
    return e_eta, e_curve


def assert_as_stored(actual, stored, bound):
    """Equal to the stored values within the rounding bound (bit for bit on the machine that wrote them)."""
    err = np.abs(actual - stored)
    assert np.all(err <= bound), f"largest error {err.max():.3g}, {np.max(err / bound):.3g} times its rounding bound"


@pytest.fixture(scope="module")
def expected():
    with np.load(os.path.join(DATA, "surrogate_v2_gp_expected.npz"), allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def test_old_gp_file_loads_and_predicts_as_stored(expected):
    with np.load(OLD, allow_pickle=False) as f:
        assert "reg_start_code" not in f.files  # written before the start key existed
    s = Surrogate.load(OLD)
    assert s.regressor.name == "gp" and s.p == 2 and s.n_in == 5
    e_eta, e_curve = rounding_bound(s, expected["X"])
    assert_as_stored(s.predict(expected["X"], warn=False), expected["predict"], e_curve)
    assert_as_stored(s.predict_eta(expected["X"], warn=False), expected["predict_eta"], e_eta)


def test_old_gp_file_resaved_keeps_its_predictions(expected, tmp_path):
    s = Surrogate.load(OLD)
    s.save(tmp_path / "again.npz")
    s2 = Surrogate.load(tmp_path / "again.npz")
    assert_as_stored(s2.predict(expected["X"], warn=False), expected["predict"], rounding_bound(s, expected["X"])[1])
    np.testing.assert_array_equal(s2.predict(expected["X"], warn=False), s.predict(expected["X"], warn=False))
    assert s2.regressor.start == s.regressor.start == "default"
