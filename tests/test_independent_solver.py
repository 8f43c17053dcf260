"""Cross-check against an independent solver: scipy's DOP853 on the sympy-derived equations."""

import numpy as np
from scipy.integrate import solve_ivp

import cranelib as cl
from cranelib.paper.derivation import derive


def test_newmark_matches_dop853_on_derived_equations():
    N = 3
    p = cl.CraneParams(n_modes=N, v=2.0, dt=0.00125, theta0=-0.2, dtheta0=0.3)  # 3 s crossing, large swing
    f = derive(N).lambdify()

    def rhs(t, y):
        u, du = y[: N + 1], y[N + 1:]
        xc, dxc = p.v * t, p.v
        R = lambda dd: f((u[0], u[1:], du[0], du[1:], dd[0], dd[1:]), (xc, dxc, 0.0), p)
        F = R(np.zeros(N + 1))
        M = np.column_stack([R(e) - F for e in np.eye(N + 1)])
        return np.concatenate([du, np.linalg.solve(M, -F)])

    y0 = np.zeros(2 * (N + 1))
    y0[0], y0[N + 1] = p.theta0, p.dtheta0
    t = p.t[::40]
    sol = solve_ivp(rhs, (0, p.t_end), y0, method="DOP853", t_eval=t, rtol=1e-11, atol=1e-13)
    assert sol.success
    w_ref = sol.y[1:N + 1].T @ np.sin(np.arange(1, N + 1) * np.pi / 2)
    err_w, err_th = [], []
    for dt, stride in ((0.0025, 20), (0.00125, 40)):
        r = cl.simulate(p.replace(dt=dt))
        err_w.append(np.abs(r.displacement[::stride] - w_ref).max() / np.abs(w_ref).max())
        err_th.append(np.abs(r.theta[::stride] - sol.y[0]).max() / np.abs(sol.y[0]).max())
    assert err_w[1] < 5e-5 and err_th[1] < 5e-5
    # and the difference is Newmark's own second-order error, not a modelling difference
    assert 3.5 < err_w[0] / err_w[1] < 4.5 and 3.5 < err_th[0] / err_th[1] < 4.5
