"""Closed-form references for the girder (used by the tests and the verification chapter).

They know nothing of the solver: each is a formula of the beam theory the model reduces to.
"""

from __future__ import annotations

import math

import numpy as np

from .model import modal_stiffness, mode_tables


def static_deflection_exact(p, x_load, x):
    """Static deflection (m) at ``x`` of the simply supported girder under ``F = (m_c + m_p) g`` at ``x_load``.

    Euler–Bernoulli closed form; at midspan under a midspan load it is ``F L^3 / (48 EI)``.
    """
    F = (p.m_c + p.m_p) * p.g
    a, b = (x_load, x) if x_load >= x else (x, x_load)  # a >= b
    # deflection at b of a beam with the load at a (a >= b), and symmetric for the other side
    return F * (p.L - a) * b * (p.L**2 - (p.L - a) ** 2 - b**2) / (6 * p.EI * p.L)


def static_deflection_series(p, x_load, x, n_modes=None):
    """The same static deflection from ``n_modes`` sine modes: ``sum_i F phi_i(x_load) phi_i(x) / k_i`` (m)."""
    N = p.n_modes if n_modes is None else int(n_modes)
    F = (p.m_c + p.m_p) * p.g
    ph_a = mode_tables([x_load], p.L, N)[0][0]
    ph_x = mode_tables([x], p.L, N)[0][0]
    return float(np.sum(F * ph_a * ph_x / modal_stiffness(p.EI, p.L, N)))


def moving_force_deflection(p, t, x):
    """Frýba's series: a constant force ``F = (m_c + m_p) g`` crossing an undamped simply supported beam at ``v``.

    ``u(x, t) = sum_j 2F/(m_b L) / (w_j^2 - W_j^2) (sin W_j t - W_j/w_j sin w_j t) sin(j pi x / L)`` with
    ``W_j = j pi v / L`` and ``w_j`` the natural frequencies (``p.n_modes`` terms), the beam at rest at
    ``t = 0`` with the force entering at ``x = 0``. Returns the deflection (m) on ``t`` (s).
    """
    F = (p.m_c + p.m_p) * p.g
    j = np.arange(1, p.n_modes + 1)
    om = p.natural_frequencies()
    Om = j * math.pi * p.v / p.L
    tt = np.asarray(t, dtype=float)[:, None]
    q = 2 * F / (p.m_b * p.L) / (om**2 - Om**2) * (np.sin(Om * tt) - Om / om * np.sin(om * tt))
    return q @ np.sin(j * math.pi * x / p.L)
