"""Verification studies of the solver against what is known exactly (chapter 7, ``tests/physics/test_newmark.py``).

Each study runs :func:`cranelib.physics.simulate.simulate` on a configuration derived from ``p`` and returns a
small frozen record; the closed forms it compares with live in :mod:`cranelib.physics.analytic`. The studies
know nothing of the book: the chapter glues and plots the fields, the tests assert on them.

Errors are dimensionless relative max errors ``max|a - ref| / max|ref|`` unless stated.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..physics.analytic import moving_force_deflection, static_deflection_exact, static_deflection_series
from ..physics.params import CraneParams
from ..physics import Response, simulate
from ..physics.trolley import AtRest

SCHEMES = ("implicit", "paper")


def _rel_max(a, ref, scale=None) -> float:
    """``max|a - ref| / max|scale|`` (``scale`` defaults to ``ref``)."""
    return float(np.abs(a - ref).max() / np.abs(ref if scale is None else scale).max())


@dataclass(frozen=True, eq=False)
class StaticCheck:
    """A slow trolley against the static deflection at midspan.

    ``x_c`` (m) and ``w`` (m) are the trolley position and midspan deflection along the crossing; ``F`` (N)
    the weight ``(m_c + m_p) g``; ``exact`` (m) ``F L³ / (48 EI)``; ``series`` (m) the N-mode static value
    ``sum F phi_i(L/2)² / k_i``; ``x_c_mid`` (m) the trolley position at the middle sample and ``w_at_mid``
    (m) the deflection then; ``w_mid`` (m) the deflection averaged over ``±window`` (s) around it;
    ``err_exact = |w_mid - exact| / exact``, ``err_series = |w_mid - series| / series`` and
    ``truncation = |series - exact| / exact`` (dimensionless); ``params`` the configuration simulated.
    ``static`` (m) the static influence line at the trolley positions, ``F a (3L² - 4a²) / (48 EI)`` with
    ``a = min(x_c, L - x_c)`` (the Euler–Bernoulli beam, all modes); ``vibration`` (m) the largest
    ``|w - static|`` along the crossing and ``vibration_hz`` (Hz) the strongest frequency of ``w - static``
    above a tenth of the bare girder's first natural frequency (its spectrum's peak): the girder's free
    vibration that the start leaves and nothing damps.
    """

    x_c: np.ndarray
    w: np.ndarray
    F: float
    exact: float
    series: float
    x_c_mid: float
    w_at_mid: float
    w_mid: float
    window: float
    err_exact: float
    err_series: float
    truncation: float
    params: CraneParams
    static: np.ndarray
    vibration: float
    vibration_hz: float


def static_check(p: CraneParams, v: float, dt: float, scheme: str = "implicit", window: float = 4.0) -> StaticCheck:
    """A very slow trolley (speed ``v``, m/s; time step ``dt``, s; no initial swing): the midspan deflection
    when the trolley is at midspan against ``F L³/(48 EI)`` and the N-mode series. The simulated value is
    averaged over ``±window`` s (about 30 periods of mode 1 by default) around midspan to remove the small
    free vibration left by the start."""
    q = p.replace(v=v, theta0=0.0, dt=dt)
    r = simulate(q, scheme=scheme)
    i = len(r.t) // 2
    exact = static_deflection_exact(q, q.L / 2, q.L / 2)
    series = static_deflection_series(q, q.L / 2, q.L / 2)
    half = max(1, int(round(window / dt)))
    w_mid = float(r.displacement[max(0, i - half): i + half + 1].mean())
    F = (q.m_c + q.m_p) * q.g
    a = np.minimum(r.x_c, q.L - r.x_c)
    static = F * a * (3 * q.L**2 - 4 * a**2) / (48 * q.EI)
    diff = r.displacement - static
    spectrum = np.abs(np.fft.rfft(diff - diff.mean()))
    freqs = np.fft.rfftfreq(diff.size, dt)
    f_girder = float(q.natural_frequencies()[0]) / (2 * math.pi)  # the bare girder's mode 1, Hz
    spectrum[freqs < 0.1 * f_girder] = 0.0  # the slow quasi-static part along the crossing, not a vibration
    return StaticCheck(
        x_c=r.x_c, w=r.displacement, F=F, exact=exact, series=series,
        x_c_mid=float(r.x_c[i]), w_at_mid=float(r.displacement[i]), w_mid=w_mid, window=float(window),
        err_exact=abs(w_mid - exact) / exact, err_series=abs(w_mid - series) / series,
        truncation=abs(series - exact) / exact, params=q, static=static,
        vibration=float(np.abs(diff).max()), vibration_hz=float(freqs[int(np.argmax(spectrum))]))


@dataclass(frozen=True, eq=False)
class FrybaCheck:
    """``model="moving_force"`` against Frýba's series (:func:`cranelib.physics.analytic.moving_force_deflection`).

    ``t`` (s); ``w`` (m) the Newmark deflection and ``ref`` (m) the series at girder position ``x`` (m);
    ``err`` their relative max difference; ``params`` the configuration simulated.
    """

    t: np.ndarray
    w: np.ndarray
    ref: np.ndarray
    x: float
    err: float
    params: CraneParams


def fryba_check(p: CraneParams, dt: float, v: float, x: float | None = None, scheme: str = "implicit") -> FrybaCheck:
    """A constant force crossing at ``v`` (m/s), time step ``dt`` (s), observed at ``x`` (m; default midspan)."""
    q = p.replace(dt=dt, v=v)
    x = q.L / 2 if x is None else float(x)
    r = simulate(q, model="moving_force", scheme=scheme, x=x)
    ref = moving_force_deflection(q, r.t, x)
    return FrybaCheck(t=r.t, w=r.displacement, ref=ref, x=x, err=_rel_max(r.displacement, ref), params=q)


@dataclass(frozen=True)
class OrderFit:
    """One convergence regime of :func:`order_regimes`: ``order`` the least-squares slope of ``log e`` against
    ``log dt`` over the time steps ``dt_max`` down to ``dt_min`` (s), which span ``n_pairs`` successive pairs."""

    order: float
    dt_min: float
    dt_max: float
    n_pairs: int


#: Successive local orders within this of their regime's mean belong to one regime (:func:`order_regimes`).
REGIME_TOLERANCE = 0.3
#: Relative errors at or below this are round-off, not discretization error: left out of the fits.
ROUND_OFF = 1e-12


def order_regimes(dt, errors, tol: float = REGIME_TOLERANCE, floor: float = ROUND_OFF) -> tuple:
    """The convergence regimes of an error sequence, coarse to fine, each with its fitted order.

    The rule: errors at or below ``floor`` (round-off) are dropped; the local order of each pair of
    successive time steps is ``log(e_k / e_k+1) / log(dt_k / dt_k+1)``; going from the coarsest pair to the
    finest, a pair joins the current regime while its local order lies within ``tol`` of the mean local
    order of the regime so far, and starts a new regime otherwise. Each regime's order is the least-squares
    slope of ``log e`` against ``log dt`` over its time steps. The last regime is the finest-step
    (asymptotic) behaviour; a regime of one pair is a single observation.

    Parameters
    ----------
    dt : array_like
        Time steps (s), strictly decreasing.
    errors : array_like
        Errors, one per time step (any unit; only ratios matter).
    tol : float
        Largest departure of a local order from its regime's mean (> 0).
    floor : float
        Errors at or below it are round-off and left out (>= 0).

    Returns
    -------
    tuple of OrderFit
        The regimes, coarsest first (empty when fewer than two errors lie above ``floor``).
    """
    dt, e = np.asarray(dt, dtype=float), np.asarray(errors, dtype=float)
    if dt.shape != e.shape or dt.ndim != 1:
        raise ValueError(f"dt and errors must be 1-D of one length, got shapes {dt.shape} and {e.shape}")
    if np.any(np.diff(dt) >= 0) or np.any(dt <= 0):
        raise ValueError(f"dt = {dt.tolist()} is invalid; allowed: positive and strictly decreasing")
    if not tol > 0:
        raise ValueError(f"tol = {tol!r} is invalid; allowed range: tol > 0")
    keep = np.isfinite(e) & (e > floor)
    dt, e = dt[keep], e[keep]
    if dt.size < 2:
        return ()
    local = np.log(e[:-1] / e[1:]) / np.log(dt[:-1] / dt[1:])
    groups = [[0]]
    for k in range(1, local.size):
        if abs(local[k] - local[groups[-1]].mean()) <= tol:
            groups[-1].append(k)
        else:
            groups.append([k])
    fits = []
    for g in groups:
        idx = np.arange(g[0], g[-1] + 2)  # the pairs' time steps
        slope = float(np.polyfit(np.log(dt[idx]), np.log(e[idx]), 1)[0])
        fits.append(OrderFit(order=slope, dt_min=float(dt[idx[-1]]), dt_max=float(dt[idx[0]]), n_pairs=len(g)))
    return tuple(fits)


@dataclass(frozen=True, eq=False)
class DtStudy:
    """Convergence in the time step against an implicit reference with ``dt_reference`` (s).

    ``dt`` (s) the time steps; ``errors[label]`` the max errors per time step relative to the reference's
    max, labels
    ``"<scheme>: displacement"`` (midspan) and ``"<scheme>: swing angle"``; ``orders[label]`` the observed
    order ``log(e[-2]/e[-1]) / log(dt[-2]/dt[-1])`` of the two finest steps; ``regimes[label]`` the
    convergence regimes of :func:`order_regimes` (coarsest first; the last is the asymptotic one, fitted
    over every step in it); ``n_modes`` the girder modes.
    """

    dt: np.ndarray
    errors: dict
    orders: dict
    dt_reference: float
    n_modes: int
    regimes: dict = dataclasses.field(default_factory=dict)

    def asymptotic(self, label: str) -> OrderFit:
        """The finest-step regime of ``label`` (:func:`order_regimes`)."""
        return self.regimes[label][-1]

    def ratios(self, label: str) -> np.ndarray:
        """Error ratios ``e[k] / e[k+1]`` of successive time steps (4 for second order when dt halves)."""
        e = self.errors[label]
        return e[:-1] / e[1:]


def dt_study(p: CraneParams, dt_values, dt_reference: float, n_modes: int = 1, schemes=SCHEMES) -> DtStudy:
    """Max errors of midspan displacement and swing angle against a fine reference, per scheme and time step.

    Every ``dt`` must be a multiple of ``dt_reference`` (s). With one mode (default) the time steps are in
    the asymptotic range.
    """
    q = p.replace(n_modes=n_modes)
    dts = np.asarray(dt_values, float)
    ref = simulate(q.replace(dt=dt_reference), scheme="implicit")
    errors = {}
    for scheme in schemes:
        ew, et = [], []
        for dt in dts:
            r = simulate(q.replace(dt=float(dt)), scheme=scheme)
            s = int(round(dt / dt_reference))
            ew.append(_rel_max(r.displacement, ref.displacement[::s], ref.displacement))
            et.append(_rel_max(r.theta, ref.theta[::s], ref.theta))
        errors[f"{scheme}: displacement"] = np.array(ew)
        errors[f"{scheme}: swing angle"] = np.array(et)
    orders = {k: float(np.log2(e[-2] / e[-1]) / np.log2(dts[-2] / dts[-1])) for k, e in errors.items()}
    regimes = {k: order_regimes(dts, e) for k, e in errors.items()}
    return DtStudy(dt=dts, errors=errors, orders=orders, dt_reference=float(dt_reference), n_modes=int(n_modes),
                   regimes=regimes)


@dataclass(frozen=True, eq=False)
class ModeStudy:
    """Convergence in the number of girder modes against ``n_modes_reference`` modes, time step ``dt`` (s).

    ``modes`` the mode counts; ``errors[q]`` the relative max errors of the midspan ``q`` in
    ``("displacement", "velocity", "acceleration")``, one per mode count.
    """

    modes: list
    errors: dict
    n_modes_reference: int
    dt: float

    def error(self, quantity: str, n_modes: int) -> float:
        """The relative max error of ``quantity`` with ``n_modes`` modes."""
        return float(self.errors[quantity][self.modes.index(n_modes)])


def mode_study(p: CraneParams, mode_values, n_modes_reference: int, dt: float) -> ModeStudy:
    """Relative max errors of midspan displacement, velocity and acceleration against many modes."""
    ref = simulate(p.replace(n_modes=int(n_modes_reference), dt=dt))
    modes = [int(N) for N in mode_values]
    errs = {"displacement": [], "velocity": [], "acceleration": []}
    for N in modes:
        r = simulate(p.replace(n_modes=N, dt=dt))
        for k in errs:
            errs[k].append(_rel_max(getattr(r, k), getattr(ref, k)))
    return ModeStudy(modes=modes, errors={k: np.array(v) for k, v in errs.items()},
                     n_modes_reference=int(n_modes_reference), dt=float(dt))


@dataclass(frozen=True, eq=False)
class EnergyCheck:
    """Trolley parked at ``x`` (m): the total energy ``T + V`` (Eqs. 2–3) of an undamped autonomous system.

    ``t`` (s); ``E`` (J) the total energy; ``exchanged`` (J) ``(m_c + m_p) g max|w(x)|``, the energy that
    sloshes between kinetic and potential; ``ptp`` (J) the peak-to-peak variation of ``E``;
    ``rel = ptp / exchanged`` and ``drift = |E[-1] - E[0]| / exchanged`` (dimensionless); ``dt`` (s).
    """

    t: np.ndarray
    E: np.ndarray
    exchanged: float
    ptp: float
    rel: float
    drift: float
    dt: float


def energy_check(p: CraneParams, dt: float, x: float = 2.2, theta0: float = -0.05) -> EnergyCheck:
    """The trolley at rest at ``x`` (m), initial swing ``theta0`` (rad), time step ``dt`` (s)."""
    q = p.replace(dt=dt, theta0=theta0)
    r = simulate(q, trolley=AtRest(x))
    E = r.energy()
    exchanged = float((q.m_c + q.m_p) * q.g * np.abs(r.at(x)[0]).max())
    ptp = float(np.ptp(E))
    return EnergyCheck(t=r.t, E=E, exchanged=exchanged, ptp=ptp, rel=ptp / exchanged,
                       drift=float(abs(E[-1] - E[0]) / exchanged), dt=float(dt))


@dataclass(frozen=True, eq=False)
class PendulumCheck:
    """A rigid girder: the measured swing period against the pendulum's.

    ``t`` (s), ``theta`` (rad); ``T`` (s) the mean period between upward zero crossings; ``T0`` (s)
    ``2 pi sqrt(l/g)``; ``expected`` (s) ``T0 (1 + theta0²/16)(1 + (omega dt)²/12)`` with the finite-amplitude
    and Newmark period-elongation corrections; ``err_T0 = |T - T0| / T0``, ``err_expected = |T - expected| / T0``;
    ``w_max`` (m) the largest midspan deflection (must be ~0).
    """

    t: np.ndarray
    theta: np.ndarray
    T: float
    T0: float
    expected: float
    err_T0: float
    err_expected: float
    w_max: float


def pendulum_check(p: CraneParams, EI: float = 1e13, dt: float = 0.005) -> PendulumCheck:
    """The payload swinging under a trolley on a girder of stiffness ``EI`` (N·m², huge), time step ``dt`` (s)."""
    q = p.replace(EI=EI, dt=dt)
    r = simulate(q, check_dt=False)
    th = r.theta
    z = np.flatnonzero((th[:-1] < 0) & (th[1:] >= 0))
    tz = r.t[z] - th[z] * (r.t[z + 1] - r.t[z]) / (th[z + 1] - th[z])  # linear interpolation of the crossings
    T = float(np.diff(tz).mean())
    T0 = q.pendulum_period
    omega = 2 * math.pi / T0
    expected = T0 * (1 + q.theta0**2 / 16) * (1 + (omega * q.dt) ** 2 / 12)
    return PendulumCheck(t=r.t, theta=th, T=T, T0=T0, expected=expected, err_T0=abs(T - T0) / T0,
                         err_expected=abs(T - expected) / T0, w_max=float(np.abs(r.displacement).max()))


@dataclass(frozen=True, eq=False)
class SchemeComparison:
    """The two schemes on one configuration: ``t`` (s), the responses ``implicit`` and ``paper``, and the
    relative max differences ``dw`` of the midspan displacement and ``dth`` of the swing angle."""

    t: np.ndarray
    implicit: Response
    paper: Response
    dw: float
    dth: float


def scheme_comparison(p: CraneParams) -> SchemeComparison:
    """``scheme="implicit"`` and ``scheme="paper"`` on the configuration ``p``."""
    a, b = simulate(p), simulate(p, scheme="paper")
    return SchemeComparison(t=a.t, implicit=a, paper=b, dw=_rel_max(b.displacement, a.displacement),
                            dth=_rel_max(b.theta, a.theta))
