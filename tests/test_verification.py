"""The chapter-7 verification studies (cranelib.paper.verification): their records, at the chapter's settings.

tests/test_newmark.py asserts the physics on the same functions at its own settings; here the values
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
