"""The crane model: mode shapes and the derived equations of motion in a form the solver can use.

Coordinates ``u = [theta, q_1, ..., q_N]``; girder deflection ``w(x, t) = sum_i phi_i(x) q_i(t)`` with
``phi_i(x) = sin(i pi x / L)``, positive downward. With ``x_c(t)`` the prescribed trolley position and

    w_c''  =  sum_i phi_i(x_c) q_i'' + 2 x_c' sum_i phi_i'(x_c) q_i' + x_c'^2 sum_i phi_i''(x_c) q_i
              + x_c'' sum_i phi_i'(x_c) q_i

(the vertical acceleration of the trolley), Lagrange's equations of the energies (paper Eqs. 2–3; see
:mod:`cranelib.paper.derivation`) reduce to

    girder, j = 1..N:  (m_b L / 2) q_j'' + k_j q_j
                       + phi_j(x_c) [ (m_c + m_p)(w_c'' - g) - m_p l (theta'' sin(theta) + theta'^2 cos(theta)) ] = 0
    payload:           m_p l [ l theta'' - w_c'' sin(theta) + g sin(theta) + x_c'' cos(theta) ] = 0

with ``k_j = EI pi^4 j^4 / (2 L^3)``. The bracket in the girder equation is minus the contact force
that the trolley and payload put on the girder.

Written as ``M u'' + C u' + K u = P`` (the paper's Eq. 4 with its K and C in the right places), every
matrix that the Newmark schemes need has the same shape: a diagonal plus a rank-one block for the
girder, ``D + phi h^T``, one payload row and one payload column proportional to ``phi``. The linear
systems are therefore solved in O(N) by :func:`cranelib.physics.newmark.solve_structured` (Sherman–Morrison plus
a Schur complement) instead of a dense O(N^3) solve. The jitted forms of these equations
(:func:`~cranelib.physics.newmark.residual`, ...) live with the solver, so that this module needs no numba.

``coupling`` (1.0 or 0.0) switches the interaction terms on or off: 0.0 is the *moving-force*
idealisation, in which the girder only feels the weight ``(m_c + m_p) g`` of a moving point load and the
pendulum swings from a rigid support.
"""

from __future__ import annotations

import math

import numpy as np


def mode_tables(x, L, n_modes):
    """Mode shapes and their x-derivatives at the positions ``x`` (m).

    Returns
    -------
    phi, dphi, ddphi : ndarray, shape ``(len(x), n_modes)``
        ``sin(i pi x/L)``, ``(i pi/L) cos(i pi x/L)`` (1/m) and ``-(i pi/L)^2 sin(i pi x/L)`` (1/m²).
    """
    x = np.asarray(x, dtype=float).reshape(-1, 1)
    kappa = np.arange(1, n_modes + 1) * math.pi / L
    arg = x * kappa
    s, c = np.sin(arg), np.cos(arg)
    return (np.ascontiguousarray(s), np.ascontiguousarray(kappa * c), np.ascontiguousarray(-(kappa**2) * s))


def modal_stiffness(EI, L, n_modes):
    """Modal stiffnesses ``k_j = EI pi^4 j^4 / (2 L^3)``, N/m (generalized, for unit-amplitude sines)."""
    j = np.arange(1, n_modes + 1, dtype=float)
    return EI * math.pi**4 * j**4 / (2.0 * L**3)


def system_matrices(params, theta, dtheta, x, xd, xdd, coupling=1.0):
    """Dense ``M, C, K, P`` of Eq. (4) at one state (NumPy, for tests and the book; not used by the solver).

    The nonlinear terms are split as the paper's Eq. (7) needs them: ``K_theta_theta = m_p g l sinc(theta)``
    and the centripetal payload force ``m_p l theta'^2 cos(theta) phi`` sits in ``C`` (column theta), so that
    ``M u'' + C u' + K u - P`` equals :func:`cranelib.physics.newmark.residual` exactly.

    Returns
    -------
    M, C, K : ndarray, shape ``(N + 1, N + 1)``
    P : ndarray, shape ``(N + 1,)``
    """
    p = params
    N = p.n_modes
    ph, dph, ddph = (a[0] for a in mode_tables([x], p.L, N))
    k = modal_stiffness(p.EI, p.L, N)
    mcp = p.m_c + p.m_p
    s, c = math.sin(theta), math.cos(theta)
    e = coupling
    M = np.zeros((N + 1, N + 1))
    C = np.zeros_like(M)
    K = np.zeros_like(M)
    P = np.zeros(N + 1)
    M[0, 0] = p.m_p * p.l**2
    M[0, 1:] = M[1:, 0] = -e * p.m_p * p.l * s * ph
    M[1:, 1:] = 0.5 * p.m_b * p.L * np.eye(N) + e * mcp * np.outer(ph, ph)
    C[0, 1:] = -e * 2.0 * p.m_p * p.l * s * xd * dph
    C[1:, 0] = -e * p.m_p * p.l * c * dtheta * ph
    C[1:, 1:] = e * 2.0 * mcp * xd * np.outer(ph, dph)
    K[0, 0] = p.m_p * p.g * p.l * (math.sin(theta) / theta if theta != 0 else 1.0)
    K[0, 1:] = -e * p.m_p * p.l * s * (xd**2 * ddph + xdd * dph)
    K[1:, 1:] = np.diag(k) + e * mcp * np.outer(ph, xd**2 * ddph + xdd * dph)
    P[0] = -p.m_p * p.l * xdd * c
    P[1:] = mcp * p.g * ph
    return M, C, K, P


def energy(params, theta, dtheta, q, dq, x, xd):
    """Total mechanical energy ``T + V`` (J) of the paper's Eqs. (2)–(3) along a trajectory.

    Parameters
    ----------
    params : CraneParams
    theta, dtheta : array, shape ``(nt,)``
    q, dq : array, shape ``(nt, N)``
    x, xd : array, shape ``(nt,)``
        Trolley position and speed.
    """
    p = params
    N = q.shape[1]
    ph, dph, _ = mode_tables(x, p.L, N)
    w = np.sum(ph * q, axis=1)
    dw = xd * np.sum(dph * q, axis=1) + np.sum(ph * dq, axis=1)
    T = (
        0.25 * p.m_b * p.L * np.sum(dq**2, axis=1)
        + 0.5 * p.m_c * (xd**2 + dw**2)
        + 0.5 * p.m_p * ((xd + dtheta * p.l * np.cos(theta)) ** 2 + (dw - dtheta * p.l * np.sin(theta)) ** 2)
    )
    k = modal_stiffness(p.EI, p.L, N)
    V = 0.5 * np.sum(k * q**2, axis=1) - p.m_c * p.g * w - p.m_p * p.g * (w + p.l * (np.cos(theta) - 1.0))
    return T + V
