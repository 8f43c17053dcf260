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

from .model import residual, sinc, solve_structured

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
    """Integrate one configuration; write the outputs of each step; return ``(status, step)``."""
    nt = PH.shape[0]
    N = PH.shape[1]
    half_mbL = 0.5 * m_b * L
    mcp = m_c + m_p
    k = EI * k_unit
    a0, a1, a2, a3, a4, a5, a6, a7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    w_static = mcp * g * L**3 / (48.0 * EI)
    limit = DEFLECTION_LIMIT * w_static

    dinv = np.empty(N)
    for j in range(N):
        dinv[j] = 1.0 / (half_mbL * a0 + k[j])
    q = np.zeros(N)
    dq = np.zeros(N)
    ddq = np.zeros(N)
    qn = np.empty(N)
    dqn = np.empty(N)
    ddqn = np.empty(N)
    rq = np.empty(N)
    h = np.empty(N)
    w = np.empty(N)
    r = np.empty(N)
    f = np.empty(N)
    dlt = np.empty(N)

    # ---- initial state and consistent initial acceleration: M u''(0) = -(C u' + K u - P)
    th = th0
    dth = dth0
    zero = np.zeros(N)
    r_th, wdd = residual(th, dth, 0.0, q, dq, zero, PH[0], DPH[0], DDPH[0], XD[0], XDD[0],
                         half_mbL, k, m_c, m_p, l, g, coupling, rq)
    sn = math.sin(th)
    for j in range(N):
        r[j] = -coupling * m_p * l * sn * PH[0, j]
        w[j] = coupling * mcp * PH[0, j]
        f[j] = -rq[j]
        h[j] = 1.0 / half_mbL
    ddth = solve_structured(m_p * l * l, r, -coupling * m_p * l * sn, h, PH[0], w, -r_th, f, ddq)

    for n in range(nt):
        if n > 0:
            # ---------------------------------------------------------------- one step n-1 -> n
            thn, dthn, ddthn = th, dth, ddth
            for j in range(N):
                qn[j] = q[j]
                dqn[j] = dq[j]
                ddqn[j] = ddq[j]
            if scheme == 1:
                # the paper's Eq. (7): matrices at t_{n-1}, load at t_n, one linear solve
                m = n - 1
                xd = XD[m]
                xdd = XDD[m]
                sn = math.sin(thn)
                cs = math.cos(thn)
                phA = 0.0  # phi . A_q
                dphB = 0.0  # phi' . B_q
                A_th = a0 * thn + a2 * dthn + a3 * ddthn
                B_th = a1 * thn + a4 * dthn + a5 * ddthn
                for j in range(N):
                    h[j] = a0 * PH[m, j] + 2.0 * a1 * xd * DPH[m, j] + xd * xd * DDPH[m, j] + xdd * DPH[m, j]
                    w[j] = coupling * mcp * h[j]
                    r[j] = -coupling * m_p * l * sn * h[j]
                    Aq = a0 * qn[j] + a2 * dqn[j] + a3 * ddqn[j]
                    Bq = a1 * qn[j] + a4 * dqn[j] + a5 * ddqn[j]
                    phA += PH[m, j] * Aq
                    dphB += DPH[m, j] * Bq
                    f[j] = half_mbL * Aq  # completed below
                s_ = m_p * g * l * sinc(thn) + a0 * m_p * l * l
                c_ = -coupling * m_p * l * (a0 * sn + a1 * cs * dthn)
                coef = coupling * (-m_p * l * sn * A_th + mcp * phA - m_p * l * cs * dthn * B_th
                                   + 2.0 * mcp * xd * dphB)
                for j in range(N):
                    f[j] += mcp * g * PH[n, j] + PH[m, j] * coef
                f_th = (-m_p * l * XDD[n] * cs + m_p * l * l * A_th - coupling * m_p * l * sn * phA
                        - coupling * 2.0 * m_p * l * sn * xd * dphB)
                th = solve_structured(s_, r, c_, dinv, PH[m], w, f_th, f, q)
                ddth = a0 * (th - thn) - a2 * dthn - a3 * ddthn
                dth = dthn + a6 * ddthn + a7 * ddth
                for j in range(N):
                    ddq[j] = a0 * (q[j] - qn[j]) - a2 * dqn[j] - a3 * ddqn[j]
                    dq[j] = dqn[j] + a6 * ddqn[j] + a7 * ddq[j]
            else:
                # consistent implicit Newmark: Newton on the residual at t_n
                xd = XD[n]
                xdd = XDD[n]
                dt = a7 / GAMMA
                th = thn + dt * dthn + 0.5 * dt * dt * ddthn
                for j in range(N):
                    q[j] = qn[j] + dt * dqn[j] + 0.5 * dt * dt * ddqn[j]
                    h[j] = a0 * PH[n, j] + 2.0 * a1 * xd * DPH[n, j] + xd * xd * DDPH[n, j] + xdd * DPH[n, j]
                    w[j] = coupling * mcp * h[j]
                converged = False
                for it in range(maxit):
                    ddth = a0 * (th - thn) - a2 * dthn - a3 * ddthn
                    dth = dthn + a6 * ddthn + a7 * ddth
                    for j in range(N):
                        ddq[j] = a0 * (q[j] - qn[j]) - a2 * dqn[j] - a3 * ddqn[j]
                        dq[j] = dqn[j] + a6 * ddqn[j] + a7 * ddq[j]
                    r_th, wdd = residual(th, dth, ddth, q, dq, ddq, PH[n], DPH[n], DDPH[n], xd, xdd,
                                         half_mbL, k, m_c, m_p, l, g, coupling, rq)
                    sn = math.sin(th)
                    cs = math.cos(th)
                    for j in range(N):
                        r[j] = -coupling * m_p * l * sn * h[j]
                        f[j] = -rq[j]
                    s_ = m_p * l * (l * a0 - coupling * wdd * cs + g * cs - xdd * sn)
                    c_ = -coupling * m_p * l * (a0 * sn + ddth * cs + 2.0 * a1 * dth * cs - dth * dth * sn)
                    dth_ = solve_structured(s_, r, c_, dinv, PH[n], w, -r_th, f, dlt)
                    th += dth_
                    qmax = 0.0
                    dmax = 0.0
                    for j in range(N):
                        q[j] += dlt[j]
                        qmax = max(qmax, abs(q[j]))
                        dmax = max(dmax, abs(dlt[j]))
                    if abs(dth_) <= rtol * abs(th) + atol and dmax <= rtol * qmax + atol:
                        converged = True
                        break
                ddth = a0 * (th - thn) - a2 * dthn - a3 * ddthn
                dth = dthn + a6 * ddthn + a7 * ddth
                for j in range(N):
                    ddq[j] = a0 * (q[j] - qn[j]) - a2 * dqn[j] - a3 * ddqn[j]
                    dq[j] = dqn[j] + a6 * ddqn[j] + a7 * ddq[j]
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
