"""The girder in OpenSees (cranelib.fe) against Frýba's series and against cranelib's modal solver.

The FE model and the modal solver discretize the same equations (the paper's energies, misprints corrected)
in space differently (cubic Hermite elements with consistent mass against N sine modes) and in time alike
(Newmark average acceleration at the same dt), so their curves should agree to the spatial discretization
error of each; the tolerances are the issue's (u_max within 0.1 % of Frýba, 0.2 % of the modal solver).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import cranelib as cl
from cranelib.fe import Girder, hermite, simulate_fe
from cranelib.physics.analytic import moving_force_deflection

ROOT = Path(__file__).resolve().parents[2]
P = cl.CraneParams()
#: Frýba's series converges as 1/j^4 at midspan: 60 terms are exact to round-off for these checks.
FRYBA_TERMS = 60


def _rel_l2(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _umax_err(a, b):
    return float(np.max(np.abs(a)) / np.max(np.abs(b)) - 1.0)


def _fryba(p):
    return moving_force_deflection(p.replace(n_modes=FRYBA_TERMS), p.t, p.L / 2)


def test_hermite_shape_functions_interpolate_a_cubic_exactly():
    h, x0 = 0.3, 1.2
    w = lambda x: 1 + 2 * x - 3 * x**2 + 0.5 * x**3  # noqa: E731
    dw = lambda x: 2 - 6 * x + 1.5 * x**2  # noqa: E731
    nodal = np.array([w(x0), dw(x0), w(x0 + h), dw(x0 + h)])
    for xi in (0.0, 0.17, 0.5, 0.91, 1.0):
        N, dN, ddN = hermite(xi, h)
        x = x0 + xi * h
        assert N @ nodal == pytest.approx(w(x), rel=1e-13)
        assert dN @ nodal == pytest.approx(dw(x), rel=1e-12)
        assert ddN @ nodal == pytest.approx(-6 + 3 * x, rel=1e-11)


def test_moving_force_matches_frybas_series_at_40_elements():
    r = simulate_fe(P, n_elements=40, model="moving_force")
    ref = _fryba(P)
    assert abs(_umax_err(r.displacement, ref)) < 1e-3  # measured 8.6e-6
    assert _rel_l2(r.displacement, ref) < 2e-3  # Newmark's phase error at dt = 0.01 s: measured 6e-4
    assert np.all(r.solves[1:] == 1) and np.all(r.contact_force[1:] == (P.m_c + P.m_p) * P.g)


def test_moving_force_error_is_newmarks_and_falls_with_the_time_step():
    """Against Frýba the curve's error is the time step's: the modal solver (60 modes) has the same at each dt.

    Measured (relative L2, FE at 20 elements / modal): dt = 0.04 s 4.939e-3 / 4.939e-3, 0.02 s 1.265e-3 /
    1.266e-3, 0.01 s 4.006e-4 / 4.014e-4 (second order, then slower as the higher modes' share shows).
    """
    errs = []
    for dt in (0.04, 0.02, 0.01):
        p = P.replace(dt=dt)
        ref = _fryba(p)
        fe = _rel_l2(simulate_fe(p, n_elements=20, model="moving_force").displacement, ref)
        modal = _rel_l2(cl.simulate(p.replace(n_modes=FRYBA_TERMS), model="moving_force").displacement, ref)
        assert fe == pytest.approx(modal, rel=0.01), dt
        errs.append(fe)
    assert errs[0] > 3.5 * errs[1] > 3.5 * 2.5 * errs[2], errs


def test_moving_force_converges_in_elements():
    """u_max against Frýba at 10, 20, 40, 80 elements: every mesh within 0.1 %, the finer never worse than 1e-4."""
    ref = _fryba(P)
    errs = {n: _umax_err(simulate_fe(P, n_elements=n, model="moving_force").displacement, ref) for n in (10, 20, 40, 80)}
    assert all(abs(e) < 1e-3 for e in errs.values()), errs  # measured 7.2e-5, -4.4e-6, -8.6e-6, -8.8e-6
    assert all(abs(errs[n]) < 1e-4 for n in (20, 40, 80)), errs


def test_mean_configuration_matches_the_modal_solver():
    fe = simulate_fe(P, n_elements=20)
    m = cl.simulate(P.replace(n_modes=20))
    assert np.array_equal(fe.t, m.t)
    assert abs(_umax_err(fe.displacement, m.displacement)) < 2e-3  # measured 3.4e-7
    assert _rel_l2(fe.displacement, m.displacement) < 1e-4  # measured 1.0e-5
    assert np.max(np.abs(fe.theta - m.theta)) < 1e-6 * np.max(np.abs(m.theta)) + 1e-7  # measured 2.8e-8 rad
    # the coupling is real: the moving mass's curve differs from the moving force's by far more than FE vs modal
    mf = simulate_fe(P, n_elements=20, model="moving_force")
    assert _rel_l2(mf.displacement, m.displacement) > 100 * _rel_l2(fe.displacement, m.displacement)


def test_random_configurations_match_the_modal_solver():
    X = cl.sample_inputs(2, seed=34)
    for mu in X:
        p = P.with_inputs(mu)
        fe = simulate_fe(p, n_elements=10)
        m = cl.simulate(p.replace(n_modes=20))
        assert abs(_umax_err(fe.displacement, m.displacement)) < 2e-3
        assert _rel_l2(fe.displacement, m.displacement) < 1e-3


def test_superposed_iterates_are_opensees_solves_of_their_own():
    """The default iteration (one OpenSees solve per step, the iterates by A^-1) against an OpenSees solve per iterate."""
    a = simulate_fe(P, n_elements=6, iteration="resolve")
    b = simulate_fe(P, n_elements=6)
    assert np.all(b.solves[1:] == 1) and a.solves[1:].mean() > 2 and np.array_equal(a.iterations, b.iterations)
    assert np.max(np.abs(a.displacement - b.displacement)) < 1e-12 * np.max(np.abs(a.displacement))
    assert np.max(np.abs(a.theta - b.theta)) < 1e-13


def test_contact_force_iteration_converges_to_its_tolerance():
    """The step's secant iteration: a looser tolerance changes u_max by about that tolerance, never more."""
    tight = simulate_fe(P, n_elements=10, rtol=1e-12)
    loose = simulate_fe(P, n_elements=10, rtol=1e-6)
    assert tight.iterations[1:].max() <= 4 and loose.iterations[1:].mean() < tight.iterations[1:].mean()
    assert abs(_umax_err(loose.displacement, tight.displacement)) < 1e-6


def test_varying_section_and_elastic_support_match_the_unit_load_method():
    """Static flexibility (dt huge: A -> K) at midspan under a midspan load: stiffer ends EI x 3 on x < 1 m and
    x > 5 m give 79 / (18 EI) (the unit-load integral 2 int_0^{L/2} (x/2)^2 / EI(x) dx), an end spring k adds 1/(4 k)."""
    EI, k = P.EI, 2.0e5
    x = (np.arange(12) + 0.5) * P.L / 12
    ends = np.where((x < 1) | (x > 5), 3.0, 1.0)
    for spring, extra in ((None, 0.0), (k, 1 / (4 * k))):
        G = Girder(EI * ends, P.m_b, P.L, 12, dt=1e6, end_spring=spring).flexibility()
        assert G[3 * 6 + 1, 3 * 6 + 1] == pytest.approx(79 / (18 * EI) + extra, rel=1e-8)
    G = Girder(EI, P.m_b, P.L, 12, dt=1e6).flexibility()
    assert G[3 * 6 + 1, 3 * 6 + 1] == pytest.approx(P.L**3 / (48 * EI), rel=1e-8)


def test_a_varying_section_in_the_coupled_crane():
    """A factor 2 on EI everywhere is the uniform girder of twice the stiffness; stiffer, heavier ends deflect less."""
    a = simulate_fe(P, n_elements=6, section=lambda x: (2.0, 1.0))
    b = simulate_fe(P.replace(EI=2 * P.EI), n_elements=6)
    assert np.max(np.abs(a.displacement - b.displacement)) <= 1e-12 * np.max(np.abs(b.displacement))
    ends = simulate_fe(P, n_elements=6, section=lambda x: (np.where((x < 1) | (x > 5), 3.0, 1.0), 1.2))
    rigid = simulate_fe(P, n_elements=6, end_spring=1e12)
    u = simulate_fe(P, n_elements=6)
    assert np.max(np.abs(ends.displacement)) < 0.99 * np.max(np.abs(u.displacement))
    assert np.max(np.abs(rigid.displacement - u.displacement)) < 1e-6 * np.max(np.abs(u.displacement))


@pytest.mark.parametrize("error, expect", [("ModuleNotFoundError(name)", "cranelib[fe]"),
                                           ("RuntimeError('Failed to import openseespy on Linux.')", "libblas3")])
def test_a_missing_openseespy_is_a_one_line_error_naming_the_extra(error, expect):
    """No openseespy at all, or its Linux library unable to load BLAS / LAPACK (openseespy raises RuntimeError)."""
    code = textwrap.dedent(f"""
        import importlib.abc, sys
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("openseespy", "openseespylinux"):
                    raise {error}
        sys.meta_path.insert(0, Block())
        import cranelib.fe as fe
        try:
            fe.simulate_fe(n_elements=4)
        except ImportError as e:
            print(type(e).__name__ + ": " + str(e))
    """)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env,
                         cwd=ROOT).stdout.strip()
    assert out.startswith("MissingExtraError: ") and expect in out and "\n" not in out, out


@pytest.mark.slow
def test_mesh_and_time_step_convergence_against_the_modal_solver():
    """The coupled crane at 10, 20, 40, 80 elements and dt = 0.02, 0.01, 0.005 s against the modal solver (N = 20)."""
    m = cl.simulate(P.replace(n_modes=20))
    for n in (10, 20, 40, 80):
        fe = simulate_fe(P, n_elements=n)
        assert abs(_umax_err(fe.displacement, m.displacement)) < 2e-3, n
        assert _rel_l2(fe.displacement, m.displacement) < 1e-3, n
    for dt in (0.02, 0.005):
        p = P.replace(dt=dt)
        fe, mm = simulate_fe(p, n_elements=20), cl.simulate(p.replace(n_modes=20))
        assert abs(_umax_err(fe.displacement, mm.displacement)) < 2e-3, dt
        assert _rel_l2(fe.displacement, mm.displacement) < 1e-3, dt


@pytest.mark.slow
def test_200_random_configurations_match_the_modal_solver():
    """200 configurations of ``sample_inputs(200, seed=2023)`` at 10 elements (about 0.3 s each) against N = 20 modes.

    At 20 elements the same 200 gave (2026-12-25): largest |u_max difference| 2.0e-5, median 1.1e-5; relative L2
    of the midspan curve at most 1.14e-5, mean 1.01e-5 (the modal solver's truncation at N = 20; see bench_fe.py).
    At 10 elements the mesh's own error (about 4e-4 in u_max on the mean configuration) dominates.
    """
    X = cl.sample_inputs(200, seed=2023)
    R = cl.simulate_batch(X, base=P.replace(n_modes=20))
    du, l2 = [], []
    for i, mu in enumerate(X):
        fe = simulate_fe(P.with_inputs(mu), n_elements=10)
        du.append(_umax_err(fe.displacement, R.displacement[i]))
        l2.append(_rel_l2(fe.displacement, R.displacement[i]))
    assert np.max(np.abs(du)) < 2e-3, (np.max(np.abs(du)), int(np.argmax(np.abs(du))))
    assert np.max(l2) < 1e-3, np.max(l2)

