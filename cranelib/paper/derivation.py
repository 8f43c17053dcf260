"""Symbolic derivation of the crane's equations of motion from the paper's energies (Eqs. 2–3).

The generalized coordinates are ``u = [theta, q_1, ..., q_N]``: the payload swing angle and the modal
coordinates of the girder deflection ``w(x, t) = sum_i sin(i pi x / L) q_i(t)`` (positive downward).
The trolley position ``x_c(t)`` is prescribed (rheonomic constraint), so it enters as a known function
of time with velocity ``x_c'`` and acceleration ``x_c''``.

Lagrange's equations ``d/dt dT/du' - dT/du + dV/du = 0`` are formed with sympy. The result is split
into the part linear in the accelerations, ``M(u, t) u''``, and the rest ``F(u, u', t)``:
``M u'' + F = 0``. This module is the ground truth that :mod:`cranelib.physics.model` is tested against, and
chapter 1 of the book prints it. It knows nothing of numba or of time stepping.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp


@dataclass(frozen=True)
class Derivation:
    """The symbolic equations of motion for ``n_modes`` girder modes.

    Attributes
    ----------
    n_modes : int
    t : sympy.Symbol
    coords : list of sympy expressions
        ``[theta(t), q_1(t), ..., q_N(t)]``.
    x_c : sympy expression
        The prescribed trolley position ``x_c(t)``.
    T, V : sympy expressions
        Kinetic and potential energy (paper Eqs. 2 and 3).
    equations : sympy.Matrix
        The Lagrange residuals ``d/dt dL/du' - dL/du``, shape ``(N + 1, 1)``, in the order of ``coords``.
    mass_matrix : sympy.Matrix
        ``M = d(equations)/d(u'')``, shape ``(N + 1, N + 1)``.
    remainder : sympy.Matrix
        ``F = equations - M u''`` (no accelerations of the coordinates left in it).
    symbols : dict
        The parameter symbols ``EI, m_b, m_c, m_p, l, L, g``.
    """

    n_modes: int
    t: sp.Symbol
    coords: list
    x_c: sp.Expr
    T: sp.Expr
    V: sp.Expr
    equations: sp.Matrix
    mass_matrix: sp.Matrix
    remainder: sp.Matrix
    symbols: dict

    def plain(self):
        """The equations with plain symbols in place of the time functions.

        Returns
        -------
        equations : list of sympy expressions
            The ``N + 1`` Lagrange residuals, expanded.
        symbols : dict
            The parameter symbols plus ``theta, dtheta, ddtheta`` (symbols), ``q, dq, ddq`` (tuples of
            N symbols) and ``x_c, dx_c, ddx_c``.
        """
        n = self.n_modes
        th, dth, ddth = sp.symbols("theta dtheta ddtheta")
        q = sp.symbols(f"q1:{n + 1}")
        dq = sp.symbols(f"dq1:{n + 1}")
        ddq = sp.symbols(f"ddq1:{n + 1}")
        X, dX, ddX = sp.symbols("x_c dx_c ddx_c")
        t = self.t
        subs = {}
        # replace the highest derivatives first
        for c, s1, s2 in zip(self.coords, (dth,) + dq, (ddth,) + ddq):
            subs[c.diff(t, 2)] = s2
            subs[c.diff(t)] = s1
        subs[self.x_c.diff(t, 2)] = ddX
        subs[self.x_c.diff(t)] = dX
        E = self.equations.subs(subs)
        E = E.subs({c: s for c, s in zip(self.coords, (th,) + q)}).subs(self.x_c, X)
        S = dict(self.symbols, theta=th, dtheta=dth, ddtheta=ddth, q=q, dq=dq, ddq=ddq, x_c=X, dx_c=dX, ddx_c=ddX)
        return [sp.expand(e) for e in E], S

    def lambdify(self):
        """Numerical residual ``R(u, u', u'', x_c, x_c', x_c'', params) = M u'' + F``.

        Returns a function ``f(state, trolley, params)`` returning an ``(N + 1,)`` array: ``state`` is
        ``(theta, q, dtheta, dq, ddtheta, ddq)`` (rad, m, ... with ``q``, ``dq``, ``ddq`` sequences of length N),
        ``trolley`` is ``(x_c, x_c', x_c'')`` (m, m/s, m/s²) and ``params`` a :class:`~cranelib.CraneParams`
        (its ``EI, m_b, m_c, m_p, l, L, g``).
        """
        import numpy as np

        E, S = self.plain()
        args = [S[k] for k in ("theta", "q", "dtheta", "dq", "ddtheta", "ddq", "x_c", "dx_c", "ddx_c",
                               "EI", "m_b", "m_c", "m_p", "l", "L", "g")]
        f = sp.lambdify(args, E, modules="numpy")

        def residual(state, trolley, params):
            theta, q, dtheta, dq, ddtheta, ddq = state
            p = params
            return np.array(f(theta, list(q), dtheta, list(dq), ddtheta, list(ddq), *trolley,
                              p.EI, p.m_b, p.m_c, p.m_p, p.l, p.L, p.g), dtype=float)

        return residual


@lru_cache(maxsize=8)
def derive(n_modes: int = 2) -> Derivation:
    """Derive the equations of motion of the crane with ``n_modes`` girder modes (Eqs. 2–3 → Eq. 4).

    Parameters
    ----------
    n_modes : int
        Number of sine modes N (>= 1). The derivation is symbolic, so keep N small (<= 6).

    Returns
    -------
    Derivation
    """
    if int(n_modes) != n_modes or n_modes < 1:
        raise ValueError(f"n_modes = {n_modes!r} is invalid; allowed: an integer >= 1")
    n = int(n_modes)
    t = sp.Symbol("t", real=True)
    EI, m_b, m_c, m_p, l, L, g = sp.symbols("EI m_b m_c m_p l L g", positive=True)
    x = sp.Symbol("x", real=True)
    theta = sp.Function("theta")(t)
    q = [sp.Function(f"q{i}")(t) for i in range(1, n + 1)]
    x_c = sp.Function("x_c")(t)

    phi = [sp.sin(i * sp.pi * x / L) for i in range(1, n + 1)]
    # girder deflection under the trolley, positive downward (Eq. 1 at x = x_c(t))
    w_c = sum(p.subs(x, x_c) * qi for p, qi in zip(phi, q))
    dw_c = sp.diff(w_c, t)  # = x_c' sum phi_i'(x_c) q_i + sum phi_i(x_c) q_i'
    dxc = sp.diff(x_c, t)
    dth = sp.diff(theta, t)

    # kinetic energy, Eq. (2): girder (modal, orthogonality of sines) + trolley + payload
    T = (
        sp.Rational(1, 4) * m_b * L * sum(sp.diff(qi, t) ** 2 for qi in q)
        + sp.Rational(1, 2) * m_c * (dxc**2 + dw_c**2)
        + sp.Rational(1, 2) * m_p * ((dxc + dth * l * sp.cos(theta)) ** 2 + (dw_c - dth * l * sp.sin(theta)) ** 2)
    )
    # potential energy, Eq. (3): bending + weights (deflection positive downward)
    V = (
        EI * sp.pi**4 / (4 * L**3) * sum((i + 1) ** 4 * qi**2 for i, qi in enumerate(q))
        - m_c * g * w_c
        - m_p * g * (w_c + l * (sp.cos(theta) - 1))
    )
    Lag = T - V
    coords = [theta] + q
    eqs = []
    for c in coords:
        dc = sp.diff(c, t)
        eqs.append(sp.expand(sp.diff(sp.diff(Lag, dc), t) - sp.diff(Lag, c)))
    E = sp.Matrix(eqs)
    acc = [sp.diff(c, t, 2) for c in coords]
    M = E.jacobian(acc)
    F = sp.expand(E - M * sp.Matrix(acc))
    # sanity: no accelerations of the coordinates remain in F
    for a in acc:
        assert not any(fi.has(a) for fi in F)
    return Derivation(
        n_modes=n, t=t, coords=coords, x_c=x_c, T=T, V=V, equations=E,
        mass_matrix=M, remainder=F,
        symbols=dict(EI=EI, m_b=m_b, m_c=m_c, m_p=m_p, l=l, L=L, g=g),
    )
