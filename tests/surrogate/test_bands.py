"""The band of a prediction (issue 19): the ensemble's file (save/load), the GP's posterior band through the KL
basis, and the one band API they share (cranelib.surrogate.band, Ensemble, Surrogate.predict(return_band=True))."""

import os

import numpy as np
import pytest
from _npz import rewrite_npz
from test_tails import scaled_data

from cranelib.surrogate import Ensemble, FormatError, Surrogate
from cranelib.surrogate.band import band_level, band_scale, coverage
from cranelib.surrogate.fileformat import ENSEMBLE_FORMAT_ID, ENSEMBLE_FORMAT_VERSION


@pytest.fixture(scope="module")
def ens():
    X, C, t = scaled_data(120, 2, modes=2)
    return Ensemble.fit(X, C, t, p=2, n_members=3, calibration=0.25, seed=3, kl={"target": "static"},
                        regressor="mlp-lbfgs", regressor_options=dict(hidden=(6,), max_iter=60))


@pytest.fixture(scope="module")
def fresh():
    return scaled_data(40, 9, modes=2)[:2]


@pytest.fixture(scope="module")
def saved(ens, tmp_path_factory):
    path = tmp_path_factory.mktemp("ens") / "ens.npz"
    ens.save(path)
    return path


# ------------------------------------------------------------------------------ the ensemble's file
def test_ensemble_round_trip_is_bit_identical(ens, saved, fresh):
    Xh, Ch = fresh
    back = Ensemble.load(saved)
    assert back.n_members == 3 and back.scale == ens.scale and back.level == ens.level
    assert np.array_equal(back.calibration_rows, ens.calibration_rows)
    assert back.calibration_coverage == ens.calibration_coverage
    assert [m.target.name for m in back.members] == ["static"] * 3
    for a, b in zip(ens.predict(Xh, return_band=True, warn=False), back.predict(Xh, return_band=True, warn=False)):
        assert np.array_equal(a, b)
    assert np.array_equal(ens.predict(Xh[0], warn=False), back.predict(Xh[0], warn=False))
    assert back.coverage(Xh, Ch) == ens.coverage(Xh, Ch)
    with np.load(saved, allow_pickle=False) as f:
        assert str(f["format"]) == ENSEMBLE_FORMAT_ID and int(f["format_version"]) == ENSEMBLE_FORMAT_VERSION
        assert {"member0_kl_mean", "member2_reg_x_mean", "scale", "level", "calibration_rows"} <= set(f.files)


def test_ensemble_save_refuses_to_replace_a_file_unless_asked(ens, saved, tmp_path):
    before = saved.read_bytes()
    with pytest.raises(FileExistsError, match="already exists; refusing to overwrite it"):
        ens.save(saved)
    assert saved.read_bytes() == before
    path = tmp_path / "e.npz"
    path.write_text("old")
    ens.save(path, overwrite=True)
    assert np.array_equal(Ensemble.load(path).predict(ens.members[0].domain[0], warn=False),
                          ens.predict(ens.members[0].domain[0], warn=False))
    assert sorted(os.listdir(tmp_path)) == ["e.npz"]  # no temporary left beside it


def test_ensemble_load_refuses_broken_files_with_one_line(saved, tmp_path):
    raw = saved.read_bytes()
    trunc = tmp_path / "trunc.npz"
    trunc.write_bytes(raw[: len(raw) // 2])
    cases = {
        "version": (dict(format_version=np.array(2)), (), "format_version 2, this cranelib reads version 1"),
        "id": (dict(format=np.array("cranelib-surrogate")), (), "a single surrogate: read it with Surrogate.load"),
        "scale": (dict(scale=np.array(-1.0)), (), r"inconsistent ensemble \(scale = -1.0 is invalid"),
        "level": (dict(level=np.array(np.nan)), (), "'level' contains NaN or inf"),
        "count": (dict(n_members=np.array(4)), (), "member 3 of 4 is missing"),
        "fewer": (dict(n_members=np.array(2)), (), "unexpected key 'member2_"),
        "member": ({}, ("member1_kl_mean",), "member 1: missing key 'kl_mean'"),
        "member_shape": (dict(member0_reg_x_mean=np.zeros(3)), (), r"member 0: 'reg_x_std' has shape \(5,\), expected \(3,\)"),
        "rows": (dict(calibration_rows=np.zeros(3)), (), "'calibration_rows' must be a 1-D integer array"),
    }
    for name, (changes, drop, msg) in cases.items():
        bad = rewrite_npz(saved, tmp_path / f"{name}.npz", drop=drop, **changes)
        with pytest.raises(FormatError, match=f"^not a cranelib ensemble file: '.*{name}.npz': .*{msg}") as e:
            Ensemble.load(bad)
        assert "\n" not in str(e.value)
    with pytest.raises(FormatError, match=r"^not a cranelib ensemble file: .*truncated or corrupted archive"):
        Ensemble.load(trunc)
    with pytest.raises(FileNotFoundError, match="ensemble file .* does not exist"):
        Ensemble.load(tmp_path / "nope.npz")
    single = tmp_path / "single.npz"
    Ensemble.load(saved).members[0].save(single)
    with pytest.raises(FormatError, match="format id 'cranelib-surrogate', expected 'cranelib-ensemble'"):
        Ensemble.load(single)


# ------------------------------------------------------------------------------ the GP's band
@pytest.fixture(scope="module")
def gp_data():
    X, C, t = scaled_data(90, 4, modes=2)
    Xc, Cc, _ = scaled_data(40, 5, modes=2)
    Xh, Ch, _ = scaled_data(60, 6, modes=2)
    return (X, C, t), (Xc, Cc), (Xh, Ch)


@pytest.fixture(scope="module")
def gp(gp_data):
    (X, C, t), _, _ = gp_data
    # a short hyper-parameter search on few rows: the posterior is not exact, so its band is not degenerate
    return Surrogate.fit(X, C, t, p=2, regressor="gp", kl={"target": "static"},
                         regressor_options=dict(hyper_rows=30, n_restarts_optimizer=0, max_iter=15))


def test_gp_coordinate_std_is_scikit_learns_posterior(gp, gp_data):
    from sklearn.gaussian_process import GaussianProcessRegressor

    from cranelib.surrogate.regressors.gp import _kernel

    reg, (Xh, _) = gp.regressor, gp_data[2]
    sd = reg.predict_std(Xh)
    assert sd.shape == (60, 2) and np.all(sd > 0)
    Zh = (Xh - reg.x_mean) / reg.x_std
    for j in range(2):
        k = _kernel(5, reg.nu, reg.length_scale_bounds, reg.noise_bounds).clone_with_theta(reg.thetas[j])
        g = GaussianProcessRegressor(k, optimizer=None, alpha=0.0).fit(reg.Z_train, np.zeros(len(reg.Z_train)))
        np.testing.assert_allclose(sd[:, j], g.predict(Zh, return_std=True)[1] * reg.y_std[j], rtol=1e-3)
    np.testing.assert_allclose(reg.predict_std(Xh, chunk=7), sd, rtol=1e-3)  # to the digits the subtraction keeps
    noise = np.exp(reg.thetas[:, -1])
    assert np.all(sd >= np.sqrt(noise) * reg.y_std)


def test_gp_curve_band_is_the_coordinates_std_through_the_basis(gp, gp_data):
    Xh = gp_data[2][0]
    mean, lo, hi = gp.predict(Xh, return_band=True, warn=False)
    assert np.array_equal(mean, gp.predict(Xh, warn=False))
    B = gp.reconstruction_matrix()[: gp.p]
    s = gp.target.scale(Xh)[:, None]
    sd = s * np.sqrt((gp.regressor.predict_std(Xh) ** 2) @ (B ** 2))
    np.testing.assert_allclose(gp.predict_std(Xh), sd, rtol=1e-12)
    tol = 1e-14 * np.abs(mean).max()  # rounding of mean ± half
    np.testing.assert_allclose(hi - mean, 1.959963984540054 * sd, rtol=1e-12, atol=tol)
    np.testing.assert_allclose(mean - lo, hi - mean, rtol=1e-12, atol=tol)
    m1, lo1, hi1 = gp.predict(Xh[3], return_band=True, warn=False)
    assert m1.shape == lo1.shape == (mean.shape[1],)
    np.testing.assert_allclose(hi1 - m1, hi[3] - mean[3], rtol=1e-3, atol=tol)  # one row: other BLAS blocking
    _, lo9, hi9 = gp.predict(Xh, return_band=True, level=0.5, warn=False)  # uncalibrated: any level
    pos = sd > 0  # (the curves are pinned at t = 0: no spread there)
    assert pos.mean() > 0.9 and np.all((hi9 - lo9)[pos] < (hi - lo)[pos])


def test_gp_band_calibrated_on_unseen_rows_and_measured_on_others(gp_data, tmp_path):
    (X, C, t), (Xc, Cc), (Xh, Ch) = gp_data
    sur = Surrogate.fit(X, C, t, p=2, regressor="gp", kl={"target": "static"},
                        regressor_options=dict(hyper_rows=30, n_restarts_optimizer=0, max_iter=15))
    raw = sur.coverage(Xh, Ch)
    cal = sur.calibrate_band(Xc, Cc)
    assert sur.band_level == 0.95 and cal >= 0.95
    assert sur.band_scale == band_scale(Cc, sur.predict(Xc, warn=False), sur.predict_std(Xc), 0.95)
    measured = sur.coverage(Xh, Ch)
    mean, lo, hi = sur.predict(Xh, return_band=True, warn=False)
    assert measured == coverage(Ch, lo, hi)
    assert (measured > raw) == (sur.band_scale > 1)
    with pytest.raises(ValueError, match=r"^level = 0.9 is invalid: the band scale was calibrated at level 0.95"):
        sur.predict(Xh, return_band=True, level=0.9)
    assert sur.predict(Xh, return_band=True, level=0.95, warn=False)[2].shape == Ch.shape
    # the calibration is kept in the file; the band comes back bit-identical
    sur.save(tmp_path / "gp.npz")
    back = Surrogate.load(tmp_path / "gp.npz")
    assert (back.band_scale, back.band_level) == (sur.band_scale, sur.band_level)
    for a, b in zip(sur.predict(Xh, return_band=True, warn=False), back.predict(Xh, return_band=True, warn=False)):
        assert np.array_equal(a, b)


def test_one_band_api_and_its_one_line_errors(ens, gp, fresh, gp_data):
    Xh = fresh[0]
    X, C, t = gp_data[0]
    rbf = Surrogate.fit(X, C, t, p=2, regressor="rbf")
    with pytest.raises(ValueError, match=r"^return_band=True is invalid for regressor = 'rbf': it states no "
                                         r"uncertainty .* allowed: regressor 'gp'"):
        rbf.predict(Xh, return_band=True)
    with pytest.raises(ValueError, match="^predict_std is invalid for regressor = 'rbf'"):  # the call made, named
        rbf.predict_std(Xh)
    with pytest.raises(ValueError, match="^calibrate_band is invalid for regressor = 'rbf'"):
        rbf.calibrate_band(Xh, fresh[1])
    for model in (ens, gp):
        with pytest.raises(ValueError, match="^level is given without return_band=True"):
            model.predict(Xh, level=0.9)
        with pytest.raises(ValueError, match=r"^level = 1.5 is invalid; allowed range: 0.0 < level < 1.0"):
            model.predict(Xh, return_band=True, level=1.5)
    with pytest.raises(ValueError, match="^level = 0.8 is invalid: the band scale was calibrated at level 0.95"):
        ens.predict(Xh, return_band=True, level=0.8)
    for model in (ens, gp):  # one API: predict_std is the band's sigma before the scale
        m, lo, hi = model.predict(Xh, return_band=True, warn=False)
        k = model.scale if model is ens else model.band_scale
        np.testing.assert_allclose(hi - m, k * 1.959963984540054 * model.predict_std(Xh), rtol=1e-9,
                                   atol=1e-14 * np.abs(m).max())
    assert band_level(None, None) == 0.95 and band_level(0.9, None) == 0.9 and band_level(None, 0.8) == 0.8
