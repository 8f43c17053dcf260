"""Newmark-β time integration of the crane equations (β = 1/4, γ = 1/2: the average-acceleration rule).

Two schemes, both numba-jitted and O(N) per step thanks to :func:`cranelib.model.solve_structured`:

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

This module knows nothing of sampling or of the KL expansion. Status codes returned by the kernels:
0 ok, 1 non-finite state, 2 Newton did not converge, 3 swing angle left ``|theta| < pi/2``,
4 girder deflection beyond ``DEFLECTION_LIMIT`` static deflections.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .model import residual, solve_structured

BETA = 0.25
GAMMA = 0.5
SCHEMES = {"implicit": 0, "paper": 1}
STATUS_MESSAGES = {
    1: "the state became non-finite (NaN or inf)",
    2: "Newton's iteration did not converge",
    3: "the swing angle left the physical range |theta| < pi/2",
    4: "the girder deflection grew beyond 1000 times the static deflection",
}
DEFLECTION_LIMIT = 1000.0


def newmark_constants(dt, beta=BETA, gamma=GAMMA):
    """The eight Newmark constants ``a0..a7`` (see the module docstring)."""
    return np.array(
        [
            1.0 / (beta * dt * dt),
            gamma / (beta * dt),
            1.0 / (beta * dt),
            1.0 / (2.0 * beta) - 1.0,
            gamma / beta - 1.0,
            0.5 * dt * (gamma / beta - 2.0),
            dt * (1.0 - gamma),
            gamma * dt,
        ]
    )


@njit(cache=True)
def _integrate_one(
    EI, m_b, m_c, m_p, l, L, g, th0, dth0, coupling, scheme, a, k_unit,
    PH, DPH, DDPH, XD, XDD, ph_out,
    out_w, out_dw, out_ddw, out_th, store_state, U, DU, DDU, rtol, atol, maxit,
):
    """Integrate one configuration; write the outputs of each step; return ``(status, step)``.

    Every linear system of both schemes has the form (see :mod:`cranelib.model`)::

        s theta + r_h (h . q)             = f_th          r = r_h h
        c theta phi + (D + w_h phi h^T) q = f_q           w = w_h h

    Eliminating ``q = D^-1 f_q - D^-1 phi sigma`` with ``sigma = w_h (h . q) + c theta`` leaves a 2 x 2
    system for ``eta = h . q`` and ``theta``. Each step is then a few fused O(N) passes over the modes
    (the same algebra as :func:`cranelib.model.solve_structured`, which the tests check against a
    dense solve; the batch is also checked against a dense NumPy Newmark in ``benchmarks/``).
    """
    nt = PH.shape[0]
    N = PH.shape[1]
    hb = 0.5 * m_b * L
    mcp = m_c + m_p
    e = coupling
    mpl = m_p * l
    a0, a1, a2, a3, a4, a5, a6, a7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    dt = a7 / GAMMA
    limit = DEFLECTION_LIMIT * mcp * g * L**3 / (48.0 * EI)
    wh = e * mcp

    k = np.empty(N)
    dinv = np.empty(N)
    for j in range(N):
        k[j] = EI * k_unit[j]
        dinv[j] = 1.0 / (hb * a0 + k[j])
    q = np.zeros(N)
    dq = np.zeros(N)
    ddq = np.zeros(N)
    A = np.empty(N)  # a0 q + a2 q' + a3 q''  at the start of the step
    B = np.empty(N)  # paper: a1 q + a4 q' + a5 q'' ; implicit: q' + a6 q''
    G = np.empty(N)
    H = np.empty(N)

    # ---- initial state and consistent initial acceleration: M u''(0) = -(C u' + K u - P)
    th = th0
    dth = dth0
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

    for n in range(nt):
        if n > 0:
            if scheme == 1:
                # ------------------------------------------------ the paper's Eq. (7), frozen at t_{n-1}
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
                ddth = ddth_new
                th = th_new
                for j in range(N):
                    qj = G[j] - dinv[j] * PH[m, j] * sigma
                    ddqj = a0 * qj - A[j]
                    dq[j] = dq[j] + a6 * ddq[j] + a7 * ddqj
                    ddq[j] = ddqj
                    q[j] = qj
            else:
                # ------------------------------------------------ consistent implicit: Newton at t_n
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
                a11 = 1.0 + wh * hp
                converged = False
                for it in range(maxit):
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
                    if abs(d_th) <= rtol * abs(th) + atol and dmax <= rtol * qmax + atol:
                        converged = True
                        break
                ddth = a0 * th - A_th
                dth = B_th + a7 * ddth
                for j in range(N):
                    ddq[j] = a0 * q[j] - A[j]
                    dq[j] = B[j] + a7 * ddq[j]
                if not converged:
                    return 2, n
        # ---------------------------------------------------------------- outputs and checks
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
            U[n, 0] = th
            DU[n, 0] = dth
            DDU[n, 0] = ddth
            for j in range(N):
                U[n, j + 1] = q[j]
                DU[n, j + 1] = dq[j]
                DDU[n, j + 1] = ddq[j]
        if not (math.isfinite(wv) and math.isfinite(dwv) and math.isfinite(ddwv) and math.isfinite(th)
                and math.isfinite(dth) and math.isfinite(ddth)):
            return 1, n
        if abs(th) >= 0.5 * math.pi:
            return 3, n
        if abs(wv) > limit:
            return 4, n
    return 0, nt - 1


@njit(cache=True, parallel=True)
def integrate_batch(
    X, L, g, th0, dth0, coupling, scheme, a, k_unit, PH, DPH, DDPH, XD, XDD, ph_out,
    out_w, out_dw, out_ddw, out_th, status, fail_step, rtol, atol, maxit,
):
    """Integrate every row of ``X = [EI, m_b, m_c, m_p, l]`` (shape ``(ns, 5)``) in parallel.

    Each configuration writes only its own output rows (``out_*[i]``), ``status[i]`` and ``fail_step[i]``.
    """
    ns = X.shape[0]
    N = PH.shape[1]
    for i in prange(ns):
        dummy = np.empty((1, N + 1))
        st, step = _integrate_one(
            X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4], L, g, th0, dth0, coupling, scheme, a, k_unit,
            PH, DPH, DDPH, XD, XDD, ph_out, out_w[i], out_dw[i], out_ddw[i], out_th[i],
            False, dummy, dummy, dummy, rtol, atol, maxit,
        )
        status[i] = st
        fail_step[i] = step


@njit(cache=True)
def integrate_single(
    EI, m_b, m_c, m_p, l, L, g, th0, dth0, coupling, scheme, a, k_unit, PH, DPH, DDPH, XD, XDD, ph_out,
    out_w, out_dw, out_ddw, out_th, U, DU, DDU, rtol, atol, maxit,
):
    """Integrate one configuration and keep the full state ``U, U', U''`` (shape ``(nt, N + 1)``)."""
    return _integrate_one(
        EI, m_b, m_c, m_p, l, L, g, th0, dth0, coupling, scheme, a, k_unit, PH, DPH, DDPH, XD, XDD, ph_out,
        out_w, out_dw, out_ddw, out_th, True, U, DU, DDU, rtol, atol, maxit,
    )
