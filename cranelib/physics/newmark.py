"""Newmark-β time integration of the crane equations (β = 1/4, γ = 1/2: the average-acceleration rule).

Two schemes, both numba-jitted and O(N) per step thanks to :func:`solve_structured`:

``"implicit"`` (default)
    Consistent implicit Newmark: at every step the full nonlinear residual of the equations of motion
    is driven to zero at ``t + Δt`` by Newton's method, with the exact Jacobian
    ``a0 M + a1 C_t + K_t`` (the nonlinearity is only in the swing angle). Second-order accurate in Δt.
``"paper"``
    The scheme of the paper's Eq. (7): ``M, C, K`` frozen at ``t`` (with the state at ``t``), the load
    ``P`` at ``t + Δt``, one linear solve per step, the standard Newmark constants (the paper's Eq. (8)
    misprints ``a1`` and ``a5``). Because the matrices lag by one step the scheme is only first-order
    accurate in Δt for this time-varying system.

Constants: ``a0 = 1/(β Δt²)``, ``a1 = γ/(β Δt)``, ``a2 = 1/(β Δt)``, ``a3 = 1/(2β) - 1``,
``a4 = γ/β - 1``, ``a5 = Δt/2 (γ/β - 2)``, ``a6 = Δt (1 - γ)``, ``a7 = γ Δt``.

Layout: each scheme is its own small step function (:func:`_step_implicit` with :func:`_newton_update`,
:func:`_step_paper`), marched by its own time loop (:func:`_integrate_implicit`, :func:`_integrate_paper`)
and sharing the set-up (:func:`_constants`, :func:`_workspace`, :func:`_initial_state`) and the output
and checks (:func:`_record`). The public kernels are :func:`integrate_single` (one configuration, full
state kept) and :func:`integrate_batch` (``prange`` over configurations, each writing its own rows). Each
is compiled per scheme (:data:`SINGLE`, :data:`BATCH`: the scheme is a constant of the compiled code, so a
call compiles the step of its own scheme only, about half the compile time of both).
Arguments travel as a few tuples (the record layouts are described below). The step functions and the
time loops allocate nothing; they are compiled without reference counting (``_nrt=False``) and the step
functions are inlined into the loops (``inline="always"``), so that the split costs no speed against a
single hand-fused loop. No ``fastmath``: the operations run in the order written, which keeps the
results bit-for-bit reproducible.

This module knows nothing of sampling or of the KL expansion. Status codes returned by the kernels:
0 ok, 1 non-finite state, 2 Newton did not converge, 3 swing angle left ``|theta| < pi/2``,
4 girder deflection beyond ``DEFLECTION_LIMIT`` static deflections.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .schemes import BETA, DEFLECTION_LIMIT, GAMMA, SCHEMES, STATUS_MESSAGES, newmark_constants  # noqa: F401

# ------------------------------------------------------------------------------------------------------
# The model's equations in the solver's form (see :mod:`cranelib.physics.model` for their derivation)
# ------------------------------------------------------------------------------------------------------


@njit(cache=True)
def trolley_vertical_acceleration(q, dq, ddq, ph, dph, ddph, xd, xdd):
    """``w_c''``, the vertical acceleration of the trolley riding on the deflected girder (m/s²)."""
    a = 0.0
    b = 0.0
    c = 0.0
    for j in range(q.shape[0]):
        a += ph[j] * ddq[j]
        b += dph[j] * (2.0 * xd * dq[j] + xdd * q[j])
        c += ddph[j] * q[j]
    return a + b + xd * xd * c


@njit(cache=True)
def residual(th, dth, ddth, q, dq, ddq, ph, dph, ddph, xd, xdd, half_mbL, k, m_c, m_p, l, g, coupling, r_q):
    """Residual of the equations of motion, ``M u'' + C u' + K u - P``.

    Writes the girder part into ``r_q`` (shape ``(N,)``, N) and returns ``(r_theta, w_c'')`` with
    ``r_theta`` in N·m.
    """
    wdd = trolley_vertical_acceleration(q, dq, ddq, ph, dph, ddph, xd, xdd)
    s = math.sin(th)
    c = math.cos(th)
    load = coupling * ((m_c + m_p) * wdd - m_p * l * (ddth * s + dth * dth * c)) - (m_c + m_p) * g
    for j in range(q.shape[0]):
        r_q[j] = half_mbL * ddq[j] + k[j] * q[j] + ph[j] * load
    r_th = m_p * l * (l * ddth - coupling * wdd * s + g * s + xdd * c)
    return r_th, wdd


@njit(cache=True)
def solve_structured(s, r, c, dinv, ph, w, f_th, f_q, q_out):
    """Solve the bordered system with a diagonal-plus-rank-one block in O(N).

    The system is::

        [ s      r^T               ] [theta]   [f_th]
        [ c*phi  diag(d) + phi w^T ] [ q   ] = [f_q ]

    ``s, c`` scalars; ``r, ph, w, f_q`` vectors of length N and ``dinv = 1/d``. Writes ``q`` into
    ``q_out`` and returns ``theta``. Sherman–Morrison for the girder block, a scalar Schur complement
    for theta; about 12 N flops.
    """
    n = ph.shape[0]
    alpha = 0.0
    beta = 0.0
    for j in range(n):
        alpha += w[j] * ph[j] * dinv[j]
        beta += w[j] * f_q[j] * dinv[j]
    den = 1.0 + alpha
    bd = beta / den
    ry0 = 0.0
    rz = 0.0
    for j in range(n):
        dphi = ph[j] * dinv[j]
        y0 = f_q[j] * dinv[j] - dphi * bd
        q_out[j] = y0
        ry0 += r[j] * y0
        rz += r[j] * dphi
    rz /= den
    th = (f_th - ry0) / (s - c * rz)
    ct = c * th / den
    for j in range(n):
        q_out[j] -= ct * ph[j] * dinv[j]
    return th


# ------------------------------------------------------------------------------------------------------
# Records passed to the kernels (plain tuples: numba compiles them to structs, one type per layout, so a
# new parameter value never adds a compiled signature):
#
#   cfg    = (EI, m_b, m_c, m_p, l, L, g, theta0, dtheta0, coupling)      floats, one configuration
#   tables = (a, k_unit, PH, DPH, DDPH, XD, XDD, ph_out)                   shared by a whole batch
#            a: the Newmark constants (8,); k_unit: modal stiffness per unit EI (N,), 1/m³;
#            PH, DPH, DDPH: mode shapes and x-derivatives along the trolley path (nt, N);
#            XD, XDD: trolley speed (m/s) and acceleration (m/s²) (nt,); ph_out: mode shapes at x (N,)
#   newton = (rtol, atol, maxit)                                            implicit scheme only
#   outs   = (w, dw, ddw, theta)         (nt,) each: outputs at x (m, m/s, m/s²) and swing angle (rad)
#   state  = (U, DU, DDU)                (nt, N + 1) each when kept, else (1, N + 1) placeholders
#
# and, inside a kernel,
#
#   con    = (hb, mcp, mpl, wh, dt, limit): m_b L / 2 (kg), m_c + m_p (kg), m_p l (kg·m),
#            coupling (m_c + m_p) (kg), the time step (s) and the deflection bound (m)
#   work   = (k, dinv, q, dq, ddq, A, B, G, H): modal stiffness (N/m), 1 / (a0 hb + k), the modal state
#            and four scratch vectors, all (N,)
#
# Every linear system of both schemes has the form (see :mod:`cranelib.physics.model`)::
#
#     s theta + r_h (h . q)             = f_th          r = r_h h
#     c theta phi + (D + w_h phi h^T) q = f_q           w = w_h h
#
# Eliminating ``q = D^-1 f_q - D^-1 phi sigma`` with ``sigma = w_h (h . q) + c theta`` leaves a 2 x 2
# system for ``eta = h . q`` and ``theta``. Each step is then a few fused O(N) passes over the modes (the
# same algebra as :func:`solve_structured`, which the tests check against a dense solve;
# the batch is also checked against a dense NumPy Newmark in ``benchmarks/``).
# ------------------------------------------------------------------------------------------------------


@njit(cache=True, _nrt=False)
def _constants(cfg, a):
    """The derived constants ``con`` of one configuration (see the record layouts above)."""
    EI, m_b, m_c, m_p, l, L, g, th0, dth0, e = cfg
    hb = 0.5 * m_b * L
    mcp = m_c + m_p
    mpl = m_p * l
    wh = e * mcp
    dt = a[7] / GAMMA
    limit = DEFLECTION_LIMIT * mcp * g * L**3 / (48.0 * EI)
    return hb, mcp, mpl, wh, dt, limit


@njit(cache=True)
def _workspace(cfg, a, k_unit, hb):
    """Modal stiffness, the diagonal inverse ``1 / (a0 hb + k)``, a zero modal state and scratch vectors."""
    EI = cfg[0]
    a0 = a[0]
    N = k_unit.shape[0]
    k = np.empty(N)
    dinv = np.empty(N)
    for j in range(N):
        k[j] = EI * k_unit[j]
        dinv[j] = 1.0 / (hb * a0 + k[j])
    return (k, dinv, np.zeros(N), np.zeros(N), np.zeros(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N))


@njit(cache=True)
def _initial_state(cfg, tables, con, work):
    """``(theta, theta', theta'')`` at ``t = 0``; writes the consistent ``q''(0)`` into ``work``.

    The girder starts at rest (``q = q' = 0``); the accelerations solve ``M u''(0) = -(C u' + K u - P)``.
    """
    m_c, m_p, l, g, th, dth, e = cfg[2], cfg[3], cfg[4], cfg[6], cfg[7], cfg[8], cfg[9]
    PH, DPH, DDPH, XD, XDD = tables[2], tables[3], tables[4], tables[5], tables[6]
    hb, mcp, mpl = con[0], con[1], con[2]
    k, q, dq, ddq = work[0], work[2], work[3], work[4]
    N = q.shape[0]
    rq = np.empty(N)
    r0 = np.empty(N)
    w0 = np.empty(N)
    f0 = np.empty(N)
    m0 = np.empty(N)
    r_th, wdd = residual(th, dth, 0.0, q, dq, ddq, PH[0], DPH[0], DDPH[0], XD[0], XDD[0],
                         hb, k, m_c, m_p, l, g, e, rq)
    sn = math.sin(th)
    for j in range(N):
        r0[j] = -e * mpl * sn * PH[0, j]
        w0[j] = e * mcp * PH[0, j]
        f0[j] = -rq[j]
        m0[j] = 1.0 / hb
    ddth = solve_structured(mpl * l, r0, -e * mpl * sn, m0, PH[0], w0, -r_th, f0, ddq)
    return th, dth, ddth


@njit(cache=True, _nrt=False, inline="always")
def _step_paper(n, th, dth, ddth, cfg, tables, con, work):
    """One step of the paper's Eq. (7) from ``t_{n-1}`` to ``t_n``: matrices frozen at ``t_{n-1}``.

    Updates the modal state in ``work`` and returns the new ``(theta, theta', theta'')``.
    """
    m_p, l, g, e = cfg[3], cfg[4], cfg[6], cfg[9]
    a, PH, DPH, DDPH, XD, XDD = tables[0], tables[2], tables[3], tables[4], tables[5], tables[6]
    hb, mcp, mpl, wh = con[0], con[1], con[2], con[3]
    dinv, q, dq, ddq, A, G = work[1], work[2], work[3], work[4], work[5], work[7]
    a0, a1, a2, a3, a4, a5, a6, a7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    N = q.shape[0]
    m = n - 1
    xd = XD[m]
    xdd = XDD[m]
    sn = math.sin(th)
    cs = math.cos(th)
    sinc = 1.0 - th * th / 6.0 if abs(th) < 1e-4 else sn / th
    A_th = a0 * th + a2 * dth + a3 * ddth
    B_th = a1 * th + a4 * dth + a5 * ddth
    phA = 0.0
    dphB = 0.0
    for j in range(N):
        Aj = a0 * q[j] + a2 * dq[j] + a3 * ddq[j]
        A[j] = Aj
        phA += PH[m, j] * Aj
        dphB += DPH[m, j] * (a1 * q[j] + a4 * dq[j] + a5 * ddq[j])
    coef = e * (-mpl * sn * A_th + mcp * phA - mpl * cs * dth * B_th + 2.0 * mcp * xd * dphB)
    f_th = -mpl * XDD[n] * cs + mpl * l * A_th - e * mpl * sn * (phA + 2.0 * xd * dphB)
    c1 = 2.0 * a1 * xd + xdd
    c2 = xd * xd
    hg = 0.0
    hp = 0.0
    for j in range(N):
        hj = a0 * PH[m, j] + c1 * DPH[m, j] + c2 * DDPH[m, j]
        gj = dinv[j] * (mcp * g * PH[n, j] + hb * A[j] + coef * PH[m, j])
        G[j] = gj
        hg += hj * gj
        hp += hj * dinv[j] * PH[m, j]
    s_ = m_p * g * l * sinc + a0 * mpl * l
    c_ = -e * mpl * (a0 * sn + a1 * cs * dth)
    r_h = -e * mpl * sn
    a11 = 1.0 + wh * hp
    det = a11 * s_ - hp * c_ * r_h
    eta = (hg * s_ - hp * c_ * f_th) / det
    th_new = (a11 * f_th - r_h * hg) / det
    sigma = wh * eta + c_ * th_new
    ddth_new = a0 * th_new - A_th
    dth = dth + a6 * ddth + a7 * ddth_new
    for j in range(N):
        qj = G[j] - dinv[j] * PH[m, j] * sigma
        ddqj = a0 * qj - A[j]
        dq[j] = dq[j] + a6 * ddq[j] + a7 * ddqj
        ddq[j] = ddqj
        q[j] = qj
    return th_new, dth, ddth_new


@njit(cache=True, _nrt=False, inline="always")
def _newton_update(n, th, A_th, B_th, kin, cfg, tables, con, work):
    """One Newton correction of the implicit step at ``t_n``; updates ``q`` in place.

    ``kin = (x_c', x_c'', x_c'^2, h . D^-1 phi, 1 + w_h h . D^-1 phi)`` at ``t_n``. Returns the corrected
    ``theta``, its correction and the largest modal correction and coordinate (m).
    """
    xd, xdd, c2, hp, a11 = kin
    l, g, e = cfg[4], cfg[6], cfg[9]
    a, PH, DPH, DDPH = tables[0], tables[2], tables[3], tables[4]
    hb, mcp, mpl, wh = con[0], con[1], con[2], con[3]
    k, dinv, q, dq, ddq, A, B, H = work[0], work[1], work[2], work[3], work[4], work[5], work[6], work[8]
    a0, a1, a7 = a[0], a[1], a[7]
    N = q.shape[0]
    ddth = a0 * th - A_th
    dth = B_th + a7 * ddth
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    t1 = 0.0
    for j in range(N):
        ddqj = a0 * q[j] - A[j]
        dqj = B[j] + a7 * ddqj
        ddq[j] = ddqj
        dq[j] = dqj
        s1 += PH[n, j] * ddqj
        s2 += DPH[n, j] * (2.0 * xd * dqj + xdd * q[j])
        s3 += DDPH[n, j] * q[j]
        t1 += H[j] * dinv[j] * (hb * ddqj + k[j] * q[j])
    wdd = s1 + s2 + c2 * s3
    sn = math.sin(th)
    cs = math.cos(th)
    load = e * (mcp * wdd - mpl * (ddth * sn + dth * dth * cs)) - mcp * g
    R_th = mpl * (l * ddth - e * wdd * sn + g * sn + xdd * cs)
    s_ = mpl * (l * a0 - e * wdd * cs + g * cs - xdd * sn)
    c_ = -e * mpl * (a0 * sn + ddth * cs + 2.0 * a1 * dth * cs - dth * dth * sn)
    r_h = -e * mpl * sn
    hg = -t1 - hp * load
    det = a11 * s_ - hp * c_ * r_h
    eta = (hg * s_ + hp * c_ * R_th) / det
    d_th = (-a11 * R_th - r_h * hg) / det
    tot = load + wh * eta + c_ * d_th
    th += d_th
    qmax = 0.0
    dmax = 0.0
    for j in range(N):
        dj = -dinv[j] * (hb * ddq[j] + k[j] * q[j] + PH[n, j] * tot)
        q[j] += dj
        qmax = max(qmax, abs(q[j]))
        dmax = max(dmax, abs(dj))
    return th, d_th, dmax, qmax


@njit(cache=True, _nrt=False, inline="always")
def _step_implicit(n, th, dth, ddth, cfg, tables, con, work, newton):
    """One consistent implicit step to ``t_n``: Newton's method on the full residual at ``t_n``.

    Updates the modal state in ``work``; returns ``(theta, theta', theta'', converged)``.
    """
    a, PH, DPH, DDPH, XD, XDD = tables[0], tables[2], tables[3], tables[4], tables[5], tables[6]
    wh, dt = con[3], con[4]
    dinv, q, dq, ddq, A, B, H = work[1], work[2], work[3], work[4], work[5], work[6], work[8]
    rtol, atol, maxit = newton
    a0, a1, a2, a3, a6, a7 = a[0], a[1], a[2], a[3], a[6], a[7]
    N = q.shape[0]
    xd = XD[n]
    xdd = XDD[n]
    c1 = 2.0 * a1 * xd + xdd
    c2 = xd * xd
    A_th = a0 * th + a2 * dth + a3 * ddth
    B_th = dth + a6 * ddth
    th = th + dt * dth + 0.5 * dt * dt * ddth  # predictor
    hp = 0.0
    for j in range(N):
        A[j] = a0 * q[j] + a2 * dq[j] + a3 * ddq[j]
        B[j] = dq[j] + a6 * ddq[j]
        q[j] = q[j] + dt * dq[j] + 0.5 * dt * dt * ddq[j]
        hj = a0 * PH[n, j] + c1 * DPH[n, j] + c2 * DDPH[n, j]
        H[j] = hj
        hp += hj * dinv[j] * PH[n, j]
    kin = (xd, xdd, c2, hp, 1.0 + wh * hp)
    converged = False
    for it in range(maxit):
        th, d_th, dmax, qmax = _newton_update(n, th, A_th, B_th, kin, cfg, tables, con, work)
        if abs(d_th) <= rtol * abs(th) + atol and dmax <= rtol * qmax + atol:
            converged = True
            break
    ddth = a0 * th - A_th
    dth = B_th + a7 * ddth
    for j in range(N):
        ddq[j] = a0 * q[j] - A[j]
        dq[j] = B[j] + a7 * ddq[j]
    return th, dth, ddth, converged


@njit(cache=True, _nrt=False, inline="always")
def _record(n, th, dth, ddth, tables, con, work, outs, store_state, state):
    """Write the outputs of step ``n`` (and the state if kept); return the status code of the checks."""
    ph_out = tables[7]
    limit = con[5]
    q, dq, ddq = work[2], work[3], work[4]
    out_w, out_dw, out_ddw, out_th = outs
    N = q.shape[0]
    wv = 0.0
    dwv = 0.0
    ddwv = 0.0
    for j in range(N):
        wv += ph_out[j] * q[j]
        dwv += ph_out[j] * dq[j]
        ddwv += ph_out[j] * ddq[j]
    out_w[n] = wv
    out_dw[n] = dwv
    out_ddw[n] = ddwv
    out_th[n] = th
    if store_state:
        U, DU, DDU = state
        U[n, 0] = th
        DU[n, 0] = dth
        DDU[n, 0] = ddth
        for j in range(N):
            U[n, j + 1] = q[j]
            DU[n, j + 1] = dq[j]
            DDU[n, j + 1] = ddq[j]
    if not (math.isfinite(wv) and math.isfinite(dwv) and math.isfinite(ddwv) and math.isfinite(th)
            and math.isfinite(dth) and math.isfinite(ddth)):
        return 1
    if abs(th) >= 0.5 * math.pi:
        return 3
    if abs(wv) > limit:
        return 4
    return 0


@njit(cache=True, _nrt=False)
def _integrate_paper(th, dth, ddth, cfg, tables, con, work, outs, store_state, state):
    """March one configuration from its initial state with the paper's scheme; return ``(status, step)``."""
    nt = tables[2].shape[0]
    for n in range(nt):
        if n > 0:
            th, dth, ddth = _step_paper(n, th, dth, ddth, cfg, tables, con, work)
        status = _record(n, th, dth, ddth, tables, con, work, outs, store_state, state)
        if status != 0:
            return status, n
    return 0, nt - 1


@njit(cache=True, _nrt=False)
def _integrate_implicit(th, dth, ddth, cfg, tables, con, work, newton, outs, store_state, state):
    """March one configuration from its initial state with the implicit scheme; return ``(status, step)``."""
    nt = tables[2].shape[0]
    for n in range(nt):
        if n > 0:
            th, dth, ddth, converged = _step_implicit(n, th, dth, ddth, cfg, tables, con, work, newton)
            if not converged:
                return 2, n
        status = _record(n, th, dth, ddth, tables, con, work, outs, store_state, state)
        if status != 0:
            return status, n
    return 0, nt - 1


def _one_kernel(scheme):
    """The jitted integration of one configuration with ``scheme`` (:data:`SCHEMES`), a constant of the code.

    It allocates the workspace and the initial state; the time loops and the steps allocate nothing, so they are
    compiled without reference counting (``_nrt=False``), which keeps the inner loop as lean as a single
    hand-fused kernel. numba prunes the other scheme's branch before compiling (a closure variable is a constant).
    """
    @njit(cache=True)
    def integrate_one(cfg, tables, newton, outs, store_state, state):
        con = _constants(cfg, tables[0])
        work = _workspace(cfg, tables[0], tables[1], con[0])
        th, dth, ddth = _initial_state(cfg, tables, con, work)
        if scheme == 1:
            return _integrate_paper(th, dth, ddth, cfg, tables, con, work, outs, store_state, state)
        return _integrate_implicit(th, dth, ddth, cfg, tables, con, work, newton, outs, store_state, state)

    return integrate_one


_one_implicit, _one_paper = _one_kernel(0), _one_kernel(1)


def _single_kernel(scheme):
    @njit(cache=True)
    def integrate_single(cfg, tables, newton, outs, state):
        if scheme == 1:
            return _one_paper(cfg, tables, newton, outs, True, state)
        return _one_implicit(cfg, tables, newton, outs, True, state)

    return integrate_single


def _batch_kernel(scheme):
    @njit(cache=True, parallel=True)
    def integrate_batch(X, shared, tables, newton, outs, status, fail_step):
        ns = X.shape[0]
        N = tables[2].shape[1]
        L, g, th0, dth0, e = shared
        w, dw, ddw, th = outs
        for i in prange(ns):
            dummy = np.empty((1, N + 1))
            cfg = (X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4], L, g, th0, dth0, e)
            row = (w[i], dw[i], ddw[i], th[i])
            if scheme == 1:
                st, step = _one_paper(cfg, tables, newton, row, False, (dummy, dummy, dummy))
            else:
                st, step = _one_implicit(cfg, tables, newton, row, False, (dummy, dummy, dummy))
            status[i] = st
            fail_step[i] = step

    return integrate_batch


#: The compiled kernels per scheme code (:data:`SCHEMES`): ``SINGLE[code](cfg, tables, newton, outs, state)``,
#: ``BATCH[code](X, shared, tables, newton, outs, status, fail_step)``.
SINGLE = (_single_kernel(0), _single_kernel(1))
BATCH = (_batch_kernel(0), _batch_kernel(1))


def integrate_batch(X, shared, scheme, tables, newton, outs, status, fail_step):
    """Integrate every row of ``X = [EI, m_b, m_c, m_p, l]`` (shape ``(ns, 5)``) in parallel.

    ``shared = (L, g, theta0, dtheta0, coupling)`` completes each row's ``cfg``; ``outs`` holds four
    ``(ns, nt)`` arrays. Each configuration writes only its own output rows (``outs[k][i]``),
    ``status[i]`` and ``fail_step[i]``, so the results do not depend on how a batch is split.
    ``scheme`` picks the compiled kernel (:data:`BATCH`).
    """
    return BATCH[scheme](X, shared, tables, newton, outs, status, fail_step)


def integrate_single(cfg, scheme, tables, newton, outs, state):
    """Integrate one configuration and keep the full state ``state = (U, U', U'')``, each ``(nt, N + 1)``."""
    return SINGLE[scheme](cfg, tables, newton, outs, state)
