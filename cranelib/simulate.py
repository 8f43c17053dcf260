"""Simulation drivers: :func:`simulate` (one configuration) and :func:`simulate_batch` (many, in parallel).

These are the Python wrappers around the jitted kernels of :mod:`cranelib.newmark`. They validate the
inputs, coerce every argument to a fixed type (float64 scalars, contiguous float64 arrays) so that a new
parameter value never triggers a recompilation, precompute the mode-shape tables along the trolley path
(shared by all configurations of a batch), and turn a kernel failure into a clear exception.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from . import newmark
from .model import modal_stiffness, mode_tables
from .params import INPUT_NAMES, CraneParams
from .trolley import ConstantSpeed, trolley_kinematics

MODELS = {"moving_mass": 1.0, "moving_force": 0.0}

#: Newton tolerances of the implicit scheme (relative to the state, absolute in m or rad).
NEWTON_RTOL = 1e-10
NEWTON_ATOL = 1e-15
NEWTON_MAXIT = 25

#: Time-step resolution checks (steps per fundamental period): refuse below, warn below.
MIN_STEPS_PER_PERIOD = 4
WARN_STEPS_PER_PERIOD = 8


class SimulationError(RuntimeError):
    """The time integration failed (diverged, turned non-finite, or Newton did not converge)."""


@dataclass(frozen=True)
class Response:
    """Response of one configuration.

    Attributes
    ----------
    t : ndarray (nt,)
        Time grid, s.
    x : float
        Girder position of the point outputs, m (default midspan ``L/2``).
    displacement, velocity, acceleration : ndarray (nt,)
        Girder deflection (positive downward, m), velocity (m/s) and acceleration (m/s²) at ``x``.
    theta, dtheta, ddtheta : ndarray (nt,)
        Swing angle (rad) and its rates.
    q, dq, ddq : ndarray (nt, N)
        Modal coordinates (m) and their rates.
    x_c, v_c : ndarray (nt,)
        Trolley position (m) and speed (m/s).
    params : CraneParams
    scheme, model : str
    """

    t: np.ndarray
    x: float
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    x_c: np.ndarray
    v_c: np.ndarray
    params: CraneParams
    scheme: str
    model: str

    def at(self, x):
        """Deflection, velocity and acceleration of the girder at position(s) ``x`` (m).

        Returns three arrays of shape ``(nt,)`` for a scalar ``x``, ``(nt, len(x))`` for an array.
        """
        xs = np.atleast_1d(np.asarray(x, dtype=float))
        _check_positions(xs, self.params.L)
        ph = mode_tables(xs, self.params.L, self.params.n_modes)[0]  # (nx, N)
        out = tuple(z @ ph.T for z in (self.q, self.dq, self.ddq))
        return tuple(o[:, 0] for o in out) if np.ndim(x) == 0 else out

    def energy(self):
        """Total mechanical energy ``T + V`` (J) along the run (Eqs. 2–3); conserved when the trolley rests."""
        from .model import energy

        return energy(self.params, self.theta, self.dtheta, self.q, self.dq, self.x_c, self.v_c)


@dataclass(frozen=True)
class BatchResponse:
    """Responses of many configurations on one time grid.

    Attributes
    ----------
    t : ndarray (nt,)
    X : ndarray (ns, 5)
        The inputs ``[EI, m_b, m_c, m_p, l]`` of each row.
    x : float
        Output position on the girder, m.
    displacement, velocity, acceleration, theta : ndarray (ns, nt)
    base : CraneParams
        The configuration that supplied everything but the five inputs.
    scheme, model : str
    """

    t: np.ndarray
    X: np.ndarray
    x: float
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    theta: np.ndarray
    base: CraneParams
    scheme: str
    model: str
    input_names: tuple = field(default=INPUT_NAMES)

    def __len__(self):
        return self.X.shape[0]


def _check_positions(xs, L):
    if not np.all(np.isfinite(xs)) or xs.min() < 0 or xs.max() > L:
        raise ValueError(f"x = {xs.tolist()!r} m is invalid; allowed range: 0 <= x <= L = {L!r} m")


def _check_choice(name, value, allowed):
    if value not in allowed:
        raise ValueError(f"{name} = {value!r} is invalid; allowed: {sorted(allowed)}")


class _Prepared(NamedTuple):
    """What :func:`_prepare` computes once per call (shared by all configurations of a batch)."""

    t: np.ndarray  # time grid (nt,), s
    x: float  # output position, m
    xc: np.ndarray  # trolley position (nt,), m
    vc: np.ndarray  # trolley speed (nt,), m/s
    ac: np.ndarray  # trolley acceleration (nt,), m/s²
    PH: np.ndarray  # mode shapes along the trolley path (nt, N)
    DPH: np.ndarray  # their x-derivatives (nt, N), 1/m
    DDPH: np.ndarray  # second x-derivatives (nt, N), 1/m²
    ph_out: np.ndarray  # mode shapes at x (N,)
    a: np.ndarray  # Newmark constants (8,)
    k_unit: np.ndarray  # modal stiffness per unit EI (N,), 1/m³

    @property
    def tables(self):
        """The kernels' ``tables`` record (see :mod:`cranelib.newmark`)."""
        return (self.a, self.k_unit, self.PH, self.DPH, self.DDPH, self.vc, self.ac, self.ph_out)


def _f64(a):
    """A C-contiguous, aligned, writable float64 array (one compiled kernel type whatever the source)."""
    return np.require(a, dtype=np.float64, requirements=("C", "A", "W"))


def _prepare(p: CraneParams, trolley, x, scheme, model) -> _Prepared:
    if not isinstance(p, CraneParams):
        raise TypeError(f"params must be a CraneParams, got {type(p).__name__}")
    _check_choice("scheme", scheme, newmark.SCHEMES)
    _check_choice("model", model, MODELS)
    x = p.L / 2 if x is None else float(x)
    _check_positions(np.array([x]), p.L)
    t = p.t
    motion = ConstantSpeed(p.v) if trolley is None else trolley
    xc, vc, ac = trolley_kinematics(motion, t, p.L)
    PH, DPH, DDPH = mode_tables(xc, p.L, p.n_modes)
    ph_out = mode_tables([x], p.L, p.n_modes)[0][0]
    a = newmark.newmark_constants(p.dt)
    k_unit = modal_stiffness(1.0, p.L, p.n_modes)
    return _Prepared(t=t, x=x, xc=xc, vc=_f64(vc), ac=_f64(ac), PH=_f64(PH), DPH=_f64(DPH), DDPH=_f64(DDPH),
                     ph_out=_f64(ph_out), a=_f64(a), k_unit=_f64(k_unit))


def _newton():
    return (float(NEWTON_RTOL), float(NEWTON_ATOL), int(NEWTON_MAXIT))


def _raise_failure(status, step, t, dt, what):
    msg = newmark.STATUS_MESSAGES.get(int(status), f"unknown failure code {status}")
    raise SimulationError(
        f"simulation of {what} failed at t = {t[step]:.6g} s (step {step}): {msg}. The response diverged; "
        f"the time step dt = {dt!r} s is probably far too large for this configuration (try a smaller dt)."
    )


def _check_resolution(dt, EI, m_b, L, l, g, check_dt=True):
    """Refuse a time step that cannot resolve the dynamics; warn when it resolves them only coarsely.

    The average-acceleration rule is unconditionally stable, so a huge ``dt`` does not blow up: it gives
    a smooth but wrong answer. We therefore require at least ``MIN_STEPS_PER_PERIOD`` steps per
    fundamental period of the bare girder, ``T1 = 2 pi / ((pi/L)^2 sqrt(EI/m_b))``, and per pendulum
    period ``2 pi sqrt(l/g)`` (``check_dt=False`` lifts this, e.g. for a deliberately rigid girder), and
    warn below ``WARN_STEPS_PER_PERIOD``.
    """
    T1 = 2 * math.pi / ((math.pi / L) ** 2 * math.sqrt(EI / m_b))
    Tp = 2 * math.pi * math.sqrt(l / g)
    T = min(T1, Tp)
    which = "fundamental girder period" if T1 <= Tp else "pendulum period"
    if check_dt and dt > T / MIN_STEPS_PER_PERIOD:
        raise ValueError(
            f"dt = {dt!r} s is invalid: the {which} is {T:.4g} s, and the time step must resolve it with at "
            f"least {MIN_STEPS_PER_PERIOD} steps (allowed range: 0 < dt <= {T / MIN_STEPS_PER_PERIOD:.4g} s). "
            f"Newmark's average-acceleration rule does not blow up for large dt; it silently returns a wrong "
            f"response, which is why this is refused (pass check_dt=False to override)."
        )
    if check_dt and dt > T / WARN_STEPS_PER_PERIOD:
        warnings.warn(
            f"dt = {dt!r} s gives fewer than {WARN_STEPS_PER_PERIOD} steps per {which} ({T:.4g} s): the "
            f"response will be inaccurate",
            stacklevel=3,
        )


def simulate(params: CraneParams | None = None, *, scheme: str = "implicit", x: float | None = None,
             trolley=None, model: str = "moving_mass", check_dt: bool = True) -> Response:
    """Simulate one crossing of the trolley.

    Parameters
    ----------
    params : CraneParams, optional
        The configuration (default: the paper's mean configuration).
    scheme : {"implicit", "paper"}
        ``"implicit"`` (default): consistent Newmark-β with Newton iterations, second order in ``dt``.
        ``"paper"``: Eq. (7) of the paper, matrices frozen at ``t``, first order in ``dt``.
    x : float, optional
        Girder position (m) of the point outputs; default midspan. Other positions: :meth:`Response.at`.
    trolley : object with ``kinematics(t)``, optional
        Trolley motion (:mod:`cranelib.trolley`); default :class:`~cranelib.trolley.ConstantSpeed` at
        ``params.v`` from ``x = 0``.
    model : {"moving_mass", "moving_force"}
        ``"moving_force"`` drops the inertia of trolley and payload from the girder (a moving point
        load ``(m_c + m_p) g``) and lets the pendulum swing from a rigid support.
    check_dt : bool
        Refuse (``ValueError``) a time step with fewer than 4 steps per fundamental girder or pendulum
        period, and warn below 8 (default ``True``).

    Returns
    -------
    Response

    Raises
    ------
    SimulationError
        If the response diverges or becomes non-finite (e.g. for a time step far too large).
    """
    p = CraneParams() if params is None else params
    c = _prepare(p, trolley, x, scheme, model)
    _check_resolution(p.dt, p.EI, p.m_b, p.L, p.l, p.g, check_dt)
    nt, N = c.PH.shape
    outs = tuple(np.empty(nt) for _ in range(4))
    state = tuple(np.empty((nt, N + 1)) for _ in range(3))
    cfg = tuple(float(v) for v in (p.EI, p.m_b, p.m_c, p.m_p, p.l, p.L, p.g, p.theta0, p.dtheta0, MODELS[model]))
    status, step = newmark.integrate_single(cfg, int(newmark.SCHEMES[scheme]), c.tables, _newton(), outs, state)
    if status != 0:
        _raise_failure(status, step, c.t, p.dt, "the configuration")
    w, dw, ddw, th = outs
    U, DU, DDU = state
    return Response(
        t=c.t, x=c.x, displacement=w, velocity=dw, acceleration=ddw, theta=th,
        dtheta=DU[:, 0].copy(), ddtheta=DDU[:, 0].copy(), q=U[:, 1:].copy(), dq=DU[:, 1:].copy(),
        ddq=DDU[:, 1:].copy(), x_c=c.xc, v_c=c.vc, params=p, scheme=scheme, model=model,
    )


def validate_inputs(X) -> np.ndarray:
    """Check a matrix of inputs ``[EI, m_b, m_c, m_p, l]`` (shape ``(ns, 5)``) and return it as float64."""
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] != len(INPUT_NAMES) or X.shape[0] < 1:
        raise ValueError(f"X must have shape (ns, {len(INPUT_NAMES)}) with columns {INPUT_NAMES}, got {X.shape}")
    for j, name in enumerate(INPUT_NAMES):
        col = X[:, j]
        bad = np.flatnonzero(~np.isfinite(col) | (col <= 0))
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"sample {i}: {name} = {float(col[i])!r} is invalid; allowed range: {name} > 0 and finite "
                f"({bad.size} invalid sample(s) in column {name!r}); such samples are rejected, never simulated"
            )
    return np.ascontiguousarray(X)


def simulate_batch(X, base: CraneParams | None = None, *, scheme: str = "implicit", x: float | None = None,
                   trolley=None, model: str = "moving_mass", chunk_size: int | None = None,
                   progress: bool = False, check_dt: bool = True) -> BatchResponse:
    """Simulate many configurations in parallel (numba ``prange``, all cores).

    Parameters
    ----------
    X : array_like, shape (ns, 5)
        Inputs ``[EI, m_b, m_c, m_p, l]`` per configuration (see :func:`cranelib.sample_inputs`). Every
        entry must be positive and finite: a sample with a non-positive value is rejected with a
        ``ValueError``, never simulated.
    base : CraneParams, optional
        Supplies everything but the five inputs (L, v, g, initial conditions, dt, n_modes). Default:
        the paper's mean configuration.
    scheme, x, trolley, model, check_dt
        As in :func:`simulate` (the time-step check uses the stiffest girder and shortest rope).
    chunk_size : int, optional
        Simulate in chunks of this many rows (to show progress); the numbers do not depend on it.
    progress : bool
        Show a progress bar (tqdm) over chunks.

    Returns
    -------
    BatchResponse
        Row ``i`` equals ``simulate(base.with_inputs(X[i]))`` exactly.
    """
    p = CraneParams() if base is None else base
    X = validate_inputs(X)
    c = _prepare(p, trolley, x, scheme, model)
    T1 = (X[:, 1] / X[:, 0]) ** 0.5  # proportional to the fundamental period; check the shortest ones
    i, j = int(np.argmin(T1)), int(np.argmin(X[:, 4]))
    _check_resolution(p.dt, X[i, 0], X[i, 1], p.L, X[j, 4], p.g, check_dt)
    ns = X.shape[0]
    nt = c.PH.shape[0]
    out = {k: np.empty((ns, nt)) for k in ("w", "dw", "ddw", "th")}
    status = np.zeros(ns, dtype=np.int64)
    fail = np.zeros(ns, dtype=np.int64)
    if chunk_size is None:
        chunk_size = ns if not progress else max(1, ns // 20)
    starts = range(0, ns, int(chunk_size))
    if progress:
        from tqdm.auto import tqdm

        starts = tqdm(starts, desc="simulating", unit="chunk", total=math.ceil(ns / chunk_size))
    shared = tuple(float(v) for v in (p.L, p.g, p.theta0, p.dtheta0, MODELS[model]))
    for s0 in starts:
        sl = slice(s0, min(ns, s0 + int(chunk_size)))
        newmark.integrate_batch(
            X[sl], shared, int(newmark.SCHEMES[scheme]), c.tables, _newton(),
            (out["w"][sl], out["dw"][sl], out["ddw"][sl], out["th"][sl]), status[sl], fail[sl],
        )
    bad = np.flatnonzero(status)
    if bad.size:
        i = int(bad[0])
        _raise_failure(status[i], fail[i], c.t, p.dt,
                       f"sample {i} (inputs {dict(zip(INPUT_NAMES, X[i].tolist()))}; {bad.size} sample(s) failed)")
    return BatchResponse(
        t=c.t, X=X, x=c.x, displacement=out["w"], velocity=out["dw"], acceleration=out["ddw"],
        theta=out["th"], base=p, scheme=scheme, model=model,
    )
