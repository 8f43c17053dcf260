"""Quantities of interest against closed forms."""

import numpy as np
import pytest

import cranelib as cl
from cranelib.physics.qoi import quantities, static_midspan_deflection


def test_static_deflection_is_F_L3_over_48_EI():
    p = cl.CraneParams()
    X = np.array([p.inputs(), p.inputs() * [2, 1, 1, 1, 1]])
    F = (p.m_c + p.m_p) * p.g
    np.testing.assert_allclose(static_midspan_deflection(X), [F * p.L**3 / (48 * p.EI), F * p.L**3 / (96 * p.EI)],
                               rtol=1e-15)
    assert static_midspan_deflection(X)[0] == pytest.approx(cl.physics.analytic.static_deflection_exact(p, p.L / 2, p.L / 2))


def test_peak_time_and_daf_of_known_curves():
    p = cl.CraneParams()
    t = np.linspace(0, 15, 1501)
    X = np.tile(p.inputs(), (2, 1))
    us = static_midspan_deflection(X)[0]
    curves = np.vstack([1.3 * us * np.sin(np.pi * t / 15), -0.01 * np.ones_like(t)])
    curves[1, 700] = 0.5 * us
    q = quantities(X, curves, t, acceleration=np.vstack([np.cos(t), -3 * np.ones_like(t)]))
    assert q.u_max[0] == pytest.approx(1.3 * us) and q.t_max[0] == pytest.approx(7.5)
    assert q.daf[0] == pytest.approx(1.3) and q.daf[1] == pytest.approx(0.5) and q.t_max[1] == t[700]
    np.testing.assert_allclose(q.a_max, [1.0, 3.0])
    assert q.as_array().shape == (2, 4) and q.a_max_converged is False


def test_bad_shapes_are_refused():
    X = np.tile(cl.CraneParams().inputs(), (2, 1))
    with pytest.raises(ValueError, match="curves has 3 rows but X has 2"):
        quantities(X, np.zeros((3, 4)), np.arange(4.0))
    with pytest.raises(ValueError, match=r"t must have shape \(4,\)"):
        quantities(X, np.zeros((2, 4)), np.arange(5.0))
