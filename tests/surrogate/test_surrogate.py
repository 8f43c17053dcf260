"""Tests of cranelib.surrogate.surrogate: fit / predict / evaluate, persistence and its validation."""

import os
import zipfile

import numpy as np
from _npz import rewrite_npz
import pytest

from cranelib.kl.expansion import KLExpansion
from cranelib.physics.params import INPUT_NAMES
from cranelib.nn.training import split_sizes as _split_sizes
from cranelib.surrogate.regressors import LMMLPRegressor
from cranelib.kl import TruncatedKL
from cranelib.surrogate import Surrogate
from cranelib.surrogate.fileformat import FORMAT_ID, FORMAT_VERSION

MEANS = np.array([4.5e4, 163.2, 97.9, 97.9, 2.0])  # the paper's mean crane configuration


def make_data(n, seed, nt=101):
    """Curves a(x) sin(t) + b(x) cos(2t) with smooth a, b of the 5 (physically scaled) inputs."""
    rng = np.random.default_rng(seed)
    X = MEANS * (1.0 + 0.1 * rng.standard_normal((n, 5)))
    u = X / MEANS - 1.0
    a = 1.0 + 2.0 * u[:, 0] + u[:, 1] - 3.0 * u[:, 2] * u[:, 3] + 0.5 * u[:, 4]
    b = np.sin(5.0 * u[:, 4]) + 4.0 * u[:, 0] ** 2 - u[:, 3]
    t = np.linspace(0.0, 2.0 * np.pi, nt)
    curves = a[:, None] * np.sin(t) + b[:, None] * np.cos(2.0 * t)
    return X, curves, t


@pytest.fixture(scope="module")
def data():
    return make_data(200, 0)


@pytest.fixture(scope="module")
def sur(data):
    X, curves, t = data
    return Surrogate.fit(X, curves, t, p=2, regressor="lm-mlp", regressor_options=dict(hidden=(8, 8), epochs=200), seed=7, input_names=INPUT_NAMES)


# ------------------------------------------------------------------------------ fit / predict
def test_fit_records_training_and_split(sur):
    assert sur.p == 2 and sur.regressor.net.layer_sizes == (5, 8, 8, 2)
    assert sur.input_names == ("EI", "m_b", "m_c", "m_p", "l")
    idx = sur.split_indices
    assert [len(idx[k]) for k in ("train", "val", "test")] == [160, 20, 20]
    assert np.array_equal(np.sort(np.concatenate(list(idx.values()))), np.arange(200))
    assert 0 <= sur.best_epoch <= sur.n_epochs <= 200
    assert sur.stop_reason in ("validation", "epochs", "min_grad", "mu_max", "goal")
    for key in ("train_mse", "val_mse", "test_mse", "mu", "train_mse_orig"):
        assert sur.history[key].shape == (sur.n_epochs + 1,)
    assert sur.train_time_s > 0
    mse = sur.best_mse()
    assert set(mse) == {"train", "val", "test"} and all(v < 1e-3 for v in mse.values())
    assert sur.best_mse("normalized")["val"] == sur.history["val_mse"][sur.best_epoch]
    assert isinstance(sur.kl, KLExpansion)


def test_split_sizes_match_matlab_dividerand():
    assert _split_sizes(950, (0.8, 0.1, 0.1)) == (760, 95, 95)
    assert _split_sizes(1000, (0.7, 0.15, 0.15)) == (700, 150, 150)
    assert _split_sizes(10, (1.0, 0.0, 0.0)) == (10, 0, 0)
    with pytest.raises(ValueError, match="split"):
        _split_sizes(10, (0.5, 0.2, 0.2))
    with pytest.raises(ValueError, match="split"):
        _split_sizes(10, (0.05, 0.5, 0.45))


def test_predicts_unseen_configurations_accurately(sur):
    Xn, Cn, _ = make_data(50, 99)
    pred = sur.predict(Xn)
    assert pred.shape == Cn.shape
    ev = sur.evaluate(Xn, Cn)
    # the data have KL rank 2 = p, so the KL part is exact and all error is the network's
    assert ev["r2"] > 0.999
    assert ev["split"]["truncation"]["mse"] < 1e-20
    assert ev["split"]["regression"]["mse"] == pytest.approx(ev["mse"], rel=1e-6)
    assert set(ev) >= {"r2", "mse", "relative_l2", "max_abs_error", "split", "eta_mse", "eta_r2"}
    assert ev["relative_l2"] < 0.05 and ev["max_abs_error"] < 0.2


def test_predict_is_kl_reconstruction_of_predicted_eta(sur):
    Xn, _, _ = make_data(30, 5)
    eta = sur.predict_eta(Xn)
    assert eta.shape == (30, 2)
    np.testing.assert_allclose(sur.predict(Xn), sur.kl.reconstruct(eta), rtol=1e-12, atol=1e-12)
    # single configuration
    np.testing.assert_array_equal(sur.predict(Xn[3]), sur.predict(Xn[3:4])[0])
    assert sur.predict_eta(Xn[3]).shape == (2,)
    # the cached numpy path equals the torch network
    reg = sur.regressor
    xn = reg.x_scaler.transform(Xn)
    ref = reg.eta_scaler.inverse_transform(reg.net.forward_numpy(reg.theta, xn))
    np.testing.assert_allclose(eta, ref, rtol=1e-12, atol=1e-12)


def test_seed_reproduces_fit_exactly(data):
    X, curves, t = data
    a = Surrogate.fit(X[:80], curves[:80], t, p=2, regressor="lm-mlp", regressor_options=dict(hidden=(4,), epochs=5), seed=1)
    b = Surrogate.fit(X[:80], curves[:80], t, p=2, regressor="lm-mlp", regressor_options=dict(hidden=(4,), epochs=5), seed=1)
    c = Surrogate.fit(X[:80], curves[:80], t, p=2, regressor="lm-mlp", regressor_options=dict(hidden=(4,), epochs=5), seed=2)
    np.testing.assert_array_equal(a.regressor.theta, b.regressor.theta)
    np.testing.assert_array_equal(a.split_indices["val"], b.split_indices["val"])
    assert not np.array_equal(a.regressor.theta, c.regressor.theta)
    assert not np.array_equal(a.split_indices["val"], c.split_indices["val"])


def test_adam_trainer_and_options(data):
    X, curves, t = data
    s = Surrogate.fit(X, curves, t, p=2, regressor="lm-mlp",
                      regressor_options=dict(hidden=(4,), trainer="adam", epochs=20, lr=0.01, activation="tanh"))
    assert s.trainer == "adam" and s.n_epochs <= 20 and s.regressor.net.activation == "tanh"
    assert "mu" not in s.history


def test_fit_input_validation(data):
    X, curves, t = data
    with pytest.raises(ValueError, match="curves has 199 rows but X has 200"):
        Surrogate.fit(X, curves[:199], t)
    bad = X.copy()
    bad[5, 2] = np.nan
    with pytest.raises(ValueError, match="X contains a non-finite value"):
        Surrogate.fit(bad, curves, t)
    with pytest.raises(ValueError, match=r"p = 3 is out of range; allowed range: 1 <= p <= KL rank = 2"):
        Surrogate.fit(X, curves, t, p=3)
    const = X.copy()
    const[:, 4] = 2.0
    with pytest.raises(ValueError, match="column 4 of X .* is constant"):
        Surrogate.fit(const, curves, t, p=2, regressor="lm-mlp", regressor_options=dict(epochs=1))
    with pytest.raises(ValueError, match="trainer = 'sgd'"):
        Surrogate.fit(X, curves, t, p=2, regressor="lm-mlp", regressor_options=dict(trainer="sgd"))
    with pytest.raises(ValueError, match="split"):
        Surrogate.fit(X, curves, t, p=2, split=(0.9, 0.2, 0.1))
    with pytest.raises(ValueError, match="X must be 2-D"):
        Surrogate.fit(X[:, 0], curves, t)


def test_predict_input_validation(sur):
    with pytest.raises(ValueError, match=r"X must have shape \(n, 5\)"):
        sur.predict(np.zeros((3, 4)))
    x = MEANS.copy()[None, :]
    x[0, 1] = np.inf
    with pytest.raises(ValueError, match="non-finite value at row 0, column 1"):
        sur.predict(x)
    with pytest.raises(ValueError, match="curves has 2 rows but X has 3"):
        sur.evaluate(np.tile(MEANS, (3, 1)), np.zeros((2, sur.nt)))
    x = np.tile(MEANS, (2, 1))
    x[1, 0] = -4.5e4  # a negative stiffness: refused for a crane's inputs (it was extrapolated, with a warning)
    with pytest.raises(ValueError, match=r"X row 1: EI = -45000.0 N·m² is invalid; allowed range: EI > 0"):
        sur.predict(x)
    with pytest.raises(ValueError, match=r"row 1: EI = -45000.0"):
        sur.predict_eta(x)


# ------------------------------------------------------------------------------ persistence
def test_save_load_round_trip_is_bit_exact(sur, tmp_path):
    path = tmp_path / "s.npz"
    sur.save(path)
    s2 = Surrogate.load(path)
    Xn, Cn, _ = make_data(40, 3)
    np.testing.assert_array_equal(s2.predict(Xn), sur.predict(Xn))
    np.testing.assert_array_equal(s2.predict_eta(Xn), sur.predict_eta(Xn))
    np.testing.assert_array_equal(s2.regressor.theta, sur.regressor.theta)
    assert s2.regressor.net == sur.regressor.net and s2.input_names == sur.input_names
    assert s2.best_epoch == sur.best_epoch and s2.n_epochs == sur.n_epochs and s2.stop_reason == sur.stop_reason
    for k in sur.history:
        np.testing.assert_array_equal(s2.history[k], sur.history[k])
    for k in ("train", "val", "test"):
        np.testing.assert_array_equal(s2.split_indices[k], sur.split_indices[k])
    assert s2.best_mse() == sur.best_mse()
    assert isinstance(s2.kl, TruncatedKL)
    assert s2.kl.err(2) == pytest.approx(sur.kl.err(2), abs=1e-15)
    np.testing.assert_allclose(s2.kl.project(Cn, 2), sur.kl.project(Cn, 2), rtol=1e-12, atol=1e-13)
    ev1, ev2 = sur.evaluate(Xn, Cn), s2.evaluate(Xn, Cn)
    assert ev1["r2"] == ev2["r2"]
    # only plain arrays inside, readable without pickle
    with np.load(path, allow_pickle=False) as f:
        assert str(f["format"]) == FORMAT_ID and int(f["format_version"]) == FORMAT_VERSION
        assert f["kl_eigenfunctions"].shape == (sur.nt, 2)
        assert all(f[k].dtype != object for k in f.files)


def test_save_refuses_to_overwrite(sur, tmp_path):
    path = tmp_path / "model"  # used as given, no suffix appended
    sur.save(path)
    assert path.exists() and not (tmp_path / "model.npz").exists()
    before = path.read_bytes()
    with pytest.raises(FileExistsError, match="model.*already exists.*overwrite=True"):
        sur.save(path)
    assert path.read_bytes() == before
    sur.save(path, overwrite=True)
    Surrogate.load(path)
    assert [p.name for p in tmp_path.iterdir()] == ["model"]  # no temporary files left behind


_rewrite = rewrite_npz


@pytest.fixture()
def saved(sur, tmp_path):
    path = tmp_path / "good.npz"
    sur.save(path)
    return path


def test_load_rejects_truncated_file(saved, tmp_path):
    raw = saved.read_bytes()
    for cut in (len(raw) // 2, len(raw) - 30, 100):
        bad = tmp_path / f"trunc{cut}.npz"
        bad.write_bytes(raw[:cut])
        with pytest.raises(ValueError, match="not a cranelib surrogate file"):
            Surrogate.load(bad)


def test_load_rejects_corrupted_member(saved, tmp_path):
    raw = bytearray(saved.read_bytes())
    with zipfile.ZipFile(saved) as z:
        info = z.getinfo("reg_theta.npy")
    start = info.header_offset + 30 + len(info.filename) + 200  # inside the member's data
    raw[start:start + 16] = b"\xff" * 16
    bad = tmp_path / "corrupt.npz"
    bad.write_bytes(bytes(raw))
    with pytest.raises(ValueError, match="not a cranelib surrogate file"):
        Surrogate.load(bad)


def test_load_rejects_random_bytes_and_other_formats(tmp_path):
    rnd = tmp_path / "random.npz"
    rnd.write_bytes(np.random.default_rng(0).bytes(4096))
    with pytest.raises(ValueError, match="not a cranelib surrogate file"):
        Surrogate.load(rnd)
    npy = tmp_path / "plain.npy"
    np.save(npy, np.zeros(3))
    with pytest.raises(ValueError, match="not a cranelib surrogate file.*not an npz"):
        Surrogate.load(npy)
    pick = tmp_path / "pickled.npz"
    np.savez(pick, format=np.array([{"a": 1}], dtype=object))
    raw = tmp_path / "raw.pkl"
    raw.write_bytes(__import__("pickle").dumps({"format": 1}))
    for f in (pick, raw):
        with pytest.raises(ValueError, match="not a cranelib surrogate file.*holds pickled Python objects, which "
                                             "cranelib never loads") as e:
            Surrogate.load(f)
        assert "unsafely" not in str(e.value) and "allow_pickle" not in str(e.value)  # no advice to unpickle
    empty = tmp_path / "empty.npz"
    np.savez(empty, x=np.zeros(2))
    with pytest.raises(ValueError, match="not a cranelib surrogate file.*missing key 'format'"):
        Surrogate.load(empty)


def test_load_rejects_nonexistent(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        Surrogate.load(tmp_path / "nope.npz")


def test_load_rejects_wrong_version_id_and_missing_keys(saved, tmp_path):
    cases = {
        "version": (dict(format_version=np.array(FORMAT_VERSION + 1)), (), f"format_version {FORMAT_VERSION + 1}"),
        "id": (dict(format=np.array("something-else")), (), "format id 'something-else'"),
        "missing": ({}, ("kl_mean",), "missing key 'kl_mean'"),
        "missing_weights": ({}, ("reg_theta",), "missing key 'reg_theta'"),
        "nan": (dict(reg_theta=np.full(138, np.nan)), (), "'reg_theta' contains NaN"),
        "shape": (dict(reg_theta=np.zeros(5)), (), r"'reg_theta' has shape \(5,\), expected \(138,\)"),
        "eigfun": (dict(kl_eigenfunctions=np.zeros((101, 3))), (), "'kl_eigenfunctions' has shape"),
        "hidden": (dict(reg_hidden=np.array([8, 8, 8])), (), r"'reg_theta' has shape \(138,\), expected \(210,\)"),
        "activation": (dict(reg_activation=np.array("relu")), (), "'reg_activation' = 'relu', allowed"),
        "ranges": (dict(reg_x_max=np.zeros(5)), (), "invalid normalization ranges"),
        "dtype": (dict(reg_x_min=np.zeros(5, dtype=np.float32)), (), "'reg_x_min' must be float64"),
        "restart": (dict(restart_index=np.array(5)), (), "restart_index 5 out of range 0..0"),
        "names": (dict(input_names=np.array(["a", "b"])), (), "'input_names' must be 5 strings"),
        "t": (dict(t=np.zeros(101)), (), "not strictly increasing"),
    }
    for name, (changes, drop, msg) in cases.items():
        bad = _rewrite(saved, tmp_path / f"{name}.npz", drop=drop, **changes)
        with pytest.raises(ValueError, match="not a cranelib surrogate file: .*" + msg):
            Surrogate.load(bad)


def test_loaded_file_size_and_keys(saved):
    with np.load(saved, allow_pickle=False) as f:
        keys = set(f.files)
    required = {"format", "format_version", "regressor", "n_in", "p", "input_names", "domain_min", "domain_max",
                "reg_hidden", "reg_activation", "reg_theta", "reg_x_min", "reg_x_max", "reg_eta_min", "reg_eta_max",
                "t", "kl_weights", "kl_mean", "kl_eigenvalues", "kl_eigenfunctions", "kl_rank", "best_epoch",
                "n_epochs", "history_val_mse_orig", "split_train", "restart_index"}
    assert required <= keys
    assert os.path.getsize(saved) < 200_000


def test_parallel_restarts_give_the_same_surrogate():
    """Restarts trained in worker processes give bit-identical weights and the same choice."""
    rng = np.random.default_rng(11)
    X = rng.uniform(0.5, 1.5, size=(80, 5))
    t = np.linspace(0.0, 1.0, 40)
    curves = np.outer(X[:, 0] ** 2, np.sin(3 * t)) + np.outer(X[:, 1] * X[:, 2], np.cos(2 * t))
    kw = dict(hidden=(6,), restarts=3, epochs=15)
    a = Surrogate.fit(X, curves, t, p=2, regressor=LMMLPRegressor(n_jobs=1, **kw), seed=4)
    b = Surrogate.fit(X, curves, t, p=2, regressor=LMMLPRegressor(n_jobs=2, **kw), seed=4)
    assert a.restart_index == b.restart_index
    assert np.array_equal(a.restart_val_mse, b.restart_val_mse)
    assert np.array_equal(a.regressor.theta, b.regressor.theta)
    with pytest.raises(ValueError, match="n_jobs"):
        Surrogate.fit(X, curves, t, p=2, regressor="lm-mlp", regressor_options=dict(n_jobs=0, **kw))


# ------------------------------------------------------------------ the KL choices in one record (issue 30)
def test_fit_takes_its_kl_choices_in_one_record():
    import inspect

    from cranelib.surrogate import Ensemble, KLOptions

    assert len(inspect.signature(Surrogate.fit).parameters) <= 10
    X, C, t = make_data(40, 3, nt=31)
    a = Surrogate.fit(X, C, t, p=2, regressor="rbf", kl={"target": "static", "weights": "none"},
                         input_names=INPUT_NAMES)
    b = Surrogate.fit(X, C, t, p=2, regressor="rbf", kl=KLOptions(target="static", weights="none"),
                         input_names=INPUT_NAMES)
    assert a.target.name == b.target.name == "static"
    np.testing.assert_array_equal(a.predict(X, warn=False), b.predict(X, warn=False))
    shared = KLExpansion.fit(C, t)
    c, d = (Surrogate.fit(X, C, t, p=2, regressor="rbf", kl=k) for k in (shared, {"fitted": shared}))
    assert c.kl is d.kl is shared
    with pytest.raises(ValueError, match=r"^kl has unknown key 'target_name'; allowed: target, weights, fitted$"):
        Surrogate.fit(X, C, t, p=2, regressor="rbf", kl={"target_name": "static"})
    with pytest.raises(ValueError, match=r"^kl = 'static' is invalid; allowed: None, a KLOptions"):
        Surrogate.fit(X, C, t, p=2, regressor="rbf", kl="static")
    with pytest.raises(ValueError, match=r"^target = 'quasi' is invalid"):
        KLOptions(target="quasi")
    with pytest.raises(ValueError, match=r"^kl = a KLExpansion that was not fitted on these curves"):
        Surrogate.fit(X, C, t, p=2, regressor="rbf", kl=KLExpansion.fit(C[:-1], t))
    with pytest.raises(ValueError, match=r"^kl fitted cannot be given to Ensemble.fit"):
        Ensemble.fit(X, C, t, 2, n_members=2, regressor="rbf", kl={"fitted": shared})
