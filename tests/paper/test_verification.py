"""The chapter-7 verification studies (cranelib.paper.verification): their records, at the chapter's settings.

tests/physics/test_newmark.py asserts the physics on the same functions at its own settings; here the values
the chapter reports are checked, with bounds set from the measured values (noted) with a stated margin.
"""

import dataclasses
import math

import numpy as np
import pytest

import cranelib as cl
from cranelib.paper import verification as ver
from cranelib.physics.analytic import static_deflection_exact, static_deflection_series

P0 = cl.CraneParams()
DT_VALUES = [0.04, 0.02, 0.01, 0.005, 0.0025]  # book/07_verification.ipynb defaults
DT_REFERENCE = 0.0003125


def test_static_check_record():
    s = ver.static_check(P0, v=0.0025, dt=0.04)
    p = s.params
    assert (p.v, p.dt, p.theta0) == (0.0025, 0.04, 0.0)
    assert s.x_c.shape == s.w.shape and s.x_c_mid == pytest.approx(p.L / 2)
    assert s.F == pytest.approx((p.m_c + p.m_p) * p.g)
    assert s.exact == static_deflection_exact(p, p.L / 2, p.L / 2)
    assert s.series == static_deflection_series(p, p.L / 2, p.L / 2)
    # within its tolerance: the N-mode value is met to 2e-5 (measured 9.5e-6), and the rest of the
    # difference to F L^3/(48 EI) is the series truncation (measured 1.61e-4 of 1.71e-4)
    assert s.err_series < 2e-5
    assert abs(s.err_exact - s.truncation) <= s.err_series * s.series / s.exact * (1 + 1e-12)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.w_mid = 0.0


def test_fryba_check_defaults_to_midspan():
    f = ver.fryba_check(P0, dt=0.0005, v=1.5)
    assert f.x == P0.L / 2 and f.t.shape == f.w.shape == f.ref.shape
    assert f.err < 5e-5  # measured 1.9e-5: Newmark's phase error (omega_1 dt)^2/12 omega_1 t


@pytest.fixture(scope="module")
def dt_study():
    return ver.dt_study(P0, DT_VALUES, DT_REFERENCE)


def test_dt_study_implicit_is_second_order(dt_study):
    d = dt_study
    assert set(d.errors) == {f"{s}: {q}" for s in ("implicit", "paper") for q in ("displacement", "swing angle")}
    assert d.n_modes == 1 and np.array_equal(d.dt, DT_VALUES)
    for q in ("displacement", "swing angle"):
        k = f"implicit: {q}"
        # measured 2.017 (both quantities) at the two finest steps, 1.98-2.00 at the coarser ones:
        # +-0.1 is five times the observed departure from 2 and still excludes order 1 or 3
        assert 1.9 < d.orders[k] < 2.1
        assert np.all((np.log2(d.ratios(k)) > 1.9) & (np.log2(d.ratios(k)) < 2.1)), d.ratios(k)
        assert d.orders[k] == pytest.approx(np.log2(d.ratios(k)[-1]))  # dt halves


def test_dt_study_paper_scheme_drops_order_in_swing_angle(dt_study):
    # measured 1.18 at the finest steps (tending to 1); 1.5 lies halfway to second order
    assert dt_study.orders["paper: swing angle"] < 1.5
    # at the coarsest steps the first-order term is still hidden: ratios ~4 (measured 4.07, 4.03)
    assert np.all(dt_study.ratios("paper: swing angle")[:2] > 3.7)


def test_mode_study_monotone():
    m = ver.mode_study(P0, [1, 2, 3, 5, 10, 20], n_modes_reference=40, dt=0.0025)
    assert m.modes == [1, 2, 3, 5, 10, 20] and m.n_modes_reference == 40
    for q in ("displacement", "velocity"):
        assert np.all(np.diff(m.errors[q]) < 0), m.errors[q]
    assert m.error("displacement", 10) < 1e-3  # measured 1.6e-4
    # the acceleration is not converged in N (measured 0.44-0.76 for every N): bound far below that
    assert m.error("acceleration", 10) > 0.2


def test_energy_check_no_drift():
    e = ver.energy_check(P0, dt=0.001)
    assert e.E.shape == e.t.shape and e.ptp == pytest.approx(np.ptp(e.E))
    assert e.exchanged > 100  # measured 638 J
    assert e.rel < 2e-8  # measured 1.5e-8
    assert e.drift < e.rel / 5  # measured 6.8e-10: the end value is far inside the bounded oscillation


def test_pendulum_period():
    pe = ver.pendulum_check(P0)
    p = P0.replace(EI=1e13, dt=0.005)
    assert pe.T0 == pytest.approx(2 * math.pi * math.sqrt(p.l / p.g), rel=1e-12)
    assert pe.w_max < 1e-6  # measured 8.6e-10: the girder is rigid
    # the whole difference from 2 pi sqrt(l/g) (measured 1.65e-5) is the finite-amplitude and Newmark
    # corrections: what is left, 3.5e-11, is zero-crossing interpolation; 1e-9 leaves a factor ~30
    assert pe.err_expected < 1e-9
    assert pe.err_T0 == pytest.approx((pe.expected - pe.T0) / pe.T0, rel=1e-4)


def test_scheme_comparison_record():
    c = ver.scheme_comparison(P0)
    assert (c.implicit.scheme, c.paper.scheme) == ("implicit", "paper")
    assert np.array_equal(c.t, c.implicit.t)
    assert c.dw < 1e-3 and c.dth < 5e-2  # measured 2.9e-4 and 8.6e-4


def test_order_regimes_split_where_the_local_order_changes():
    dt = np.array([0.04, 0.02, 0.01, 0.005, 0.0025])
    # second order, then first: e = a dt^2 down to 0.01, then halving
    e = np.array([16.0, 4.0, 1.0, 0.5, 0.25])
    fits = ver.order_regimes(dt, e)
    assert len(fits) == 2
    assert fits[0].order == pytest.approx(2.0) and (fits[0].dt_max, fits[0].dt_min, fits[0].n_pairs) == (0.04, 0.01, 2)
    assert fits[1].order == pytest.approx(1.0) and (fits[1].dt_max, fits[1].dt_min, fits[1].n_pairs) == (0.01, 0.0025, 2)
    # one regime: the least-squares slope over all the steps, not the last pair's
    noisy = 3.0 * dt ** 2 * np.array([1.0, 1.05, 0.95, 1.05, 0.9])
    (one,) = ver.order_regimes(dt, noisy)
    slope = np.polyfit(np.log(dt), np.log(noisy), 1)[0]
    assert one.order == pytest.approx(slope) and one.n_pairs == 4
    assert abs(one.order - np.log2(noisy[-2] / noisy[-1])) > 0.1  # the last pair alone would say otherwise
    # round-off is left out
    floor = ver.order_regimes(dt, np.array([16.0, 4.0, 1.0, 1e-13, 1e-13]))
    assert len(floor) == 1 and floor[0].dt_min == 0.01
    assert ver.order_regimes(dt[:2], np.array([1.0, 1e-14])) == ()
    with pytest.raises(ValueError, match="strictly decreasing"):
        ver.order_regimes(dt[::-1], e)
    with pytest.raises(ValueError, match="tol"):
        ver.order_regimes(dt, e, tol=0.0)


def test_dt_study_regimes(dt_study):
    # implicit: one second-order regime over every step (measured 1.998 and 2.005)
    for q in ("displacement", "swing angle"):
        (fit,) = dt_study.regimes[f"implicit: {q}"]
        assert 1.9 < fit.order < 2.1 and fit.n_pairs == 4
    # the paper's scheme: second order at the coarse steps (measured 2.009 over 0.04-0.005), then the
    # first-order term takes over (measured 0.69 at the finest pair; finer steps tend to 1)
    first, last = dt_study.regimes["paper: displacement"]
    assert 1.9 < first.order < 2.1 and first.dt_min == 0.005
    assert last is dt_study.asymptotic("paper: displacement") and last.order < 1.3
    assert dt_study.asymptotic("paper: displacement").order == pytest.approx(dt_study.orders["paper: displacement"])


def test_static_check_names_its_free_vibration():
    s = ver.static_check(P0, v=0.0025, dt=0.04)
    a = np.minimum(s.x_c, P0.L - s.x_c)
    np.testing.assert_allclose(s.static, s.F * a * (3 * P0.L ** 2 - 4 * a ** 2) / (48 * P0.EI))
    assert s.vibration == pytest.approx(np.abs(s.w - s.static).max())
    # measured 0.081 mm at 0.61 Hz: the girder's mode 1 loaded by trolley and payload, below the bare
    # girder's 0.72 Hz and far above the crossing's 1/2400 Hz
    f_bare = P0.natural_frequencies()[0] / (2 * np.pi)
    assert 0.5 * f_bare < s.vibration_hz < f_bare
    assert s.vibration < 1e-3 * s.exact
