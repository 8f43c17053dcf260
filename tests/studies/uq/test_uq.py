"""cranelib.studies.uq: distributions, exceedance, Sobol indices (SALib), rare events (OpenTURNS), the speed sweep."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import cranelib as cl
from cranelib.studies import uq
from cranelib.studies.uq.study import compare_monte_carlo, outside_box, tail_limits

P0 = cl.CraneParams()
T = P0.t
SHAPE = np.sin(np.pi * T / T[-1])  # a curve with maximum 1 (at midspan time)


def linear_model(X):
    """Curves whose peak is u_max = 0.2 m_c / 97.9 (m): normal with mean 0.2 m, sd 0.02 m."""
    return np.outer(0.2 * np.asarray(X)[:, 2] / P0.m_c, SHAPE)


# ----------------------------------------------------------------------------- models
def test_sample_qoi_is_seeded_and_independent_of_the_chunk():
    a = uq.sample_qoi(linear_model, 1000, 11, T, chunk=1000)
    b = uq.sample_qoi(linear_model, 1000, 11, T, chunk=77)
    c = uq.sample_qoi(linear_model, 1000, 12, T, chunk=77)
    assert np.array_equal(a.X, b.X) and np.array_equal(a.u_max, b.u_max)
    assert not np.array_equal(a.X, c.X)
    assert np.allclose(a.u_max, 0.2 * a.X[:, 2] / P0.m_c)
    assert np.allclose(a.daf, a.u_max / cl.physics.qoi.static_midspan_deflection(a.X))


def test_evaluate_keeps_requested_time_points_and_rejects_bad_models():
    X = cl.sample_inputs(20, seed=1)
    q = uq.evaluate(linear_model, X, T, chunk=6, time_index=[0, 750])
    assert np.allclose(q.at_times[:, 1], q.u_max * SHAPE[750]) and np.all(q.at_times[:, 0] == 0)
    with pytest.raises(ValueError, match="model returned shape"):
        uq.evaluate(lambda Z: np.zeros((len(Z), 3)), X, T)
    with pytest.raises(ValueError, match="chunk = 0"):
        uq.evaluate(linear_model, X, T, chunk=0)
    with pytest.raises(ValueError, match="time_index"):
        uq.evaluate(linear_model, X, T, time_index=[T.size])


# ----------------------------------------------------------------------------- distribution
def test_clopper_pearson_matches_scipy_binomtest():
    for k, n in [(0, 50), (3, 50), (25, 50), (50, 50), (7, 100_000)]:
        lo, hi = uq.clopper_pearson(k, n, 0.95)
        ci = stats.binomtest(k, n).proportion_ci(0.95, method="exact")
        # scipy finds the bounds by root finding (measured agreement 8e-9 relative at k = 7, n = 1e5)
        assert lo == pytest.approx(ci.low, rel=1e-7, abs=1e-15) and hi == pytest.approx(ci.high, rel=1e-7)


def test_exceedance_interval_covers_a_known_probability():
    # P(Z > 2) for a standard normal, 1000 samples, 400 seeded repetitions: exact intervals cover
    # at least 95 % by construction; 400 repetitions estimate the coverage to +-0.011 (1 sd)
    p_true = stats.norm.sf(2.0)
    rng = np.random.default_rng(5)
    hits = [(lambda e: e.lo[0] <= p_true <= e.hi[0])(uq.exceedance(rng.normal(size=1000), [2.0])) for _ in range(400)]
    assert np.mean(hits) >= 0.95 - 3 * 0.011


def test_quantile_interval_coverage_on_an_exponential():
    rng = np.random.default_rng(9)
    levels = np.array([0.5, 0.95, 0.99])
    true = stats.expon.ppf(levels)
    cover = np.zeros(3)
    for _ in range(400):
        Q = uq.quantiles(rng.exponential(size=2000), levels)
        cover += (Q.lo <= true) & (true <= Q.hi)
        assert np.all(Q.lo <= Q.value) and np.all(Q.value <= Q.hi)
    cover /= 400
    assert np.all(cover >= 0.95 - 3 * 0.011), cover   # at least the nominal level
    assert np.all(cover <= 0.995), cover              # and not a trivially wide interval


def test_quantiles_reject_bad_levels_and_report_unbounded_tails():
    with pytest.raises(ValueError, match="levels"):
        uq.quantiles([1.0, 2.0, 3.0], [1.0])
    Q = uq.quantiles(np.arange(10.0), [0.999])
    assert np.isinf(Q.hi[0])  # 10 points cannot bound the 99.9 % quantile from above
    # nor estimate it inside its interval: that starts at the largest value, which is then the value (the
    # interpolation gave 8.991, below its own interval [9, inf])
    assert Q.lo[0] == 9.0 and Q.value[0] == 9.0
    low = uq.quantiles(np.arange(10.0), [0.001])
    assert np.isinf(low.lo[0]) and low.hi[0] == 0.0 and low.value[0] == 0.0
    for n in (25, 26, 1000):  # from 26 values on, q = 0.999's interval no longer starts at the largest one
        y = np.random.default_rng(n).normal(size=n)
        Q = uq.quantiles(y, [0.999])
        assert Q.lo[0] <= Q.value[0] <= Q.hi[0]
        assert bool(Q.lo[0] == y.max()) == (n == 25)
        assert bool(Q.value[0] == np.quantile(y, 0.999)) == (n > 25)


def test_ks_distance_sees_a_shift_and_not_a_resample():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=5000), rng.normal(size=5000)
    assert uq.ks_distance(a, b)[0] < 0.03
    assert uq.ks_distance(a, b + 0.2)[0] > 0.05


def test_tail_limits_and_outside_box():
    y = np.random.default_rng(0).normal(size=100_000)
    lim = tail_limits(y, 5, 1e-4)
    assert lim[0] == pytest.approx(np.median(y)) and np.all(np.diff(lim) > 0)
    assert list(outside_box([[0, 0], [2, 0], [0.5, -1]], [[0, 0], [1, 1]])) == [False, True, True]


def test_compare_monte_carlo_of_a_model_with_itself():
    r = compare_monte_carlo(linear_model, linear_model, T, 500, 2000, 4, setup=uq.UQSetup(p_min=1e-2))
    assert r.ks["u_max"][0] < 0.05 and np.all(r.paired_rel_err == 0)
    assert np.array_equal(r.u_surrogate[:500], r.u_direct)
    assert r.exc_direct.p[0] == pytest.approx(0.5, abs=0.01)
    with pytest.raises(ValueError, match="n_direct"):
        compare_monte_carlo(linear_model, linear_model, T, 50, 20, 4)


# ----------------------------------------------------------------------------- Sobol
ISHIGAMI = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[-np.pi, np.pi]] * 3}


def _ishigami_exact(a=7.0, b=0.1):
    V = a**2 / 8 + b * np.pi**4 / 5 + b**2 * np.pi**8 / 18 + 0.5
    S1 = np.array([(b * np.pi**4 / 5 + b**2 * np.pi**8 / 50 + 0.5) / V, a**2 / 8 / V, 0.0])
    ST = np.array([(0.5 * (1 + b * np.pi**4 / 5) ** 2 + 8 * b**2 * np.pi**8 / 225) / V, a**2 / 8 / V,
                   8 * b**2 * np.pi**8 / 225 / V])
    return S1, ST


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sobol_indices_reproduce_ishigami_within_their_intervals(seed):
    X = uq.sobol_design(ISHIGAMI, 2**11, seed)
    Y = np.sin(X[:, 0]) + 7 * np.sin(X[:, 1]) ** 2 + 0.1 * X[:, 2] ** 4 * np.sin(X[:, 0])
    s = uq.sobol_indices(ISHIGAMI, Y, seed=seed)
    S1, ST = _ishigami_exact()
    assert np.all(np.abs(s.S1 - S1) <= s.S1_conf) and np.all(np.abs(s.ST - ST) <= s.ST_conf)
    assert np.all(s.S1_conf < 0.1) and np.all(s.ST_conf < 0.1)  # the intervals are informative


def test_sobol_design_is_seeded_and_checks_its_size():
    assert np.array_equal(uq.sobol_design(ISHIGAMI, 64, 3), uq.sobol_design(ISHIGAMI, 64, 3))
    assert not np.array_equal(uq.sobol_design(ISHIGAMI, 64, 3), uq.sobol_design(ISHIGAMI, 64, 4))
    with pytest.raises(ValueError, match="n_base = 100"):
        uq.sobol_design(ISHIGAMI, 100, 0)


def test_aggregated_indices_of_a_field_with_known_structure():
    # Y(t) = X1 sin(pi t) + X2 sin(2 pi t) + X1 X3 sin(3 pi t), X_i ~ N(0, s_i²) independent: the three
    # functions are orthogonal with equal norms, so S1 = s1² / V, S2 = s2² / V, S3 = 0, ST3 = s1² s3² / V
    s = np.array([1.0, 0.7, 0.8])
    prob = {"num_vars": 3, "names": ["x1", "x2", "x3"], "dists": ["norm"] * 3, "bounds": [[0.0, v] for v in s]}
    t = np.linspace(0, 1, 201)
    X = uq.sobol_design(prob, 2**12, 7)
    F = np.stack([np.sin(np.pi * t), np.sin(2 * np.pi * t), np.sin(3 * np.pi * t)])
    Y = np.column_stack([X[:, 0], X[:, 1], X[:, 0] * X[:, 2]]) @ F
    kl = cl.KLExpansion.fit(Y, t)
    coords = kl.transform(Y, 3) * np.sqrt(kl.eigenvalues[:3])
    agg = uq.aggregated_indices(prob, coords, seed=7)
    V = s[0] ** 2 + s[1] ** 2 + (s[0] * s[2]) ** 2
    S1 = np.array([s[0] ** 2, s[1] ** 2, 0.0]) / V
    ST = np.array([s[0] ** 2 + (s[0] * s[2]) ** 2, s[1] ** 2, (s[0] * s[2]) ** 2]) / V
    assert np.all(np.abs(agg.S1 - S1) <= agg.S1_conf) and np.all(np.abs(agg.ST - ST) <= agg.ST_conf)
    assert np.all(agg.S1_conf < 0.1)
    # the per-time indices differ from the aggregated ones (at t = 1/2 only X1 and X1 X3 act)
    st = uq.sobol_indices(prob, Y[:, [100]], seed=7)
    assert st.S1[0, 1] == pytest.approx(0.0, abs=0.05) and st.S1[0, 0] > 0.4


def test_sobol_indices_give_nan_for_a_constant_column_and_check_shapes():
    X = uq.sobol_design(ISHIGAMI, 16, 0)
    s = uq.sobol_indices(ISHIGAMI, np.column_stack([np.zeros(len(X)), X[:, 0]]), seed=0)
    assert np.all(np.isnan(s.S1[0])) and np.all(np.isfinite(s.S1[1]))
    with pytest.raises(ValueError, match="Y has shape"):
        uq.sobol_indices(ISHIGAMI, np.zeros(len(X) + 1), seed=0)
    with pytest.raises(ValueError, match="seed"):
        uq.sobol_indices(ISHIGAMI, X[:, 0], seed=-1)


def test_salib_problem_matches_sample_inputs_distribution():
    prob = cl.InputDistribution().to_salib()
    assert prob["names"] == list(cl.INPUT_NAMES)
    assert prob["bounds"][0] == [P0.EI, 0.1 * P0.EI]
    with pytest.raises(ValueError, match="sigma"):
        cl.InputDistribution(sigma=0)


# ----------------------------------------------------------------------------- rare events
def test_form_and_importance_sampling_on_a_normal_limit_state():
    # u_max = 0.2 m_c / 97.9 ~ N(0.2, 0.02²): FORM is exact, u* = (0, 0, beta, 0, 0)
    dp = uq.limit_for_probability(linear_model, T, 1e-6)
    beta = -stats.norm.ppf(1e-6)
    assert dp.beta == pytest.approx(beta, abs=1e-3)
    assert dp.u_lim == pytest.approx(0.2 + 0.02 * beta, rel=1e-4)
    assert np.allclose(dp.u, [0, 0, beta, 0, 0], atol=1e-3)
    r = uq.importance_sampling(linear_model, T, dp, 3, n_max=4000)
    assert r.lo <= stats.norm.sf(beta) <= r.hi and r.cov < 0.05
    assert r.hi - r.lo < 0.3 * r.pf


# ----------------------------------------------------------------------------- speed
def test_speed_parameter_and_time_step():
    f1 = uq.first_frequency(P0)
    assert 2 * np.pi * f1 == pytest.approx(P0.natural_frequencies()[0])
    assert float(uq.speed_alpha(0.4, P0)) == pytest.approx(0.4 / (2 * f1 * 6.0))
    assert float(uq.speed_from_alpha(uq.speed_alpha(0.4, P0), P0)) == pytest.approx(0.4)
    p = uq.params_at_speed(P0, 0.4)
    assert p.dt == pytest.approx(0.01) and p.n_steps == 1500
    q = uq.params_at_speed(P0, 13.0)
    assert q.n_steps == 200 and q.t_end == pytest.approx(6 / 13)
    with pytest.raises(ValueError, match="alphas contains 1.0"):
        uq.speed_sweep([0.5, 1.0], n_mc=2)
    with pytest.raises(ValueError, match="levels"):
        uq.speed_sweep([0.5], n_mc=2, levels=(0.9, 0.1))


def test_speed_sweep_moving_force_matches_fryba_and_quasi_static_limit():
    s = uq.speed_sweep([0.02, 0.5, 1.5], n_mc=4, seed=1)
    # Newmark's phase error at these steps is below 1e-3 of the peak (measured <= 6e-4 on a 12-speed grid)
    assert np.all(s.fryba_err < 1e-3), s.fryba_err
    assert s.daf_mean[0] == pytest.approx(1.0, abs=0.03)   # quasi-static (payload swing adds ~2 %)
    assert s.daf_mean[1] > 1.3                              # dynamic amplification near the critical speed
    assert s.u_max_band.shape == (3, 3) and np.all(np.diff(s.u_max_band, axis=0) >= 0)


@pytest.mark.slow
def test_sobol_study_of_the_direct_solver_ranks_the_inputs_as_the_static_formula():
    # u_max ~ DAF (m_c + m_p) g L³ / (48 EI): EI dominates, the two masses share equally, the rope barely acts
    s = uq.sobol_study(uq.direct_model(), T, 256, 5)
    S, c = s.u_max.S1, s.u_max.S1_conf
    assert S[0] > 0.5 and S[0] > S[2] + c[0] + c[2]
    assert abs(S[2] - S[3]) <= c[2] + c[3]
    assert abs(S[4]) < 0.02 and s.n_runs == 7 * 256


def test_pce_indices_are_exact_for_a_polynomial_of_the_inputs():
    # y = g_EI + 2 g_mc + g_EI g_l with g_i = (x_i - mu_i) / (0.1 mu_i) standard normal: Var = 6,
    # S = (1, 0, 4, 0, 0) / 6, ST = (2, 0, 4, 0, 1) / 6; a degree-2 chaos holds y exactly
    X = cl.sample_inputs(200, seed=4)
    g = (X - P0.inputs()) / (0.1 * P0.inputs())
    s, deg = uq.pce_indices(X, g[:, 0] + 2 * g[:, 2] + g[:, 0] * g[:, 4], degree=2)
    assert deg == 2 and uq.pce_indices(X, g[:, 0])[1] == 3 and uq.pce_indices(X[:30], g[:30, 0])[1] == 1
    assert np.allclose(s.S1, [1 / 6, 0, 4 / 6, 0, 0], atol=1e-10)
    assert np.allclose(s.ST, [2 / 6, 0, 4 / 6, 0, 1 / 6], atol=1e-10)
    with pytest.raises(ValueError, match="number of terms"):
        uq.pce_indices(X[:10], g[:10, 0], degree=3)


# ----------------------------------------------------------------------------- issue 23: properties, bad inputs
def test_quantiles_and_exceedance_refuse_a_table_and_name_the_bad_value():
    Y = np.column_stack([np.full(100, 0.2), np.linspace(0.5, 1.5, 100)])
    for fn, args in ((uq.quantiles, ()), (uq.exceedance, ([0.3],))):
        with pytest.raises(ValueError, match=r"^y has shape \(100, 2\); allowed: a 1-D sample of one quantity"):
            fn(Y, *args)
        with pytest.raises(ValueError, match=r"^y\[7\] = nan is not finite \(1 non-finite value\(s\)\)"):
            fn(np.where(np.arange(100) == 7, np.nan, Y[:, 1]), *args)
        with pytest.raises(ValueError, match=r"^y must be a 1-D array of real numbers"):
            fn(["0.1", "big"], *args)
    assert uq.quantiles(Y[:, 0], [0.5]).value[0] == 0.2  # one column: its own median


def test_exceedance_counts_strictly_greater_samples_as_brute_force():
    y = np.array([3, 1, 2, 2, 5, 2, 4, 1, 3, 3], dtype=float)  # ties at every limit
    limits = [0.0, 1.0, 2.0, 2.5, 3.0, 5.0, 6.0]
    e = uq.exceedance(y, limits)
    assert e.count.tolist() == [int(np.sum(y > lim)) for lim in limits] == [10, 8, 5, 5, 2, 0, 0]
    np.testing.assert_array_equal(e.p, e.count / 10)


@pytest.mark.parametrize("n, conf", [(10, 0.9), (57, 0.95), (400, 0.99), (2000, 0.95)])
def test_quantile_interval_is_the_equal_tailed_order_statistic_pair(n, conf):
    # y_(j) = j for a shuffled 1..n, so the interval ends are their own order indices. With B ~ Binom(n, q)
    # the number of points below the true quantile, [y_(j_lo), y_(j_hi)] misses it below with probability
    # P(B < j_lo) and above with P(B >= j_hi); each must be at most (1 - conf)/2, and one order statistic
    # further in must exceed it (brute-force binomial sums, not the ppf of the code)
    y = np.random.default_rng(n).permutation(np.arange(1.0, n + 1))
    levels = np.array([0.05, 0.3, 0.5, 0.9, 0.99])
    Q = uq.quantiles(y, levels, conf)
    a = (1 - conf) / 2
    for q, lo, hi in zip(levels, Q.lo, Q.hi):
        pmf = np.array([stats.binom.pmf(k, n, q) for k in range(n + 1)])
        below = lambda j: pmf[:max(j, 0)].sum()  # noqa: E731  P(B < j)
        above = lambda j: pmf[min(j, n + 1):].sum()  # noqa: E731  P(B >= j)
        j_lo = 0 if np.isneginf(lo) else int(lo)
        j_hi = n + 1 if np.isposinf(hi) else int(hi)
        assert below(j_lo) <= a + 1e-12 and (j_lo == n or below(j_lo + 1) > a - 1e-12), (q, j_lo)
        assert above(j_hi) <= a + 1e-12 and (j_hi == 1 or above(j_hi - 1) > a - 1e-12), (q, j_hi)


def test_aggregated_indices_of_one_column_are_salib_s_own():
    from SALib.analyze import sobol as salib

    X = uq.sobol_design(ISHIGAMI, 2**9, 4)
    Y = np.sin(X[:, 0]) + 7 * np.sin(X[:, 1]) ** 2 + 0.1 * X[:, 2] ** 4 * np.sin(X[:, 0])
    agg = uq.aggregated_indices(ISHIGAMI, Y[:, None], seed=4, conf=0.9, num_resamples=300)
    ref = salib.analyze(ISHIGAMI, Y, calc_second_order=False, num_resamples=300, conf_level=0.9,
                        seed=uq.sobol._salib_seed(4))
    for k in ("S1", "S1_conf", "ST", "ST_conf"):
        np.testing.assert_allclose(getattr(agg, k), ref[k], rtol=1e-10, atol=1e-14, err_msg=k)


def test_curve_indices_weight_each_kl_mode_by_its_eigenvalue():
    # u(t) = 0.2 + 0.03 g_EI sin(pi t/T) + 0.01 g_mc sin(2 pi t/T), g standard normal: the curve's variance is
    # 9 parts EI to 1 part m_c, so its generalized indices are S_EI = 0.9, S_mc = 0.1 (equal weights: 0.5, 0.5)
    mu = P0.inputs()
    s1, s2 = np.sin(np.pi * T / T[-1]), np.sin(2 * np.pi * T / T[-1])

    def two_mode(X):
        g = (np.asarray(X) / mu - 1) / 0.1
        return 0.2 + np.outer(0.03 * g[:, 0], s1) + np.outer(0.01 * g[:, 2], s2)

    kl = cl.KLExpansion.fit(two_mode(cl.sample_inputs(400, seed=2)), T)
    s = uq.sobol_study(two_mode, T, 1024, 3, kl=kl, p=2)
    exact = np.array([0.9, 0, 0.1, 0, 0])
    assert np.all(np.abs(s.curve.S1 - exact) <= s.curve.S1_conf + 1e-3), s.curve.S1
    assert np.all(np.abs(s.curve.ST - exact) <= s.curve.ST_conf + 1e-3), s.curve.ST
    assert abs(s.curve.S1[0] - 0.5) > 3 * s.curve.S1_conf[0]  # the intervals tell 0.9 from 0.5


def test_importance_sampling_runs_exactly_the_budget_it_reports():
    t = np.linspace(0.0, 1.0, 5)
    shape = np.sin(np.pi * t)
    rows = []

    def counted(X):
        rows.append(len(X))
        return np.outer(0.2 * np.asarray(X)[:, 2] / P0.m_c, shape)

    beta = 3.0
    dp = uq.DesignPoint(x=P0.inputs(), u=np.array([0, 0, beta, 0, 0.0]), beta=beta, p_form=stats.norm.sf(beta),
                        u_lim=0.2 + 0.02 * beta)
    for n_max, block in ((2500, 1000), (3000, 1000), (700, 1000)):
        rows.clear()
        r = uq.importance_sampling(counted, t, dp, 1, n_max=n_max, block=block,
                                   setup=uq.UQSetup(cov_target=1e-9))  # never stops early
        assert r.n_runs == sum(rows) <= n_max, (n_max, block, r.n_runs, sum(rows))
        assert r.n_runs > n_max - min(block, n_max)  # whole blocks: all of the budget but a partial block


def test_models_returning_strings_or_nan_are_named():
    X = cl.sample_inputs(6, seed=1)
    with pytest.raises(ValueError, match=r"^model returned an array of dtype <U\d+ \(shape \(6, 1501\)\) for rows 0..5"):
        uq.evaluate(lambda Z: np.full((len(Z), T.size), "0.1"), X, T)

    def one_nan(Z):
        C = linear_model(Z)
        if len(Z) == 3 and Z[0, 0] == X[3, 0]:
            C[1, 40] = np.nan
        return C

    with pytest.raises(ValueError, match=r"^model returned nan for input row 4 at time index 40 \(1 non-finite"):
        uq.evaluate(one_nan, X, T, chunk=3)
    prob = cl.InputDistribution().to_salib()
    Y = np.ones((14, 3))
    Y[9, 2] = np.nan
    with pytest.raises(ValueError, match=r"^Y\[9, 2\] = nan \(design row 9; 1 non-finite value\(s\)\)"):
        uq.sobol_indices(prob, Y, seed=0)
    with pytest.raises(ValueError, match=r"^Y has dtype <U"):
        uq.sobol_indices(prob, np.array(["a"] * 14), seed=0)


def test_the_studies_take_a_simulator_as_they_take_a_model():
    """A simulator of cranelib.physics.simulator (here the modal one; cranelib.fe.FESimulator alike) goes where a
    callable model goes: evaluate (under every study of the package) and quiet call its run."""
    from cranelib.physics import ModalSimulator
    from cranelib.studies.uq.models import direct_model, evaluate
    from cranelib.studies.uq.study import quiet

    P = cl.CraneParams()
    X = cl.sample_inputs(6, seed=4)
    sim = ModalSimulator(P)
    a, b = evaluate(sim, X, P.t, base=P, chunk=4), evaluate(direct_model(P), X, P.t, base=P, chunk=4)
    np.testing.assert_array_equal(a.u_max, b.u_max)
    np.testing.assert_array_equal(quiet(sim)(X[:2]), direct_model(P)(X[:2]))
