"""The joints of the pipeline: the held-out split, scaler provenance and restart selection.

Each test is written to fail on a plausible bug that changes a published number: an off-by-one in the
hold-out, scalers fitted on all rows (leakage), keeping the worst restart, a restart record lost on save.
"""

import numpy as np
import pytest

from cranelib.physics.params import INPUT_NAMES
from cranelib.studies.reproduce import check_heldout, heldout_split
from cranelib.surrogate.surrogate import Surrogate

MEANS = np.array([4.5e4, 163.2, 97.9, 97.9, 2.0])


def make_data(n, seed, nt=61):
    rng = np.random.default_rng(seed)
    X = MEANS * (1 + 0.1 * rng.standard_normal((n, 5)))
    t = np.linspace(0, 1, nt)
    z = (X - MEANS) / (0.1 * MEANS)
    curves = (np.outer(1 + 0.3 * z[:, 0] - 0.2 * z[:, 2], np.sin(np.pi * t))
              + np.outer(0.1 * z[:, 4] + 0.05 * z[:, 1] * z[:, 3], np.sin(3 * np.pi * t)))
    return X, curves, t


@pytest.mark.parametrize("n, k, seed", [(1000, 50, 2023), (200, 20, 2023), (80, 10, 7), (23, 3, 0)])
def test_heldout_split_is_disjoint_complete_and_of_the_stated_sizes(n, k, seed):
    train, held = heldout_split(n, k, seed)
    assert len(held) == k and len(train) == n - k
    assert np.intersect1d(train, held).size == 0
    assert np.array_equal(np.union1d(train, held), np.arange(n))
    assert np.all(np.diff(train) > 0) and np.all(np.diff(held) > 0)
    again = heldout_split(n, k, seed)
    assert all(np.array_equal(a, b) for a, b in zip((train, held), again))
    assert not np.array_equal(held, heldout_split(n, k, seed + 1)[1])


def test_heldout_limit_is_checked_in_one_place():
    check_heldout(100, 80)
    for bad in (1, 81, 100):
        with pytest.raises(ValueError, match=rf"n_heldout = {bad} is invalid; allowed range: 2 <= n_heldout <= "
                                             r"n_samples - 20 = 80"):
            check_heldout(100, bad)


@pytest.fixture(scope="module")
def restarted():
    X, curves, t = make_data(120, 4)  # a data set whose extremes are not all in the training rows
    return X, curves, t, Surrogate.fit(X, curves, t, p=2, regressor="lm-mlp", regressor_options=dict(hidden=(5,), epochs=25, restarts=3), seed=11,
                                       input_names=INPUT_NAMES)


def test_scalers_are_fitted_on_exactly_the_training_rows(restarted):
    X, curves, t, sur = restarted
    rows = sur.split_indices["train"]
    assert 0 < len(rows) < len(X)
    np.testing.assert_array_equal(sur.regressor.x_scaler.data_min, X[rows].min(axis=0))
    np.testing.assert_array_equal(sur.regressor.x_scaler.data_max, X[rows].max(axis=0))
    eta = sur.kl.transform(curves, sur.p)
    np.testing.assert_array_equal(sur.regressor.eta_scaler.data_min, eta[rows].min(axis=0))
    np.testing.assert_array_equal(sur.regressor.eta_scaler.data_max, eta[rows].max(axis=0))
    # this data set is one where either scaler fitted on all rows (leakage) would differ from the right one
    for leaked, right in (((X.min(axis=0), X.max(axis=0)), (sur.regressor.x_scaler.data_min, sur.regressor.x_scaler.data_max)),
                          ((eta.min(axis=0), eta.max(axis=0)), (sur.regressor.eta_scaler.data_min, sur.regressor.eta_scaler.data_max))):
        assert sum(int(np.sum(a != b)) for a, b in zip(leaked, right)) >= 1


def test_the_kept_restart_has_the_lowest_validation_error(restarted):
    X, curves, t, sur = restarted
    v = np.asarray(sur.restart_val_mse)
    assert v.shape == (3,) and np.unique(v).size == 3  # three different runs
    assert sur.restart_index == int(np.argmin(v)) != 0  # (not the first: a "keep restart 0" bug shows too)
    # recompute the kept run's validation MSE (eta units) from its weights, independently of the trainer
    val = sur.split_indices["val"]
    eta = sur.kl.transform(curves[val], sur.p)
    assert np.mean((sur.predict_eta(X[val]) - eta) ** 2) == pytest.approx(v[sur.restart_index], rel=1e-9)


def test_restart_record_survives_save_and_load(restarted, tmp_path):
    X, curves, t, sur = restarted
    sur.save(tmp_path / "s.npz")
    s2 = Surrogate.load(tmp_path / "s.npz")
    assert s2.restart_index == sur.restart_index
    np.testing.assert_array_equal(s2.restart_val_mse, sur.restart_val_mse)
    assert s2.input_names == INPUT_NAMES
