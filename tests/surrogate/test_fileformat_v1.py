"""Surrogate files written by cranelib before format version 2 (commit 79575bd, tests/data/make_surrogate_v1.py)
still load and predict as they did (to BLAS rounding on another CPU, bit for bit on one); the version-1 reader still refuses broken version-1 files."""

import os

import numpy as np
import pytest
from _npz import rewrite_npz

from cranelib.surrogate import Surrogate

DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
NAMES = ("lm-mlp", "lm-mlp-fast", "rbf")


def v1(name):
    return os.path.join(DATA, f"surrogate_v1_{name}.npz")



def assert_as_stored(actual, stored):
    """The stored predictions were computed on another CPU: BLAS picks its kernels (and with them the order of
    its sums) by CPU, so the last bits may differ there (seen: 2e-16 relative on AMD EPYC for files written on
    an Intel Xeon). Equal to 1e-12 relative of the largest value; on the writing machine they are identical."""
    np.testing.assert_allclose(actual, stored, rtol=1e-12, atol=1e-12 * float(np.max(np.abs(stored))))

@pytest.fixture(scope="module")
def expected():
    with np.load(os.path.join(DATA, "surrogate_v1_expected.npz"), allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


@pytest.mark.parametrize("name", NAMES)
def test_version_1_files_load_and_predict_as_stored(name, expected):
    with np.load(v1(name), allow_pickle=False) as f:
        assert int(f["format_version"]) == 1 and os.path.getsize(v1(name)) < 200_000
    s = Surrogate.load(v1(name))
    assert s.regressor.name == name and s.p == 2 and s.n_in == 5
    assert_as_stored(s.predict(expected["X"], warn=False), expected[f"{name}_predict"])
    assert_as_stored(s.predict_eta(expected["X"], warn=False), expected[f"{name}_predict_eta"])


@pytest.mark.parametrize("name", NAMES)
def test_version_1_file_resaved_keeps_its_predictions(name, expected, tmp_path):
    s = Surrogate.load(v1(name))
    s.save(tmp_path / "again.npz")
    s2 = Surrogate.load(tmp_path / "again.npz")
    assert_as_stored(s2.predict(expected["X"], warn=False), expected[f"{name}_predict"])
    # on one machine, the resaved file predicts bit for bit as the file it came from
    np.testing.assert_array_equal(s2.predict(expected["X"], warn=False), s.predict(expected["X"], warn=False))
    assert s2.train_time_s == s.train_time_s and (s2.split_indices is None) == (s.split_indices is None)
    assert (s.split_indices is None) == (name == "lm-mlp-fast")
    for k in ("train", "val", "test") if s.split_indices is not None else ():
        np.testing.assert_array_equal(s2.split_indices[k], s.split_indices[k])


def test_version_1_network_file_keeps_its_training_record():
    s = Surrogate.load(v1("lm-mlp"))
    assert s.best_epoch is not None and s.n_epochs >= s.best_epoch and s.trainer == "lm"
    assert s.restart_index in (0, 1) and s.restart_val_mse.shape == (2,)
    assert s.history["val_mse_orig"].shape == (s.n_epochs + 1,)
    assert set(s.best_mse()) == {"train", "val", "test"}


def test_version_1_network_file_without_regressor_key_is_lm_mlp(expected, tmp_path):
    """The oldest files (before the other regressors) have no ``regressor`` key."""
    old = rewrite_npz(v1("lm-mlp"), tmp_path / "old.npz", drop=("regressor",))
    s = Surrogate.load(old)
    assert s.regressor.name == "lm-mlp"
    assert_as_stored(s.predict(expected["X"], warn=False), expected["lm-mlp_predict"])


def test_version_1_reader_refuses_broken_network_files(tmp_path):
    cases = {
        "missing": ({}, ("kl_mean",), "missing key 'kl_mean'"),
        "missing_layer": ({}, ("bias_1",), "missing key 'bias_1'"),
        "nan": (dict(weight_1=np.full((2, 4), np.nan)), (), "'weight_1' contains NaN"),
        "shape": (dict(weight_0=np.zeros((4, 4))), (), r"'weight_0' has shape \(4, 4\), expected \(4, 5\)"),
        "hidden": (dict(hidden=np.array([4, 4])), (), r"'weight_1' has shape \(2, 4\), expected \(4, 4\)"),
        "activation": (dict(activation=np.array(7)), (), "activation code 7"),
        "ranges": (dict(x_max=np.zeros(5)), (), "invalid normalization ranges"),
        "dtype": (dict(bias_0=np.zeros(4, dtype=np.float32)), (), "'bias_0' must be float64"),
        "names": (dict(input_names=np.array(["a", "b"])), (), "'input_names' must be 5 strings"),
        "t": (dict(t=np.zeros(30)), (), "not strictly increasing"),
        "restart": (dict(restart_index=np.array(5)), (), "restart_index 5 out of range 0..1"),
        "record": (dict(n_epochs=np.array(0.5)), (), "'n_epochs' must be an integer scalar"),
        "extra_layer": (dict(weight_7=np.zeros((1, 1))), (), "unexpected layer arrays"),
    }
    for name, (changes, drop, msg) in cases.items():
        bad = rewrite_npz(v1("lm-mlp"), tmp_path / f"{name}.npz", drop=drop, **changes)
        with pytest.raises(ValueError, match="not a cranelib surrogate file: .*" + msg):
            Surrogate.load(bad)


def test_version_1_reader_refuses_broken_regressor_files(tmp_path):
    cases = {
        "regressor": (dict(regressor=np.array("svm")), (), "regressor 'svm'"),
        "domain": (dict(domain_min=np.full(5, 9.0)), (), "'domain_min' exceeds 'domain_max'"),
        "reg": ({}, ("reg_theta",), "missing key 'reg_theta'"),
    }
    for name, (changes, drop, msg) in cases.items():
        bad = rewrite_npz(v1("lm-mlp-fast"), tmp_path / f"{name}.npz", drop=drop, **changes)
        with pytest.raises(ValueError, match="not a cranelib surrogate file: .*" + msg):
            Surrogate.load(bad)
    bad = rewrite_npz(v1("rbf"), tmp_path / "split.npz", split_val=np.zeros(3))
    with pytest.raises(ValueError, match="not a cranelib surrogate file: .*'split_val' must be a 1-D integer array"):
        Surrogate.load(bad)
