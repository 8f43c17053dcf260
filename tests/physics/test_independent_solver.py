"""Cross-check against an independent solver: scipy's DOP853 on the sympy-derived equations, at the paper's kind
of crossing and at speeds whose crossing needs the time-step rule's own step (0.7 and 1.3 m/s over 6 m)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import cranelib as cl
from cranelib.inputs import CraneSpec
from cranelib.paper.derivation import derive


def _dop853(p, t):
    """Midspan deflection and swing angle of configuration ``p`` at times ``t`` by DOP853 (rtol 1e-11)."""
    N = p.n_modes
    f = derive(N).lambdify()

    def rhs(time, y):
        u, du = y[: N + 1], y[N + 1:]
        R = lambda dd: f((u[0], u[1:], du[0], du[1:], dd[0], dd[1:]), (p.v * time, p.v, 0.0), p)
        F = R(np.zeros(N + 1))
        M = np.column_stack([R(e) - F for e in np.eye(N + 1)])
        return np.concatenate([du, np.linalg.solve(M, -F)])

    y0 = np.zeros(2 * (N + 1))
    y0[0], y0[N + 1] = p.theta0, p.dtheta0
    sol = solve_ivp(rhs, (0, p.t_end), y0, method="DOP853", t_eval=t, rtol=1e-11, atol=1e-13)
    assert sol.success
    return sol.y[1:N + 1].T @ np.sin(np.arange(1, N + 1) * np.pi / 2), sol.y[0]


@pytest.mark.parametrize("v", [2.0, 0.7, 1.3])
def test_newmark_matches_dop853_on_derived_equations(v):
    """Within 5e-5 of DOP853, and the difference is Newmark's own second-order error (the rule's step at 2.5 ms,
    then its half), not a modelling difference. 2 m/s: a 3 s crossing that 2.5 ms divides; 0.7 and 1.3 m/s: the
    rule shortens the step (these speeds were refused before it)."""
    coarse = CraneSpec(v=v, theta0=-0.2, dtheta0=0.3, n_modes=3, dt_max=0.0025)  # large swing
    fine = coarse.replace(dt_max=coarse.dt / 2)
    assert fine.n_steps == 2 * coarse.n_steps and (coarse.dt < coarse.dt_max) == (v != 2.0)
    w_ref, th_ref = _dop853(fine.params, fine.params.t[::40])
    err_w, err_th = [], []
    for crane, stride in ((coarse, 20), (fine, 40)):
        r = cl.simulate(crane.params)
        err_w.append(np.abs(r.displacement[::stride] - w_ref).max() / np.abs(w_ref).max())
        err_th.append(np.abs(r.theta[::stride] - th_ref).max() / np.abs(th_ref).max())
    assert err_w[1] < 5e-5 and err_th[1] < 5e-5
    assert 3.5 < err_w[0] / err_w[1] < 4.5 and 3.5 < err_th[0] / err_th[1] < 4.5
