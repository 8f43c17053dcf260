"""Physics of the solver against closed forms: static limit, Frýba's moving force, convergence, energy, pendulum.

The studies themselves are :mod:`cranelib.paper.verification` (chapter 7 runs the same code); these tests
assert on their records.
"""

import numpy as np
import pytest

import cranelib as cl
from cranelib.paper import verification as ver
from cranelib.physics.analytic import static_deflection_exact

P0 = cl.CraneParams()


@pytest.mark.parametrize("scheme", ["implicit", "paper"])
def test_static_limit_slow_trolley(scheme):
    # v = 0.0025 m/s: 2400 s crossing; the quasi-static transient left by the start scales with v
    s = ver.static_check(P0, v=0.0025, dt=0.04, scheme=scheme, window=4.0)
    p = s.params
    assert s.x_c_mid == pytest.approx(p.L / 2)
    F = (p.m_c + p.m_p) * p.g
    exact = F * p.L**3 / (48 * p.EI)
    assert static_deflection_exact(p, p.L / 2, p.L / 2) == pytest.approx(exact, rel=1e-14)
    wN = s.series  # sum F phi_i(L/2)^2 / k_i over the p.n_modes modes
    truncation = s.truncation  # computed, not assumed: ~1.6e-4 for N = 10
    assert 1e-5 < truncation < 1e-3
    mean_w = s.w_mid  # averaged over +-4 s (about 30 periods of mode 1): removes the free vibration left by the start
    assert abs(mean_w - wN) / wN < 2e-5
    assert abs(s.w_at_mid - exact) / exact < truncation + 5e-4


@pytest.mark.parametrize("scheme", ["implicit", "paper"])
@pytest.mark.parametrize("x", [3.0, 1.7])
def test_fryba_moving_force(scheme, x):
    f = ver.fryba_check(P0, dt=0.0005, v=1.5, x=x, scheme=scheme)
    # Newmark's phase error ~ (omega_1 dt)^2/12 * omega_1 t  ~ 1e-5 here
    assert f.err < 5e-5


def test_second_order_convergence_implicit():
    """Error ratio ~4 when dt halves (measured against a fine reference, one mode so that dt is asymptotic)."""
    d = ver.dt_study(P0, (0.04, 0.02, 0.01, 0.005), 0.000625, n_modes=1, schemes=("implicit",))
    ratios = d.ratios("implicit: displacement")
    assert np.all((ratios > 3.7) & (ratios < 4.3)), ratios


def test_paper_scheme_loses_second_order():
    """The frozen-matrix scheme of Eq. (7) is first order in the swing angle once dt is small."""
    d = ver.dt_study(P0, (0.01, 0.005, 0.0025), 0.000625, n_modes=1, schemes=("paper",))
    ratios = d.ratios("paper: swing angle")
    assert ratios[-1] < 3.0  # far from 4: first-order term dominates
    # and bounded on both sides, for both quantities: measured 2.27 (swing angle) and 1.60 (displacement) at
    # the finest step; a ratio of 2 is first order, 4 second. An observed order outside 0.5..1.6 (ratio
    # 1.41..3.03) would mean the scheme or its reference changed.
    disp = d.ratios("paper: displacement")
    for r in (ratios[-1], disp[-1]):
        assert 2 ** 0.5 < r < 2 ** 1.6, (ratios, disp)


def test_mode_count_convergence_displacement():
    m = ver.mode_study(P0, (1, 3, 5, 10, 20), n_modes_reference=40, dt=0.0025)
    errs = dict(zip(m.modes, m.errors["displacement"]))
    e = [errs[N] for N in (1, 3, 5, 10, 20)]
    assert all(a > b for a, b in zip(e, e[1:])), errs
    assert errs[1] < 0.03 and errs[10] < 1e-3


def test_energy_conserved_with_trolley_at_rest():
    """Undamped, autonomous: T + V is conserved up to the rule's bounded O(dt^2) error, with no drift."""
    checks = {dt: ver.energy_check(P0, dt, x=2.2, theta0=-0.05) for dt in (0.002, 0.001)}
    ptp = {dt: c.ptp for dt, c in checks.items()}
    # the sudden load makes ~F*w ~ 600 J slosh between kinetic and potential energy
    exchanged = checks[0.001].exchanged
    assert exchanged > 100
    assert ptp[0.001] / exchanged < 2e-8
    assert 3.5 < ptp[0.002] / ptp[0.001] < 4.5  # the energy error is second order in dt


def test_rigid_girder_pendulum_period():
    pe = ver.pendulum_check(P0, EI=1e13, dt=0.005)
    assert pe.w_max < 1e-6
    # finite amplitude (1 + theta0^2/16) and Newmark's period elongation (1 + (omega dt)^2 / 12)
    assert pe.err_T0 < 2e-5
    assert pe.err_expected < 2e-6


def test_schemes_agree_on_mean_configuration():
    c = ver.scheme_comparison(P0)
    assert c.dw < 1e-3
    assert c.dth < 5e-2
    # measured: 2.9e-4 and 8.6e-4; the bounds above are 3.5x and 58x looser, these 2-3x
    assert 1e-5 < c.dw < 6e-4 and 1e-5 < c.dth < 2e-3  # the schemes differ (not identical), but little
