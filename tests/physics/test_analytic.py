"""The closed-form references themselves: the modal series converges to the Euler–Bernoulli formula."""

import numpy as np
import pytest

import cranelib as cl
from cranelib.physics.analytic import moving_force_deflection, static_deflection_exact, static_deflection_series


@pytest.mark.parametrize("x_load,x", [(3.0, 3.0), (1.2, 4.5), (4.5, 1.2), (2.0, 2.0)])
def test_series_converges_to_exact_static_deflection(x_load, x):
    p = cl.CraneParams()
    exact = static_deflection_exact(p, x_load, x)
    errs = [abs(static_deflection_series(p, x_load, x, N) - exact) / exact for N in (5, 20, 80)]
    assert errs[2] < 1e-5 and errs[0] > errs[1] > errs[2]
    # Maxwell reciprocity
    assert exact == pytest.approx(static_deflection_exact(p, x, x_load), rel=1e-14)


def test_moving_force_series_is_quasi_static_for_a_slow_force():
    p = cl.CraneParams(v=0.001, n_modes=30)
    t = np.array([p.t_end / 2])
    w = moving_force_deflection(p, t, p.L / 2)[0]
    assert w == pytest.approx(static_deflection_exact(p, p.L / 2, p.L / 2), rel=2e-3)
