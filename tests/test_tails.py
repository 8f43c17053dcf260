"""Tests of the physics-scaled target (cranelib.surrogate.target), the ensemble band (cranelib.surrogate.ensemble)
and the tail study (cranelib.studies.tails)."""

import numpy as np
from _npz import rewrite_npz
import pytest

from cranelib.physics.params import INPUT_NAMES, CraneParams
from cranelib.physics.qoi import static_midspan_deflection
from cranelib.surrogate import Surrogate
from cranelib.surrogate.ensemble import Ensemble, band_scale, coverage
from cranelib.surrogate.target import StaticTarget, make_target

MEANS = np.array([4.5e4, 163.2, 97.9, 97.9, 2.0])  # the paper's mean crane configuration


def scaled_data(n, seed, nt=61, modes=1):
    """Curves ``u_static(x) (f(t) + a(x) g(t) [+ b(x) h(t)])``: the static deflection times ``modes`` modes."""
    rng = np.random.default_rng(seed)
    X = MEANS * (1.0 + 0.1 * rng.standard_normal((n, 5)))
    u = X / MEANS - 1.0
    t = np.linspace(0.0, 1.0, nt)
    a = 0.3 * u[:, 1] + 0.2 * u[:, 4] ** 2
    shape = np.sin(np.pi * t) + a[:, None] * np.sin(2 * np.pi * t)
    if modes == 2:
        shape = shape + (0.2 * u[:, 2] - 0.1 * u[:, 0] * u[:, 3])[:, None] * np.sin(3 * np.pi * t)
    return X, static_midspan_deflection(X)[:, None] * shape, t


@pytest.fixture(scope="module")
def data():
    return scaled_data(60, 1)


@pytest.fixture(scope="module")
def static_rbf(data):
    X, C, t = data
    return Surrogate.fit(X, C, t, p=1, regressor="rbf", target="static", input_names=INPUT_NAMES)


# ------------------------------------------------------------------------------ target
def test_static_target_round_trips_curves_proportional_to_the_static_deflection(data, static_rbf):
    X, C, t = data
    # one KL mode of the scaled curves holds all their variance; the interpolating RBF reproduces its rows
    assert static_rbf.target.name == "static"
    assert np.allclose(static_rbf.predict(X, warn=False), C, rtol=1e-9, atol=1e-9 * np.abs(C).max())
    ev = static_rbf.evaluate(X, C)
    assert ev["split"]["truncation"]["mse"] < 1e-20 * np.mean(C ** 2)
    # the unscaled curves need a second mode: the same fit with target "curve" cannot reproduce them
    cur = Surrogate.fit(X, C, t, p=1, regressor="rbf")
    assert not np.allclose(cur.predict(X, warn=False), C, rtol=1e-3, atol=1e-3 * np.abs(C).max())


def test_static_target_is_the_curve_fit_of_the_scaled_curves():
    X, C, t = scaled_data(60, 1, modes=2)
    s = StaticTarget().scale(X)[:, None]
    Xn = MEANS * (1.0 + 0.05 * np.random.default_rng(5).standard_normal((7, 5)))
    a = Surrogate.fit(X, C, t, p=2, regressor="rbf", target="static")
    b = Surrogate.fit(X, C / s, t, p=2, regressor="rbf", target="curve")
    assert np.array_equal(a.predict(Xn), b.predict(Xn) * a.target.scale(Xn)[:, None])
    assert np.allclose(a.target.scale(Xn), static_midspan_deflection(Xn), rtol=1e-14, atol=0)
    assert np.array_equal(a.predict_eta(Xn), b.predict_eta(Xn))
    # another girder: L and g from a CraneParams
    base = CraneParams(L=12.0)
    c = Surrogate.fit(X, C, t, p=2, regressor="rbf", target=StaticTarget(base))
    assert c.target.coefficient == pytest.approx(8.0 * a.target.coefficient, rel=1e-15)
    assert np.allclose(c.predict(Xn), a.predict(Xn), rtol=1e-9, atol=1e-12)  # the scale cancels out


def test_target_file_format_round_trip_and_older_versions(data, static_rbf, tmp_path):
    X, C, t = data
    f = tmp_path / "s.npz"
    static_rbf.save(f)
    with np.load(f) as z:
        assert int(z["format_version"]) == 3 and str(z["target"]) == "static"
        assert float(z["target_coefficient"]) == StaticTarget().coefficient
    back = Surrogate.load(f)
    assert back.target == static_rbf.target and "target='static'" in repr(back)
    assert np.array_equal(back.predict(X, warn=False), static_rbf.predict(X, warn=False))
    # a curve surrogate stores "curve"; written as version 2 (no target keys) it loads as "curve"
    cur = Surrogate.fit(X, C, t, p=2, regressor="rbf")
    g = tmp_path / "c.npz"
    cur.save(g)
    with np.load(g) as z:
        assert str(z["target"]) == "curve" and "target_coefficient" not in z.files
    v2 = rewrite_npz(g, tmp_path / "v2.npz", drop=("target",), format_version=np.array(2))
    old = Surrogate.load(v2)
    assert old.target.name == "curve" and np.array_equal(old.predict(X, warn=False), cur.predict(X, warn=False))
    # a version-2 file of a static surrogate cannot exist: dropping its keys gives the curve surrogate of the
    # scaled curves, which is what the version-2 reader was given
    bad = {"name": (dict(target=np.array("quasi")), (), "'target' = 'quasi'"),
           "coef": ({}, ("target_coefficient",), "missing key 'target_coefficient'"),
           "neg": (dict(target_coefficient=np.array(-1.0)), (), "'target_coefficient' must be positive"),
           "v3 without": ({}, ("target",), "missing key 'target'")}
    for case, (changes, drop, msg) in bad.items():
        p = rewrite_npz(f, tmp_path / f"{case}.npz", drop=drop, **changes)
        with pytest.raises(ValueError, match="not a cranelib surrogate file: .*" + msg):
            Surrogate.load(p)


def test_bad_target_options_are_one_line_errors(data):
    X, C, t = data
    with pytest.raises(ValueError, match=r"^target = 'quasi' is invalid; allowed: 'curve', 'static'"):
        Surrogate.fit(X, C, t, p=1, regressor="rbf", target="quasi")
    with pytest.raises(ValueError, match=r"^target = 'static' needs the crane's 5 input columns .* got 3"):
        Surrogate.fit(X[:, :3], C, t, p=1, regressor="rbf", target="static")
    Xneg = X.copy()
    Xneg[4, 0] = -1.0
    with pytest.raises(ValueError, match=r"^X\[4\] has EI = -1.0 N·m²; allowed range with target = 'static'"):
        Surrogate.fit(Xneg, C, t, p=1, regressor="rbf", target="static")
    with pytest.raises(ValueError, match=r"^coefficient = -2 is invalid; allowed range: 0 < coefficient"):
        StaticTarget(coefficient=-2)
    with pytest.raises(ValueError, match=r"^base = 3 is invalid"):
        make_target(StaticTarget(3))
    sur = Surrogate.fit(X, C, t, p=1, regressor="pce", regressor_options={"max_degree": 1}, target="static")
    with pytest.raises(ValueError, match=r"^target = 'static': the chaos describes the scaled curve"):
        sur.sobol_indices()


# ------------------------------------------------------------------------------ ensemble
@pytest.fixture(scope="module")
def ensemble(data):
    X, C, t = scaled_data(120, 2, modes=2)
    return Ensemble.fit(X, C, t, p=2, n_members=3, calibration=0.25, seed=3, target="static",
                        regressor="mlp-lbfgs", regressor_options=dict(hidden=(6,), max_iter=60))


def test_ensemble_band_coverage_is_what_it_reports(ensemble):
    ens = ensemble
    assert ens.n_members == 3 and ens.calibration_rows.size == 30 and ens.scale > 0
    assert ens.calibration_coverage >= 0.95  # the scale is the 95 % quantile of the calibration rows
    Xh, Ch, _ = scaled_data(40, 9, modes=2)
    mean, lo, hi = ens.predict(Xh, return_band=True, warn=False)
    m, sd = ens.mean_std(Xh, warn=False)
    members = np.stack([s.predict(Xh, warn=False) for s in ens.members])
    assert np.allclose(mean, members.mean(axis=0), rtol=1e-12, atol=1e-18)
    assert np.allclose(sd, members.std(axis=0, ddof=1), rtol=1e-9, atol=1e-18)
    assert np.allclose(hi - mean, ens.scale * 1.959963984540054 * sd, rtol=1e-12, atol=0)
    share = np.mean((Ch >= lo) & (Ch <= hi))
    assert ens.coverage(Xh, Ch) == share == coverage(Ch, lo, hi)
    assert np.array_equal(ens(Xh), mean)


def test_band_scale_hits_the_stated_level():
    rng = np.random.default_rng(0)
    mean = np.zeros((50, 40))
    spread = np.full((50, 40), 0.5)
    curves = rng.normal(0.0, 1.0, (50, 40))  # errors twice the stated spread: k close to 2
    k = band_scale(curves, mean, spread, 0.95)
    assert 1.8 < k < 2.2
    assert coverage(curves, mean - k * 1.96 * spread, mean + k * 1.96 * spread) >= 0.95
    spread[:3] = 0.0  # zero spread with nonzero error on 7.5 % of the points: cannot reach 95 %
    with pytest.raises(ValueError, match="cannot be calibrated"):
        band_scale(curves, mean, spread, 0.95)


def test_bad_ensemble_options_are_one_line_errors(data):
    X, C, t = data
    for kw, msg in ((dict(n_members=1), r"^n_members = 1 is invalid"), (dict(calibration=0.7), r"^calibration = 0.7"),
                    (dict(level=1.5), r"^level = 1.5"), (dict(kl=None), r"^kl cannot be given"),
                    (dict(calibration=0.01), r"^calibration = 0.01 of 60 rows gives 1 rows")):
        with pytest.raises(ValueError, match=msg):
            Ensemble.fit(X, C, t, p=1, regressor="rbf", **kw)
