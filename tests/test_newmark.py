"""Physics of the solver against closed forms: static limit, Frýba's moving force, convergence, energy, pendulum."""

import math

import numpy as np
import pytest

import cranelib as cl
from cranelib.analytic import moving_force_deflection, static_deflection_exact, static_deflection_series

P0 = cl.CraneParams()


def static_midspan_series(p, N):
    """Midspan deflection of the N-mode model under F = (m_c + m_p) g at midspan: sum F phi_i(L/2)^2 / k_i."""
    return static_deflection_series(p, p.L / 2, p.L / 2, N)


@pytest.mark.parametrize("scheme", ["implicit", "paper"])
def test_static_limit_slow_trolley(scheme):
    # v = 0.0025 m/s: 2400 s crossing; the quasi-static transient left by the start scales with v
    p = P0.replace(v=0.0025, theta0=0.0, dt=0.04)
    r = cl.simulate(p, scheme=scheme)
    i = len(r.t) // 2
    assert r.x_c[i] == pytest.approx(p.L / 2)
    F = (p.m_c + p.m_p) * p.g
    exact = F * p.L**3 / (48 * p.EI)
    assert static_deflection_exact(p, p.L / 2, p.L / 2) == pytest.approx(exact, rel=1e-14)
    wN = static_midspan_series(p, p.n_modes)
    truncation = abs(wN - exact) / exact  # computed, not assumed: ~1.6e-4 for N = 10
    assert 1e-5 < truncation < 1e-3
    # average over +-4 s (about 30 periods of mode 1) to remove the small free vibration left by the start
    win = slice(i - 100, i + 101)
    mean_w = r.displacement[win].mean()
    assert abs(mean_w - wN) / wN < 2e-5
    assert abs(r.displacement[i] - exact) / exact < truncation + 5e-4


@pytest.mark.parametrize("scheme", ["implicit", "paper"])
@pytest.mark.parametrize("x", [3.0, 1.7])
def test_fryba_moving_force(scheme, x):
    p = P0.replace(dt=0.0005, v=1.5)
    r = cl.simulate(p, model="moving_force", scheme=scheme, x=x)
    ref = moving_force_deflection(p, r.t, x)
    err = np.abs(r.displacement - ref).max() / np.abs(ref).max()
    # Newmark's phase error ~ (omega_1 dt)^2/12 * omega_1 t  ~ 1e-5 here
    assert err < 5e-5


def _order_estimates(errors):
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


def test_second_order_convergence_implicit():
    """Error ratio ~4 when dt halves (measured against a fine reference, one mode so that dt is asymptotic)."""
    p = P0.replace(n_modes=1)
    ref = cl.simulate(p.replace(dt=0.000625))
    errs = []
    for dt in (0.04, 0.02, 0.01, 0.005):
        r = cl.simulate(p.replace(dt=dt))
        s = int(round(dt / 0.000625))
        errs.append(np.abs(r.displacement - ref.displacement[::s]).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 3.7) & (ratios < 4.3)), ratios


def test_paper_scheme_loses_second_order():
    """The frozen-matrix scheme of Eq. (7) is first order in the swing angle once dt is small."""
    p = P0.replace(n_modes=1)
    ref = cl.simulate(p.replace(dt=0.000625))
    errs = []
    for dt in (0.01, 0.005, 0.0025):
        r = cl.simulate(p.replace(dt=dt), scheme="paper")
        s = int(round(dt / 0.000625))
        errs.append(np.abs(r.theta - ref.theta[::s]).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert ratios[-1] < 3.0  # far from 4: first-order term dominates


def test_mode_count_convergence_displacement():
    ref = cl.simulate(P0.replace(n_modes=40, dt=0.0025))
    errs = {}
    for N in (1, 3, 5, 10, 20):
        r = cl.simulate(P0.replace(n_modes=N, dt=0.0025))
        errs[N] = np.abs(r.displacement - ref.displacement).max() / np.abs(ref.displacement).max()
    e = [errs[N] for N in (1, 3, 5, 10, 20)]
    assert all(a > b for a, b in zip(e, e[1:])), errs
    assert errs[1] < 0.03 and errs[10] < 1e-3


def test_energy_conserved_with_trolley_at_rest():
    """Undamped, autonomous: T + V is conserved up to the rule's bounded O(dt^2) error, with no drift."""
    ptp = {}
    for dt in (0.002, 0.001):
        p = P0.replace(dt=dt, theta0=-0.05)
        r = cl.simulate(p, trolley=cl.AtRest(2.2))
        E = r.energy()
        ptp[dt] = np.ptp(E)
    # the sudden load makes ~F*w ~ 600 J slosh between kinetic and potential energy
    exchanged = (p.m_c + p.m_p) * p.g * np.abs(r.at(2.2)[0]).max()
    assert exchanged > 100
    assert ptp[0.001] / exchanged < 2e-8
    assert 3.5 < ptp[0.002] / ptp[0.001] < 4.5  # the energy error is second order in dt


def test_rigid_girder_pendulum_period():
    p = P0.replace(EI=1e13, dt=0.005)
    r = cl.simulate(p, check_dt=False)
    assert np.abs(r.displacement).max() < 1e-6
    th = r.theta
    z = np.flatnonzero((th[:-1] < 0) & (th[1:] >= 0))
    tz = r.t[z] - th[z] * (r.t[z + 1] - r.t[z]) / (th[z + 1] - th[z])
    T_num = np.diff(tz).mean()
    T0 = p.pendulum_period
    omega = 2 * math.pi / T0
    # finite amplitude (1 + theta0^2/16) and Newmark's period elongation (1 + (omega dt)^2 / 12)
    expected = T0 * (1 + p.theta0**2 / 16) * (1 + (omega * p.dt) ** 2 / 12)
    assert abs(T_num - T0) / T0 < 2e-5
    assert abs(T_num - expected) / T0 < 2e-6


def test_schemes_agree_on_mean_configuration():
    a, b = cl.simulate(P0), cl.simulate(P0, scheme="paper")
    scale = np.abs(a.displacement).max()
    assert np.abs(a.displacement - b.displacement).max() / scale < 1e-3
    assert np.abs(a.theta - b.theta).max() / np.abs(a.theta).max() < 5e-2
