"""Simulation drivers: :func:`simulate` (one configuration) and :func:`simulate_batch` (many, in parallel).

These are the Python wrappers around the jitted kernels of :mod:`cranelib.physics.newmark`. They validate the
inputs, refuse a call that would not fit in memory before allocating anything, coerce every argument to
a fixed type (float64 scalars, contiguous writable float64 arrays) so that a new parameter value never
triggers a recompilation, precompute the mode-shape tables along the trolley path (shared by all
configurations of a batch), run long batches in short chunks (so that Ctrl-C takes effect within about a
second), turn a kernel failure into a :class:`SimulationError` that says what failed and whether a
smaller time step would help, and check the response against the range of the model
(:class:`PhysicalValidityWarning`).

The result records and the one batch file format live in :mod:`cranelib.physics.response`, the checks of a call
and of its result (time step, physical validity) in :mod:`cranelib.physics.checks`; the public names are in
:mod:`cranelib.physics`.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from . import solver
from .._common.validation import as_positive_int, as_real, check_memory
from .model import modal_stiffness, mode_tables
from .params import INPUT_NAMES, CraneParams
from .trolley import ConstantSpeed, trolley_kinematics
from .checks import (
    MODELS, MAX_DEFLECTION_PER_SPAN, MAX_SWING_ANGLE, MIN_STEPS_PER_PERIOD, VALIDITY, WARN_STEPS_PER_PERIOD,
    PhysicalValidityError, PhysicalValidityWarning, SimulationError, _check_choice, _check_flag, _check_options,
    _check_positions, _check_resolution, _check_validity, _periods, _validity_problems
)
from .response import BatchResponse, Response
from .schemes import (DEFLECTION_LIMIT, KEEP_BITS, LANES, MAX_MODES, RANGE_BIT, SCHEMES, STATUS_MESSAGES,
                      newmark_constants)
from .._common import validation as _validation  # looked up at call time: tests stand in for the machine's memory


#: Newton tolerances of the implicit scheme (relative to the state, absolute in m or rad).
NEWTON_RTOL = 1e-10
NEWTON_ATOL = 1e-15
NEWTON_MAXIT = 25


#: A batch runs in compiled chunks of about this many seconds, so that Ctrl-C is honoured quickly.
CHUNK_SECONDS = 0.25
#: Size of the first chunk of a batch, in configuration-steps times (modes + 2); the time it takes
#: sizes the next chunks. The paper's 1000-sample Monte Carlo (1.8e7) runs in one chunk.
FIRST_CHUNK_WORK = 2.0e7
#: Largest re-run (steps times (modes + 2)) that a failure diagnosis may make (see SimulationError).
DIAGNOSIS_MAX_WORK = 5.0e7

#: Calls that plan to allocate less than this (bytes) skip the memory check (reading the free memory
#: costs more than such a call's arrays could ever matter).
MEMORY_CHECK_ABOVE = 64 * 2**20


def memory_guard(what, p: CraneParams, ns=None, n_curves=4):
    """Refuse, before anything is allocated, a call whose arrays would not fit in the available memory."""
    nt, N = p.n_steps + 1, p.n_modes
    tables = 8.0 * nt * (3 * N + 4)
    steps = f"{nt} time steps (t_end = L/v = {p.t_end:.6g} s, dt = {p.dt!r} s)"
    if ns is None:
        need = tables + 8.0 * nt * (6 * N + 9)
        if need < MEMORY_CHECK_ABOVE:
            return
        check_memory(what, need, f"{steps} x (9 N + 13) x 8 bytes with N = {N} modes: outputs, state and "
                     "mode tables", "use a larger dt, a faster trolley (larger v) or fewer n_modes")
        return
    per_row = 8.0 * nt * n_curves
    need = tables + ns * (per_row + 8.0 * 7)
    if need < MEMORY_CHECK_ABOVE:
        return
    avail = _validation.available_memory_bytes()
    k = int((_validation.MEMORY_FRACTION * avail - tables) // per_row) if avail else 0
    advice = (f"simulate X in chunks of at most {k} rows (simulate_batch(X[i:i + {k}]) for i in "
              f"range(0, {ns}, {k})), use fewer samples, or a larger dt" if k >= 1 else
              "even one sample does not fit: use a larger dt, a faster trolley (larger v) or fewer n_modes")
    check_memory(what, need, f"{ns} samples x {steps} x {n_curves} outputs x 8 bytes + mode tables {nt} x {N} x 3 "
                 "x 8 bytes", advice, available=avail)


# ----------------------------------------------------------------------------------------- preparation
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
    motion: object  # the trolley motion

    @property
    def tables(self):
        """The kernels' ``tables`` record (see :mod:`cranelib.physics.newmark`)."""
        return (self.a, self.k_unit, self.PH, self.DPH, self.DDPH, self.vc, self.ac, self.ph_out)


def _f64(a):
    """A C-contiguous, aligned, writable float64 array (one compiled kernel type whatever the source)."""
    return np.require(a, dtype=np.float64, requirements=("C", "A", "W"))


def _tables(motion, t, L, n_modes, x, dt) -> _Prepared:
    xc, vc, ac = trolley_kinematics(motion, t, L)
    PH, DPH, DDPH = mode_tables(xc, L, n_modes)
    ph_out = mode_tables([x], L, n_modes)[0][0]
    return _Prepared(t=t, x=x, xc=xc, vc=_f64(vc), ac=_f64(ac), PH=_f64(PH), DPH=_f64(DPH), DDPH=_f64(DDPH),
                     ph_out=_f64(ph_out), a=_f64(newmark_constants(dt)),
                     k_unit=_f64(modal_stiffness(1.0, L, n_modes)), motion=motion)


def _check_call(p, trolley, x, scheme, model):
    if not isinstance(p, CraneParams):
        raise TypeError(f"params must be a CraneParams, got {type(p).__name__}")
    _check_choice("scheme", scheme, SCHEMES)
    _check_choice("model", model, MODELS)
    x = p.L / 2 if x is None else as_real("x", x, unit="m")
    _check_positions(np.array([x]), p.L)
    return x


def _prepare(p: CraneParams, trolley, x, scheme, model) -> _Prepared:
    x = _check_call(p, trolley, x, scheme, model)
    motion = ConstantSpeed(p.v) if trolley is None else trolley
    return _tables(motion, p.t, p.L, p.n_modes, x, p.dt)


def _newton():
    return (float(NEWTON_RTOL), float(NEWTON_ATOL), int(NEWTON_MAXIT))


def _cfg(inputs, p: CraneParams, model):
    """The kernels' ``cfg`` record: ``inputs = [EI, m_b, m_c, m_p, l]`` plus the rest of ``p``."""
    return tuple(float(v) for v in (*inputs, p.L, p.g, p.theta0, p.dtheta0, MODELS[model]))


def _shared(p: CraneParams, model):
    return tuple(float(v) for v in (p.L, p.g, p.theta0, p.dtheta0, MODELS[model]))


# --------------------------------------------------------------------------------- failures, validity
def _failure_detail(status, step, values, cfg, x):
    """What the kernel's check found at ``step``, with the quantity and its value (``values``: the outputs
    ``(w, w', w'', theta)`` at that step)."""
    w, dw, ddw, th = values
    if status == 1:
        for name, v, unit in (("deflection", w, "m"), ("velocity", dw, "m/s"), ("acceleration", ddw, "m/s²"),
                              ("swing angle theta", th, "rad")):
            if not math.isfinite(v):
                where = "" if name.startswith("swing") else f" at x = {x:.6g} m"
                return f"the state became non-finite (NaN or inf): {name}{where} = {v!r} {unit}"
        return "the state became non-finite (NaN or inf): the swing rate theta' or theta''"
    if status == 2:
        return (f"Newton's iteration did not converge in {NEWTON_MAXIT} iteration(s) (rtol = {NEWTON_RTOL}, "
                f"atol = {NEWTON_ATOL})")
    if status == 3:
        return (f"the swing angle left the physical range |theta| < pi/2: theta = {th:.6g} rad (the payload "
                f"would rise above the trolley and the rope go slack)")
    if status == 4:
        EI, m_c, m_p, L, g = cfg[0], cfg[2], cfg[3], cfg[5], cfg[6]
        limit = DEFLECTION_LIMIT * (m_c + m_p) * g * L**3 / (48.0 * EI)
        return (f"the girder deflection grew beyond {DEFLECTION_LIMIT:g} times the static deflection: "
                f"|w| = {abs(w):.6g} m at x = {x:.6g} m, bound {limit:.6g} m")
    return STATUS_MESSAGES.get(int(status), f"unknown failure code {status}")


def _retry_finer(cfg, scheme, c: _Prepared, L, n_modes, dt, step, t_end):
    """Re-run a failed configuration with a finer step up to just past the failure.

    Returns ``(dt_try, status, t_fail)`` (``status`` 0: it passed that point), or a string saying why
    the check was skipped.
    """
    t_fail = step * dt
    T = min(_periods(cfg[0], cfg[1], L, cfg[4], cfg[6]))
    dt_try = min(dt / 4.0, T / WARN_STEPS_PER_PERIOD)
    K = max(1, math.ceil(t_end / dt_try - 1e-9))
    dt_try = t_end / K  # divides the crossing, so the grid ends on t_end
    m = min(K, math.ceil(min(t_end, t_fail + 2.0 * dt) / dt_try - 1e-9)) + 1
    if m * (n_modes + 2) > DIAGNOSIS_MAX_WORK:
        return f"a re-run with dt = {dt_try:.4g} s up to t = {t_fail:.6g} s would take too long"
    t = np.linspace(0.0, K * dt_try, K + 1)[:m]
    try:
        ct = _tables(c.motion, t, L, n_modes, c.x, dt_try)
    except ValueError as exc:
        return f"the trolley motion could not be evaluated on a finer grid ({exc})"
    outs = tuple(np.empty((1, m)) for _ in range(4))
    status, fail = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
    X = _f64(np.array([cfg[:5]]))
    solver.run("batch", int(scheme), X, tuple(cfg[5:]), ct.tables, _newton(), outs, status, fail)
    return dt_try, int(status[0]), float(t[fail[0]])


def _raise_failure(status, step, c: _Prepared, p: CraneParams, cfg, scheme, values, what, sample=None):
    t_fail = float(c.t[step])
    detail = _failure_detail(status, step, values, cfg, c.x)
    diag = _retry_finer(cfg, scheme, c, p.L, p.n_modes, p.dt, step, float(c.t[-1]))
    if isinstance(diag, str):
        advice = f"Could not check whether a smaller time step helps: {diag}."
    else:
        dt_try, st2, t2 = diag
        if st2 == 0:
            advice = (f"With dt = {dt_try:.4g} s the same configuration runs past that time, so the time step "
                      f"dt = {p.dt!r} s is too large for it: use dt <= {dt_try:.4g} s.")
        else:
            advice = (f"With dt = {dt_try:.4g} s it fails too (at t = {t2:.6g} s: "
                      f"{STATUS_MESSAGES.get(st2, st2)}), so a smaller time step does not help: the "
                      f"configuration itself is outside the model's range")
            advice += (f" (or the Newton settings, NEWTON_MAXIT = {NEWTON_MAXIT}, are too tight)." if st2 == 2
                       else ".")
    raise SimulationError(f"simulation of {what} failed at t = {t_fail:.6g} s (step {step}): {detail}. {advice}",
                          status=int(status), time=t_fail, sample=sample)


# ----------------------------------------------------------------------------------------------- drivers
def simulate(params: CraneParams | None = None, *, scheme: str = "implicit", x: float | None = None,
             trolley=None, model: str = "moving_mass", check_dt: bool = True, validity: str = "warn") -> Response:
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
        Trolley motion (:mod:`cranelib.physics.trolley`); default :class:`~cranelib.physics.trolley.ConstantSpeed` at
        ``params.v`` from ``x = 0``.
    model : {"moving_mass", "moving_force"}
        ``"moving_force"`` drops the inertia of trolley and payload from the girder (a moving point
        load ``(m_c + m_p) g``) and lets the pendulum swing from a rigid support.
    check_dt : bool
        Refuse (``ValueError``) a time step with fewer than 4 steps per fundamental girder or pendulum
        period, and warn below 8 (default ``True``).
    validity : {"warn", "raise", "ignore"}
        What to do when the response leaves the range of the model: a peak ``|deflection|`` at ``x``
        beyond ``L/10`` (:data:`MAX_DEFLECTION_PER_SPAN`; small-deflection beam theory) or a peak
        ``|theta|`` beyond ``pi/3`` rad (:data:`MAX_SWING_ANGLE`; taut rope). ``"warn"`` (default) issues
        a :class:`PhysicalValidityWarning`, ``"raise"`` raises :class:`PhysicalValidityError`.

    Returns
    -------
    Response

    Raises
    ------
    SimulationError
        If the response diverges or becomes non-finite. The message names the quantity and the bound
        that failed and, from a re-run with a finer step, whether a smaller ``dt`` would help.
    ValueError
        Bad arguments, or arrays that would not fit in the available memory (then before anything
        is allocated).
    """
    p = CraneParams() if params is None else params
    check_dt = _check_options(validity, check_dt)
    _check_call(p, trolley, x, scheme, model)
    memory_guard("simulate", p)
    c = _prepare(p, trolley, x, scheme, model)
    _check_resolution(p.dt, p.EI, p.m_b, p.L, p.l, p.g, check_dt)
    nt, N = c.PH.shape
    outs = tuple(np.empty(nt) for _ in range(4))
    state = tuple(np.empty((nt, N + 1)) for _ in range(3))
    cfg = _cfg(p.inputs(), p, model)
    code = int(SCHEMES[scheme])
    status, step = solver.run("single", code, cfg, c.tables, _newton(), outs, state)
    if status != 0:
        _raise_failure(status, step, c, p, cfg, code, tuple(o[step] for o in outs), "the configuration")
    w, dw, ddw, th = outs
    _check_validity(w, th, p.L, c.x, validity)
    U, DU, DDU = state
    return Response(
        t=c.t, x=c.x, displacement=w, velocity=dw, acceleration=ddw, theta=th,
        dtheta=DU[:, 0].copy(), ddtheta=DDU[:, 0].copy(), q=U[:, 1:].copy(), dq=DU[:, 1:].copy(),
        ddq=DDU[:, 1:].copy(), x_c=c.xc, v_c=c.vc, params=p, scheme=scheme, model=model,
    )


def validate_inputs(X) -> np.ndarray:
    """Check a matrix of inputs ``[EI, m_b, m_c, m_p, l]`` (shape ``(ns, 5)``) and return it as float64."""
    raw = np.asarray(X)
    if raw.dtype.kind not in "iuf":
        raise ValueError(f"X has dtype {raw.dtype}; allowed: an array of real numbers (not bool, not object)")
    X = raw.astype(np.float64, copy=False)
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
    return _f64(X)


#: The curves :func:`simulate_batch` can keep (its default ``outputs``), and its kernels.
CURVES = ("displacement", "velocity", "acceleration", "theta")
KERNELS = {"lanes": 0, "reference": 1, "lanes_fast": 2}


def _check_outputs(outputs) -> int:
    """The lanes kernel's ``keep`` bit mask of ``outputs`` (names of :data:`cranelib.physics.lanes.KEEP_BITS`)."""
    names = (outputs,) if isinstance(outputs, str) else outputs
    try:
        names = tuple(names)
    except TypeError:
        names = (outputs,)
    allowed = ", ".join(KEEP_BITS)
    if not names:
        raise ValueError(f"outputs = {outputs!r} is empty; allowed: one or more of {allowed}")
    keep = 0
    for k in names:
        if not isinstance(k, str) or k not in KEEP_BITS:
            raise ValueError(f"outputs = {outputs!r} is invalid: {k!r}; allowed: one or more of {allowed}")
        keep |= KEEP_BITS[k]
    return keep


def _chunks(ns, row_work, cap):
    """Yield ``(start, stop)`` row ranges of about :data:`CHUNK_SECONDS` each; send back each chunk's time."""
    rows = max(1, min(ns, cap, int(FIRST_CHUNK_WORK // max(row_work, 1))))
    i = 0
    while i < ns:
        n = min(rows, ns - i)
        elapsed = yield i, i + n
        i += n
        rate = n / max(elapsed, 1e-6)
        rows = max(1, min(cap, 4 * n, int(rate * CHUNK_SECONDS)))


def _exact_sincos(kernel: str) -> int:
    """0 for ``"lanes_fast"`` (the lanes kernel's inline sin/cos), else 1 (the library's: bit for bit)."""
    return int(kernel != "lanes_fast")


def _run_chunked(X, shared, code, tables, run, cap, progress):
    """Run the batch kernel over ``X`` in chunks of about :data:`CHUNK_SECONDS` (at most ``cap`` rows).

    ``run = (kernel, keep, outs, peak, last, status, fail)``: ``kernel`` a name of :data:`KERNELS`; the
    reference writes all four curves (``keep``, ``peak`` and ``last`` are the lanes kernel's). Between
    chunks Python gets control back, so a Ctrl-C (KeyboardInterrupt) takes effect there.
    """
    kernel, keep, outs, peak, last, status, fail = run
    ns = X.shape[0]
    nt, N = tables[2].shape
    newton = _newton()
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=ns, desc="simulating", unit="config")
    try:
        chunks = _chunks(ns, nt * (N + 2), cap)
        s0, s1 = next(chunks)
        while True:
            t0 = time.perf_counter()
            part = tuple(o[s0:s1] if o.shape[0] == ns else o for o in outs)
            if kernel == "reference":
                solver.run("batch", code, X[s0:s1], shared, tables, newton, part, status[s0:s1], fail[s0:s1])
            else:
                solver.run("lanes", code, X[s0:s1], shared, tables, newton, keep, part, tuple(a[s0:s1] for a in peak),
                           last[s0:s1], status[s0:s1], fail[s0:s1], LANES, _exact_sincos(kernel))
            if bar is not None:
                bar.update(s1 - s0)
            try:
                s0, s1 = chunks.send(time.perf_counter() - t0)
            except StopIteration:
                break
    finally:
        if bar is not None:
            bar.close()


def simulate_batch(X, base: CraneParams | None = None, *, scheme: str = "implicit", x: float | None = None,
                   trolley=None, model: str = "moving_mass", chunk_size: int | None = None,
                   progress: bool = False, check_dt: bool = True, validity: str = "warn",
                   outputs=CURVES, kernel: str = "lanes") -> BatchResponse:
    """Simulate many configurations in parallel (numba ``prange``, all cores).

    Parameters
    ----------
    X : array_like, shape (ns, 5)
        Inputs ``[EI, m_b, m_c, m_p, l]`` per configuration (N·m², kg/m, kg, kg, m; see
        :func:`cranelib.sample_inputs`). Every entry must be positive and finite: a sample with a
        non-positive value is rejected with a ``ValueError``, never simulated.
    base : CraneParams, optional
        Supplies everything but the five inputs (L, v, g, initial conditions, dt, n_modes). Default:
        the paper's mean configuration.
    scheme, x, trolley, model, check_dt
        As in :func:`simulate` (the time-step check uses the stiffest girder and shortest rope).
    chunk_size : int, optional
        At most this many rows per compiled call. Whatever it is, a long batch runs in chunks of about
        :data:`CHUNK_SECONDS` of work, so that Ctrl-C stops it within about a second; the numbers do
        not depend on the chunks (each row is integrated on its own).
    progress : bool
        Show a progress bar (tqdm) over the configurations.
    validity : {"warn", "raise", "ignore"}
        As in :func:`simulate`; the message names how many samples leave the model's range and the
        first and the largest of them (whatever the outputs: the kernel keeps the peaks it needs).
    outputs : sequence of str
        What to keep, any of ``"displacement", "velocity", "acceleration", "theta"`` (the curves at ``x``,
        each ``(ns, nt)``) and ``"peak"`` (``u_max`` and ``t_max`` per row, without any curve). Default:
        the four curves. A curve not asked for is never written (``None`` in the result), so
        ``("displacement",)`` or ``("peak",)`` needs a quarter or none of the curves' memory.
    kernel : {"lanes", "reference", "lanes_fast"}
        ``"lanes"`` (default): :mod:`cranelib.physics.lanes`, :data:`cranelib.physics.lanes.LANES`
        configurations per SIMD block, the same numbers bit for bit (tested); ``"reference"``:
        :func:`cranelib.physics.newmark.integrate_batch`, one configuration at a time, always the four
        curves; ``"lanes_fast"``: the lanes with an inline vectorized sin/cos (within 1 ulp of the
        library's, :func:`cranelib.physics.lanes.sincos`), not bit for bit: the curves move as much as
        the reference's own move under a one-ulp change of an input (up to ~1e-11 relative in velocity
        and acceleration, ~1e-12 in deflection and swing; see :mod:`cranelib.physics.lanes`). More than
        :data:`cranelib.physics.lanes.MAX_MODES` modes always use the reference.

    Returns
    -------
    BatchResponse
        Row ``i`` equals ``simulate(base.with_inputs(X[i]))`` exactly (except with ``"lanes_fast"``).

    Raises
    ------
    SimulationError
        If a configuration fails (the first failing sample is named, with the count of failures).
    ValueError
        Bad arguments, or arrays that would not fit in the available memory (then before anything
        is allocated, with the largest chunk that fits).
    """
    p = CraneParams() if base is None else base
    check_dt = _check_options(validity, check_dt)
    progress = _check_flag("progress", progress)
    cap = None if chunk_size is None else as_positive_int("chunk_size", chunk_size)
    _check_call(p, trolley, x, scheme, model)
    keep = _check_outputs(outputs)
    _check_choice("kernel", kernel, KERNELS)
    if kernel != "reference" and p.n_modes > MAX_MODES:
        kernel = "reference"
    n_curves = 4 if kernel == "reference" else sum(1 for k in CURVES if keep & KEEP_BITS[k])
    shape = np.shape(X)
    if len(shape) == 2 and shape[0] >= 1:
        memory_guard("simulate_batch", p, ns=shape[0], n_curves=n_curves)
    X = validate_inputs(X)
    c = _prepare(p, trolley, x, scheme, model)
    T1 = (X[:, 1] / X[:, 0]) ** 0.5  # proportional to the fundamental period; check the shortest ones
    i, j = int(np.argmin(T1)), int(np.argmin(X[:, 4]))
    _check_resolution(p.dt, X[i, 0], X[i, 1], p.L, X[j, 4], p.g, check_dt)
    ns = X.shape[0]
    nt, N = c.PH.shape
    wanted = [kernel == "reference" or bool(keep & KEEP_BITS[k]) for k in CURVES]
    outs = tuple(np.empty((ns, nt)) if on else np.empty((1, 1)) for on in wanted)
    if kernel != "reference" and validity != "ignore":
        keep |= RANGE_BIT  # the validity check's peaks, whatever curves are kept
    peak = (np.empty(ns), np.zeros(ns, dtype=np.int64), np.empty(ns), np.empty(ns))
    last = np.empty((ns, 4))
    status = np.zeros(ns, dtype=np.int64)
    fail = np.zeros(ns, dtype=np.int64)
    code = int(SCHEMES[scheme])
    _run_chunked(X, _shared(p, model), code, c.tables, (kernel, keep, outs, peak, last, status, fail),
                 ns if cap is None else cap, progress)
    bad = np.flatnonzero(status)
    if bad.size:
        i = int(bad[0])
        values = tuple(o[i, fail[i]] for o in outs) if kernel == "reference" else tuple(last[i])
        _raise_failure(status[i], fail[i], c, p, _cfg(X[i], p, model), code, values,
                       f"sample {i} (inputs {dict(zip(INPUT_NAMES, X[i].tolist()))}; {bad.size} sample(s) failed)",
                       sample=i)
    w, dw, ddw, th = (o if on else None for o, on in zip(outs, wanted))
    if kernel == "reference":
        wanted = [bool(keep & KEEP_BITS[k]) for k in CURVES]
        if keep & KEEP_BITS["peak"]:
            peak = (np.max(w, axis=1), np.argmax(w, axis=1))
    if kernel == "reference":
        _check_validity(w, th, p.L, c.x, validity, batch=True)
    else:
        _check_validity(None, None, p.L, c.x, validity, batch=True, peaks=peak[2:])
    u_max, t_max = (peak[0], c.t[peak[1]]) if keep & KEEP_BITS["peak"] else (None, None)
    w, dw, ddw, th = (o if on else None for o, on in zip((w, dw, ddw, th), wanted))
    return BatchResponse(
        t=c.t, X=X, x=c.x, displacement=w, velocity=dw, acceleration=ddw, theta=th, base=p, scheme=scheme,
        model=model, u_max=u_max, t_max=t_max,
    )


def warmup(schemes=("implicit", "paper"), kernels=("simulate", "lanes")) -> dict:
    """Compile (or load from numba's cache) the solver's kernels, so that a first simulation compiles nothing.

    The install (``make venv``) runs it once; numba keeps the machine code in its cache (``__pycache__`` beside
    the sources, or ``NUMBA_CACHE_DIR``), where every later process finds it.

    Parameters
    ----------
    schemes : sequence of {"implicit", "paper"}
        The schemes to prepare (default both: the calls default to ``"implicit"``, the book uses ``"paper"`` too).
    kernels : sequence of {"simulate", "lanes", "reference", "lanes_fast"}
        ``"simulate"``: :func:`simulate`'s kernel; the others: :func:`simulate_batch`'s ``kernel=``.

    Returns
    -------
    dict
        ``{(kernel, scheme): seconds}``, what each took (compiling, or loading from the cache).
    """
    allowed = ("simulate", *KERNELS)
    for name, values, ok in (("schemes", schemes, SCHEMES), ("kernels", kernels, allowed)):
        bad = [v for v in ([values] if isinstance(values, str) else values) if v not in ok]
        if bad:
            raise ValueError(f"{name} = {values!r} is invalid: {bad[0]!r}; allowed: any of {', '.join(ok)}")
    p = CraneParams(n_modes=2)  # a short run: the kernels' types do not depend on the sizes
    times = {}
    for kernel in kernels:
        for scheme in schemes:
            t0 = time.perf_counter()
            if kernel == "simulate":
                simulate(p, scheme=scheme, validity="ignore")
            else:
                simulate_batch(p.inputs()[None, :], base=p, scheme=scheme, validity="ignore", kernel=kernel)
            times[(kernel, scheme)] = time.perf_counter() - t0
    return times
