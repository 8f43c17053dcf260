"""The paper's equations as printed (Eq. 5), integrated as the paper integrates them (Eq. 7): what its
misprints do to the response (chapter 1) and to the KL expansion of the response (chapter 3).

:func:`printed_matrices` assembles ``M, C, K, P`` of Eq. (5) exactly as printed, with a choice of which
misprints to keep (see :data:`MISPRINTS`), for a batch of configurations at one time step;
:func:`integrate_printed` advances them with the paper's scheme (matrices and state frozen at ``t``, load at
``t + Δt``, the correct Newmark constants), batched over configurations with a dense solve. With no
misprint kept it is the derived model, and it then reproduces ``simulate(..., scheme="paper")`` (tested):
the integrator is checked, so that differences come from the printed terms alone.

The printed ``P_q`` lacks ``g``: integrating it literally loads the girder with ``(m_c + m_p)`` newtons
instead of ``(m_c + m_p) g``, a deflection ~10 times too small. ``"as_printed_with_g"`` keeps every
other misprint and restores ``g``, the reading under which the printed equations can produce the
paper's Fig. 3 at all; ``"g_missing"`` keeps only the missing ``g``.
"""

from __future__ import annotations

import math

import numpy as np

from ..physics.model import modal_stiffness, mode_tables
from ..physics.newmark import newmark_constants
from ..physics.params import INPUT_NAMES, CraneParams
from ..physics.trolley import ConstantSpeed, trolley_kinematics

__all__ = ["MISPRINTS", "printed_matrices", "integrate_printed"]

#: Which misprints of Eq. (5) each variant keeps.
MISPRINTS = {
    "none": frozenset(),
    "g_missing": frozenset({"g"}),
    "as_printed_with_g": frozenset({"factor2", "i3", "C_theta_q", "C_q_theta"}),
    "as_printed": frozenset({"factor2", "i3", "C_theta_q", "C_q_theta", "g"}),
}


def _check_variant(variant: str) -> frozenset:
    if variant not in MISPRINTS:
        raise ValueError(f"variant = {variant!r} is invalid; allowed: {sorted(MISPRINTS)}")
    return MISPRINTS[variant]


def printed_matrices(X, params: CraneParams, theta, dtheta, x, xd, xdd, variant: str = "as_printed_with_g"):
    """Dense ``M, C, K, P`` of Eq. (5) for a batch: ``X`` (n, 5) inputs, ``theta``/``dtheta`` (n,) the swing
    state (rad, rad/s), ``x, xd, xdd`` the trolley position (m), speed and acceleration at this time.

    Returns arrays of shape ``(n, N+1, N+1)`` (M, C, K) and ``(n, N+1)`` (P); unknowns ``[theta, q_1..q_N]``.
    """
    keep = _check_variant(variant)
    X = np.asarray(X, dtype=float)
    EI, m_b, m_c, m_p, l = (X[:, k] for k in range(len(INPUT_NAMES)))
    N, L, g = params.n_modes, params.L, params.g
    n = X.shape[0]
    ph, dph, ddph = (a[0] for a in mode_tables([x], L, N))
    i = np.arange(1, N + 1)
    mcp = m_c + m_p
    s, c = np.sin(theta), np.cos(theta)
    f2 = 2.0 if "factor2" in keep else 1.0
    M = np.zeros((n, N + 1, N + 1))
    C, K = np.zeros_like(M), np.zeros_like(M)
    P = np.zeros((n, N + 1))
    M[:, 0, 0] = m_p * l * l
    M[:, 0, 1:] = M[:, 1:, 0] = -f2 * (m_p * l * s)[:, None] * ph
    M[:, 1:, 1:] = (0.5 * m_b * L)[:, None, None] * np.eye(N) + f2 * mcp[:, None, None] * np.outer(ph, ph)
    if "C_theta_q" in keep:  # printed: x_c for x_c', cos for sin
        C[:, 0, 1:] = -2.0 * (m_p * l * x * c)[:, None] * dph
    else:
        C[:, 0, 1:] = -2.0 * (m_p * l * xd * s)[:, None] * dph
    if "C_q_theta" in keep:  # printed: a theta' coupling in place of the centripetal force
        C[:, 1:, 0] = -2.0 * (m_p * l * x * s)[:, None] * dph
    else:
        C[:, 1:, 0] = -(m_p * l * c * dtheta)[:, None] * ph
    C[:, 1:, 1:] = (2.0 * mcp * xd)[:, None, None] * np.outer(ph, dph)
    with np.errstate(invalid="ignore", divide="ignore"):
        sinc = np.where(theta != 0, np.sin(theta) / np.where(theta != 0, theta, 1.0), 1.0)
    K[:, 0, 0] = m_p * g * l * sinc
    K[:, 0, 1:] = -f2 * (m_p * l * s)[:, None] * (xd**2 * ddph + xdd * dph)
    power = 3 if "i3" in keep else 4
    stiff = (EI * math.pi**4 / (2 * L**3))[:, None] * (i.astype(float) ** power)
    K[:, 1:, 1:] = stiff[:, :, None] * np.eye(N) + f2 * mcp[:, None, None] * np.outer(ph, xd**2 * ddph + xdd * dph)
    P[:, 0] = -m_p * l * xdd * c
    P[:, 1:] = (mcp * (1.0 if "g" in keep else g))[:, None] * ph
    return M, C, K, P


def integrate_printed(X, params: CraneParams | None = None, variant: str = "as_printed_with_g",
                      x_out: float | None = None, chunk: int = 2000) -> dict:
    """Integrate a variant of Eq. (5) with the paper's Eq. (7) for each row of ``X`` (n, 5).

    Returns ``{"t", "displacement" (n, nt), "theta" (n, nt)}``: midspan (or ``x_out``) deflection in m and
    swing angle in rad. Non-finite results (a printed system that diverges) are kept as NaN and reported
    by the caller; nothing is silently replaced.
    """
    p = CraneParams() if params is None else params
    _check_variant(variant)
    X = np.atleast_2d(np.asarray(X, dtype=float))
    t = p.t
    xc, vc, ac = trolley_kinematics(ConstantSpeed(p.v), t, p.L)
    a = newmark_constants(p.dt)
    ph_out = mode_tables([p.L / 2 if x_out is None else float(x_out)], p.L, p.n_modes)[0][0]
    out_w = np.empty((X.shape[0], t.size))
    out_th = np.empty_like(out_w)
    for s0 in range(0, X.shape[0], chunk):
        sl = slice(s0, s0 + chunk)
        w, th = _integrate_chunk(X[sl], p, variant, xc, vc, ac, a, ph_out)
        out_w[sl], out_th[sl] = w, th
    return {"t": t, "displacement": out_w, "theta": out_th}


def _integrate_chunk(X, p, variant, xc, vc, ac, a, ph_out):
    n, N = X.shape[0], p.n_modes
    u = np.zeros((n, N + 1))
    u[:, 0] = p.theta0
    du = np.zeros_like(u)
    du[:, 0] = p.dtheta0
    M, C, K, P = printed_matrices(X, p, u[:, 0], du[:, 0], xc[0], vc[0], ac[0], variant)
    rhs = P - np.einsum("nij,nj->ni", C, du) - np.einsum("nij,nj->ni", K, u)
    ddu = np.linalg.solve(M, rhs[..., None])[..., 0]
    w = np.empty((n, xc.size))
    th = np.empty_like(w)
    w[:, 0], th[:, 0] = u[:, 1:] @ ph_out, u[:, 0]
    for k in range(1, xc.size):
        # Eq. (7): M, C, K and the state frozen at t, the load P at t + dt (the paper's scheme)
        M, C, K, _ = printed_matrices(X, p, u[:, 0], du[:, 0], xc[k - 1], vc[k - 1], ac[k - 1], variant)
        P1 = printed_matrices(X, p, u[:, 0], du[:, 0], xc[k], vc[k], ac[k], variant)[3]
        Kt = K + a[0] * M + a[1] * C
        Pt = (P1 + np.einsum("nij,nj->ni", M, a[0] * u + a[2] * du + a[3] * ddu)
              + np.einsum("nij,nj->ni", C, a[1] * u + a[4] * du + a[5] * ddu))
        u1 = np.linalg.solve(Kt, Pt[..., None])[..., 0]
        ddu1 = a[0] * (u1 - u) - a[2] * du - a[3] * ddu
        du = du + a[6] * ddu + a[7] * ddu1
        u, ddu = u1, ddu1
        w[:, k], th[:, k] = u[:, 1:] @ ph_out, u[:, 0]
    return w, th
