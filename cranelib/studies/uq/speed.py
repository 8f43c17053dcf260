"""The trolley-speed sweep: the classic moving-load curve of peak deflection and DAF against speed.

The speed parameter is ``alpha = v / (2 f_1 L)`` with ``f_1 = (pi / (2 L²)) sqrt(EI / m_b)`` (Hz) the first
frequency of the bare girder: ``alpha = 1`` is the first critical speed, at which the force's first
harmonic ``pi v / L`` meets the first natural circular frequency. At each speed the crossing lasts
``L / v``; the time step is ``L / v`` divided into ``max(min_steps, ceil(L / (v dt_max)))`` steps, so
that it divides the crossing exactly (as :class:`~cranelib.physics.params.CraneParams` requires) and resolves
the faster crossings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..._common.validation import as_positive_int, as_real
from ...inputs import InputDistribution, as_input_distribution
from ...physics.params import CraneParams, time_step
from .models import DEFAULT_CHUNK, evaluate
from ...physics.analytic import moving_force_deflection
from ...physics.simulate import simulate, simulate_batch

__all__ = ["first_frequency", "speed_alpha", "speed_from_alpha", "params_at_speed", "SpeedSweep", "speed_sweep"]


def first_frequency(params: CraneParams) -> float:
    """First natural frequency of the bare simply supported girder, ``(pi / (2 L²)) sqrt(EI / m_b)`` in Hz."""
    return math.pi / (2.0 * params.L**2) * math.sqrt(params.EI / params.m_b)


def speed_alpha(v, params: CraneParams):
    """Speed parameter ``alpha = v / (2 f_1 L)`` (dimensionless) of trolley speed(s) ``v`` (m/s)."""
    return np.asarray(v, dtype=float) / (2.0 * first_frequency(params) * params.L)


def speed_from_alpha(alpha, params: CraneParams):
    """Trolley speed ``v = 2 f_1 L alpha`` (m/s) of speed parameter(s) ``alpha``."""
    return np.asarray(alpha, dtype=float) * 2.0 * first_frequency(params) * params.L


def params_at_speed(params: CraneParams, v: float, *, dt_max: float = 0.01, min_steps: int = 200) -> CraneParams:
    """``params`` with trolley speed ``v`` (m/s) and the time step (s) of the project's one rule
    (:func:`cranelib.physics.params.time_step`): ``L / v`` in ``max(min_steps, ceil(L / (v dt_max)))`` steps."""
    v = as_real("v", v, 0.0, None, lo_open=True, unit="m/s")
    dt_max = as_real("dt_max", dt_max, 0.0, None, lo_open=True, unit="s")
    min_steps = as_positive_int("min_steps", min_steps, 2)
    dt, _ = time_step(params.L / v, dt_max, min_steps)
    return params.replace(v=v, dt=dt)


@dataclass(frozen=True)
class SpeedSweep:
    """Peak deflection against trolley speed.

    Attributes
    ----------
    alpha, v : (n_v,) speed parameter and speed, m/s.
    u_max_mean, daf_mean : (n_v,) peak midspan deflection (m) and DAF of the mean configuration.
    levels : (n_q,) quantile levels of the Monte Carlo band.
    u_max_band, daf_band : (n_q, n_v) quantiles of ``u_max`` (m) and DAF over ``n_mc`` random configurations
        (the same inputs at every speed).
    u_max_force, u_max_fryba : (n_v,) peak of the moving-force model (Newmark, m) and of Frýba's series on
        the same time grid (m); ``fryba_err`` their relative difference.
    n_mc : int
    """

    alpha: np.ndarray
    v: np.ndarray
    u_max_mean: np.ndarray
    daf_mean: np.ndarray
    levels: np.ndarray
    u_max_band: np.ndarray
    daf_band: np.ndarray
    u_max_force: np.ndarray
    u_max_fryba: np.ndarray
    fryba_err: np.ndarray
    n_mc: int


def _check_alphas(alphas, n_modes):
    a = np.asarray(alphas, dtype=float).reshape(-1)
    if a.size == 0 or not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ValueError(f"alphas = {alphas!r} is invalid; allowed: one or more speed parameters alpha > 0")
    j = np.round(a)
    bad = (j >= 1) & (j <= n_modes) & (np.abs(a - j) < 1e-6)
    if bad.any():  # Frýba's series is 0/0 there (mode j resonates at alpha = j)
        raise ValueError(f"alphas contains {float(a[bad][0])!r}; allowed: alpha > 0 and not within 1e-6 of an integer "
                         f"1..{n_modes} (Frýba's series is singular there)")
    return a


def speed_sweep(alphas, *, inputs: InputDistribution | None = None, n_mc: int = 200, seed=0,
                levels=(0.05, 0.5, 0.95), dt_max: float = 0.01, min_steps: int = 200,
                scheme: str = "implicit", chunk: int = DEFAULT_CHUNK) -> SpeedSweep:
    """Simulate the mean configuration ``inputs.base`` (default the paper's distribution), the moving-force
    limit and ``n_mc`` random configurations (``inputs.sample(n_mc, seed)``) at each speed
    ``v = 2 f_1 L alpha`` (``f_1`` of ``inputs.base``)."""
    inputs = as_input_distribution(inputs)
    base = inputs.base
    a = _check_alphas(alphas, base.n_modes)
    n_mc = as_positive_int("n_mc", n_mc, 2)
    lv = np.asarray(levels, dtype=float).reshape(-1)
    if lv.size == 0 or not np.all((lv >= 0) & (lv <= 1)) or np.any(np.diff(lv) <= 0):
        raise ValueError(f"levels = {levels!r} is invalid; allowed: increasing quantile levels in the range 0 <= q <= 1")
    X = inputs.sample(n_mc, seed)
    v = speed_from_alpha(a, base)
    out = {k: np.empty(a.size) for k in ("u_mean", "d_mean", "u_force", "u_fryba")}
    ub, db = np.empty((lv.size, a.size)), np.empty((lv.size, a.size))
    for i, vi in enumerate(v):
        params = params_at_speed(base, vi, dt_max=dt_max, min_steps=min_steps)
        r = evaluate(lambda Z, params=params: simulate_batch(Z, base=params, scheme=scheme).displacement,
                     np.vstack([base.inputs(), X]), params.t, base=params, chunk=chunk)
        out["u_mean"][i], out["d_mean"][i] = r.u_max[0], r.daf[0]
        ub[:, i], db[:, i] = np.quantile(r.u_max[1:], lv), np.quantile(r.daf[1:], lv)
        f = simulate(params, scheme=scheme, model="moving_force")
        out["u_force"][i] = f.displacement.max()
        out["u_fryba"][i] = moving_force_deflection(params, f.t, params.L / 2).max()
    return SpeedSweep(alpha=a, v=v, u_max_mean=out["u_mean"], daf_mean=out["d_mean"], levels=lv,
                      u_max_band=ub, daf_band=db, u_max_force=out["u_force"], u_max_fryba=out["u_fryba"],
                      fryba_err=np.abs(out["u_force"] - out["u_fryba"]) / np.abs(out["u_fryba"]), n_mc=n_mc)
