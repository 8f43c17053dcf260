"""Tests of the physics-scaled target (cranelib.surrogate.target), the ensemble band (cranelib.surrogate.ensemble)
and the tail study (cranelib.studies.tails)."""

import numpy as np
from _npz import rewrite_npz
import pytest

from cranelib.kl.expansion import KLExpansion
from cranelib.physics.params import INPUT_NAMES, CraneParams
from cranelib.physics.qoi import static_midspan_deflection
from cranelib.surrogate import Surrogate
from cranelib.surrogate.ensemble import Ensemble, band_scale, coverage
from cranelib.surrogate.target import StaticTarget, make_target
from cranelib.studies.tails.study import _fit, _peak_band_coverage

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
    return Surrogate.fit(X, C, t, p=1, regressor="rbf", kl={"target": "static"}, input_names=INPUT_NAMES)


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
    a = Surrogate.fit(X, C, t, p=2, regressor="rbf", kl={"target": "static"})
    b = Surrogate.fit(X, C / s, t, p=2, regressor="rbf", kl={"target": "curve"})
    assert np.array_equal(a.predict(Xn), b.predict(Xn) * a.target.scale(Xn)[:, None])
    assert np.allclose(a.target.scale(Xn), static_midspan_deflection(Xn), rtol=1e-14, atol=0)
    assert np.array_equal(a.predict_eta(Xn), b.predict_eta(Xn))
    # another girder: L and g from a CraneParams
    base = CraneParams(L=12.0)
    c = Surrogate.fit(X, C, t, p=2, regressor="rbf", kl={"target": StaticTarget(base)})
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
        Surrogate.fit(X, C, t, p=1, regressor="rbf", kl={"target": "quasi"})
    with pytest.raises(ValueError, match=r"^target = 'static' needs the crane's 5 input columns .* got 3"):
        Surrogate.fit(X[:, :3], C, t, p=1, regressor="rbf", kl={"target": "static"})
    Xneg = X.copy()
    Xneg[4, 0] = -1.0
    with pytest.raises(ValueError, match=r"^X\[4\] has EI = -1.0 N·m²; allowed range with target = 'static'"):
        Surrogate.fit(Xneg, C, t, p=1, regressor="rbf", kl={"target": "static"})
    with pytest.raises(ValueError, match=r"^coefficient = -2 is invalid; allowed range: 0 < coefficient"):
        StaticTarget(coefficient=-2)
    with pytest.raises(ValueError, match=r"^base = 3 is invalid"):
        make_target(StaticTarget(3))
    sur = Surrogate.fit(X, C, t, p=1, regressor="pce", regressor_options={"max_degree": 1}, kl={"target": "static"})
    with pytest.raises(ValueError, match=r"^target = 'static': the chaos describes the scaled curve"):
        sur.sobol_indices()


def test_fit_and_predict_check_a_row_the_same_way(data, static_rbf):
    """A training row with m_c < 0 under the crane's input names: fit accepted it (and divided its curve by the static
    deflection, whatever its sign) while predict refused the same row; now both refuse it, with the same message."""
    X, C, t = data
    Xneg = X.copy()
    Xneg[4, 2] = -10.0  # m_c < 0, the static deflection still positive
    msg = r"^X row 4: m_c = -10.0 kg is invalid; allowed range: m_c > 0"
    with pytest.raises(ValueError, match=msg):
        Surrogate.fit(Xneg, C, t, p=1, regressor="rbf", kl={"target": "static"}, input_names=INPUT_NAMES)
    with pytest.raises(ValueError, match=msg):
        static_rbf.predict(Xneg)


@pytest.mark.parametrize("m_c, s", [(-97.9, r"0\.0"), (-300.0, r"-0\.\d+")])
def test_a_row_without_a_positive_static_deflection_is_named_at_fit_and_at_predict(data, m_c, s):
    """m_c + m_p = 0 failed inside the KL as 'curves contains 1501 NaN/inf entries', m_c + m_p < 0 flipped the
    curve's sign silently: the row, its inputs and its static deflection are named, in fit and in predict alike."""
    X, C, t = data
    Xbad = X.copy()
    Xbad[7, 2:4] = [m_c, 97.9]
    msg = rf"^X\[7\] \(EI = .*, m_c = {m_c}, m_p = 97.9, l = .*\) has the static deflection .* = {s} m \(1 such row"
    with pytest.raises(ValueError, match=msg):
        Surrogate.fit(Xbad, C, t, p=1, regressor="rbf", kl={"target": "static"})
    fitted = Surrogate.fit(X, C, t, p=1, regressor="rbf", kl={"target": "static"})  # default names: no crane-input check
    with pytest.raises(ValueError, match=msg):
        fitted.predict(Xbad)


# ------------------------------------------------------------------------------ ensemble
@pytest.fixture(scope="module")
def ensemble(data):
    X, C, t = scaled_data(120, 2, modes=2)
    return Ensemble.fit(X, C, t, p=2, n_members=3, calibration=0.25, seed=3, kl={"target": "static"},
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
                    (dict(level=1.5), r"^level = 1.5"), (dict(kl={"fitted": KLExpansion.fit(C, t)}), r"^kl fitted cannot be given"),
                    (dict(calibration=0.01), r"^calibration = 0.01 of 60 rows gives 1 rows")):
        with pytest.raises(ValueError, match=msg):
            Ensemble.fit(X, C, t, p=1, regressor="rbf", **kw)


# ------------------------------------------------------------------------------ the tail study
def test_ball_design_fills_the_ball_and_features_are_one_to_one():
    from cranelib.studies.tails import ball_design, physical_features

    X = ball_design(400, 3, 5.0)
    from cranelib.inputs import InputDistribution

    d = InputDistribution().distance(X)
    assert d.max() <= 5.0 + 1e-9 and np.mean(d > 4.0) > 0.5  # uniform in volume: most points near the shell
    assert np.array_equal(X, ball_design(400, 3, 5.0))
    F = physical_features(X)
    L = CraneParams().L
    assert np.allclose(L ** 3 / (48 * F[:, 0]), X[:, 0], rtol=1e-12)
    assert np.allclose(F[:, 2] * F[:, 3], X[:, 3], rtol=1e-12)
    with pytest.raises(ValueError, match=r"^radius = 12.0 is invalid"):
        ball_design(10, 0, 12.0)
    bad = X[:3].copy()
    bad[1, 4] = -2.0  # a negative rope length: its pendulum frequency was a NaN
    with pytest.raises(ValueError, match=r"^X row 1: l = -2.0 m is invalid; allowed range: l > 0"):
        physical_features(bad)
    with pytest.raises(ValueError, match=r"^X must have shape \(n, 5\)"):
        physical_features(X[:, :4])


def test_bad_tail_study_settings_are_refused_before_any_simulation():
    from dataclasses import replace

    from cranelib.studies import tails

    with pytest.raises(ValueError, match=r"^variants = \[\] is empty; allowed: one or more of 'paper'"):
        tails.tail_study([])  # it returned an empty study
    with pytest.raises(ValueError, match=r"^n_train = 15 is invalid for variant 'static-p20' \(p = 20\); allowed "
                                         r"range: n_train >= p \+ 1 = 21"):
        tails.tail_study(["paper", "static-p20"], replace(tails.QUICK, n_train=15))
    for kw, match in ((dict(n_heldout=0), "n_heldout = 0"), (dict(p_min=1.5), "p_min = 1.5"),
                      (dict(radii=()), "radii = \\(\\) is invalid"), (dict(radii=(1.0, -2.0)), "radii = ")):
        with pytest.raises(ValueError, match=match):
            replace(tails.QUICK, **kw)


@pytest.fixture(scope="module")
def study():
    from dataclasses import replace

    from cranelib.studies import tails

    s = replace(tails.QUICK, n_replicates=2, n_train=80, n_heldout=30, n_direct=600, n_surrogate=1200, n_directions=4)
    fast = dict(regressor="rbf")
    vs = [tails.Variant("curve-rbf", **fast), tails.Variant("static-rbf", target="static", **fast),
          tails.Variant("static-ens", target="static", regressor="mlp-lbfgs", n_members=3, calibration=0.2,
                        regressor_options=dict(hidden=(8,), max_iter=100))]
    return tails.tail_study(vs, s, seed=5)


def test_tail_study_reports_every_measure_against_the_direct_solver(study):
    from cranelib.studies import tails

    assert [(r.variant, r.replicate) for r in study.records] == [
        (v, k) for k in range(2) for v in ("curve-rbf", "static-rbf", "static-ens")]
    for r in study.records:
        assert 0.99 < r.r2 <= 1 and r.r2_fluctuation <= r.r2
        assert r.radii.tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0] and r.err_max.shape == (6,)
        assert np.all(r.err_median <= r.err_max)
        assert r.limits.size == 8 and r.inside.dtype == bool and 0 <= r.n_inside <= 8
        qd, qs = r.quantiles["u_max"]["direct"], r.quantiles["u_max"]["surrogate"]
        assert qd.n == 600 and qs.n == 1200
        assert r.q999_inside == bool(qd.lo[-1] <= qs.value[-1] <= qd.hi[-1])
        assert np.array_equal(r.inside, (r.exc_surrogate.p >= r.exc_direct.lo) & (r.exc_surrogate.p <= r.exc_direct.hi))
        assert 0 <= r.ks_daf <= 1 and 0 <= r.ks_u <= 1
        assert (r.band_coverage is None) == (r.variant != "static-ens")
        assert (r.band_coverage_u is None) == (r.band_coverage_u_by_radius is None) == (r.variant != "static-ens")
        if r.band_coverage_u is not None:
            assert 0 <= r.band_coverage_u <= 1 and r.band_coverage_u_by_radius.shape == (6,)
            assert np.all((0 <= r.band_coverage_u_by_radius) & (r.band_coverage_u_by_radius <= 1))
        # the KS distances are of real samples: the paired one on the direct inputs, the KL order alone on the direct curves
        assert 0 < r.ks_daf_paired <= 1 and 0 < r.ks_daf_truncation <= 1
    # the scaled target on the same data and regressor: far closer in u_max out to 5 sigma
    cur, sta = (np.median([r.err_max[-1] for r in study.by_variant(v)]) for v in ("curve-rbf", "static-rbf"))
    assert sta < cur / 2
    summ = tails.summarize(study)
    assert set(summ) == {"curve-rbf", "static-rbf", "static-ens", "_direct"}
    assert set(summ["static-rbf"]["targets"]) == {"exceedance", "q999", "ks_daf", "all"}
    ens = study.by_variant("static-ens")
    assert summ["static-ens"]["band_coverage"] == float(np.median([r.band_coverage for r in ens]))


def test_tail_study_band_coverage_is_measured_on_the_heldout_curves(study):
    """Refit one ensemble variant exactly as the study does and recount its coverage on the held-out curves."""
    from cranelib.inputs.sampling import sample_inputs
    from cranelib.physics.simulate import simulate_batch
    from cranelib.studies import tails
    from cranelib.studies.comparison.study import _streams

    v = study.variants["static-ens"]
    s = study.settings
    s_design, s_held, s_fit = _streams(5, 1)
    Xtr = sample_inputs(s.n_train, s_design)
    R = simulate_batch(Xtr)
    model = _fit(v, Xtr, R.displacement, R.t, s_fit, CraneParams())
    Xh = sample_inputs(s.n_heldout, s_held)
    Ch = simulate_batch(Xh).displacement
    assert model.fitted.coverage(Xh, Ch) == study.by_variant("static-ens")[1].band_coverage


def test_kl_order_alone_is_the_direct_curves_best_fit_in_the_variants_kl_basis():
    """Recompute replicate 0's KL-order-alone DAF distance independently: the direct curves, scaled, fitted by weighted least squares
    on the variant's first p eigenfunctions (not KLExpansion.transform), multiplied back; the KS of their DAF."""
    from dataclasses import replace

    from cranelib.inputs.sampling import sample_inputs
    from cranelib.physics.qoi import quantities
    from cranelib.physics.simulate import simulate_batch
    from cranelib.studies import tails
    from cranelib.studies.comparison.study import _streams
    from cranelib.studies.uq.distribution import ks_distance
    from cranelib.surrogate.target import StaticTarget

    s = replace(tails.QUICK, n_replicates=1, n_train=40, n_heldout=10, n_direct=300, n_surrogate=300, n_directions=2)
    v = tails.Variant("low", target="static", regressor="rbf", p=4)
    rec, = tails.tail_study([v], s, seed=3, uq_seed=11).records
    s_design, _, s_fit = _streams(3, 0)
    Xtr = sample_inputs(s.n_train, s_design)
    R = simulate_batch(Xtr)
    kl = _fit(v, Xtr, R.displacement, R.t, s_fit, CraneParams()).fitted.kl
    X = sample_inputs(300, seed=np.random.default_rng(11))
    C = simulate_batch(X).displacement.astype(np.float32).astype(np.float64)
    sc = StaticTarget().scale(X)[:, None]
    sw = np.sqrt(kl.weights)
    A = sw[:, None] * kl.eigenfunctions[:, :4]
    coef = np.linalg.lstsq(A, (sw * (C / sc - kl.mean)).T, rcond=None)[0]
    fit = (kl.mean + (kl.eigenfunctions[:, :4] @ coef).T) * sc
    daf = quantities(X, fit, R.t).daf
    direct = quantities(X, simulate_batch(X).displacement, R.t).daf
    assert rec.ks_daf_truncation == pytest.approx(ks_distance(direct, daf)[0], abs=1e-12)
    assert rec.ks_daf_truncation > 0


def test_peak_band_counts_a_peak_inside_max_lo_to_max_hi():
    from cranelib.studies import tails

    m = np.zeros((3, 4))
    lo, hi = m - 1.0, m + np.array([[1.0], [2.0], [3.0]])
    assert _peak_band_coverage(lo, hi, np.array([0.5, 2.5, -1.5])).tolist() == [True, False, False]


def test_bad_tail_study_options_are_one_line_errors():
    from dataclasses import replace

    from cranelib.studies import tails

    for v, msg in (("nope", r"^variants entry 'nope' is invalid; allowed: 'paper'"),
                   (tails.Variant("x", target="quasi"), r"^target = 'quasi' is invalid"),
                   (tails.Variant("x", design="grid"), r"^design = 'grid' is invalid; allowed: 'random'"),
                   (tails.Variant("x", features="log"), r"^features = 'log' is invalid"),
                   (tails.Variant("x", n_members=0), r"^n_members = 0 is invalid")):
        with pytest.raises(ValueError, match=msg):
            tails.tail_study([v], tails.QUICK)
    with pytest.raises(ValueError, match=r"^n_direct = 5000 is invalid; allowed range: 2 <= n_direct <= n_surrogate"):
        tails.tail_study(["paper"], replace(tails.QUICK, n_direct=5000))


def test_band_check_counts_the_band_of_replicate_zero_and_refuses_a_model_without_one():
    from dataclasses import replace

    from cranelib.inputs.sampling import sample_inputs
    from cranelib.physics.simulate import simulate_batch
    from cranelib.studies import tails
    from cranelib.studies.comparison.study import _streams

    s = replace(tails.QUICK, n_train=80, n_heldout=30, n_directions=5)
    v = tails.Variant("ens", target="static", regressor="mlp-lbfgs", n_members=3, calibration=0.2,
                      regressor_options=dict(hidden=(8,), max_iter=100))
    b = tails.band_check(v, s, seed=4)
    assert b.variant == "ens" and b.level == 0.95 and b.scale > 0 and b.n_heldout == 30 and b.n_directions == 5
    assert b.radii.tolist() == list(s.radii)
    for a in (b.coverage_u_by_radius, b.half_width_by_radius, b.err_by_radius):
        assert a.shape == (6,) and np.all(np.isfinite(a))
    assert np.all(b.half_width_by_radius > 0) and np.all((0 <= b.coverage_u_by_radius) & (b.coverage_u_by_radius <= 1))
    # recount on the held-out curves of replicate 0 with the same fit
    s_design, s_held, s_fit = _streams(4, 0)
    Xtr = sample_inputs(80, s_design)
    R = simulate_batch(Xtr)
    model = _fit(v, Xtr, R.displacement, R.t, s_fit, CraneParams())
    Xh = sample_inputs(30, s_held)
    assert model.fitted.coverage(Xh, simulate_batch(Xh).displacement) == b.coverage
    with pytest.raises(ValueError, match=r"^variant = 'paper' has no band; allowed: an ensemble"):
        tails.band_check("paper", s)
    with pytest.raises(ValueError, match=r"^variant = 'nope' is invalid; allowed: a name in VARIANTS or a Variant"):
        tails.band_check("nope", s)


def test_tail_study_and_band_check_sample_the_inputs_they_are_given():
    """``inputs=`` (an InputDistribution) sets the scatter of every sample, design and ray; it is recorded. Default:
    the paper's sigma = 0.1."""
    from dataclasses import replace

    from cranelib.inputs import InputDistribution
    from cranelib.studies import tails
    from cranelib.studies.tails.study import _rays

    wide = InputDistribution(sigma=0.15)
    mu = CraneParams().inputs()
    z = (tails.ball_design(50, 3, 4.0, inputs=wide) / mu - 1) / 0.15
    assert np.allclose(z, (tails.ball_design(50, 3, 4.0) / mu - 1) / 0.1, rtol=0, atol=1e-12)  # the same z, scaled
    r = np.linalg.norm((_rays(4, (0.0, 2.0), 1, wide) / mu - 1) / 0.15, axis=1)
    assert np.allclose(r, [0.0] * 4 + [2.0] * 4, atol=1e-12)
    with pytest.raises(ValueError, match=r"radius = 8.0 is invalid; allowed range: 0.0 < radius < 6.66"):
        tails.ball_design(5, 0, 8.0, inputs=wide)
    s = replace(tails.QUICK, n_replicates=1, n_train=30, n_heldout=10, n_direct=300, n_surrogate=300, n_directions=2)
    v = tails.Variant("low", target="static", regressor="rbf", p=4)
    paper, scattered = (tails.tail_study([v], s, seed=3, inputs=i) for i in (None, wide))
    assert paper.inputs == InputDistribution() and scattered.inputs is wide
    q_paper, q_wide = (st.records[0].quantiles["u_max"]["direct"].value[-1] for st in (paper, scattered))
    assert q_wide > q_paper  # the direct sample's top quantile: a wider scatter reaches further
