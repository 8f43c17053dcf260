"""The implemented equations of motion equal the sympy derivation from the paper's energies (Eqs. 2-3)."""

import math

import numpy as np
import pytest

import cranelib as cl
from cranelib.paper.derivation import derive
from cranelib.physics.model import mode_tables, modal_stiffness, system_matrices
from cranelib.physics.newmark import residual, solve_structured


def _random_state(rng, N, L):
    return dict(
        theta=rng.uniform(-0.6, 0.6), dtheta=rng.normal(), ddtheta=rng.normal(),
        q=rng.normal(scale=0.05, size=N), dq=rng.normal(scale=0.3, size=N), ddq=rng.normal(size=N),
        xc=rng.uniform(0, L), dxc=rng.uniform(-1, 1), ddxc=rng.normal(),
    )


def _kernel_residual(p, s, coupling=1.0):
    N = p.n_modes
    ph, dph, ddph = (a[0] for a in mode_tables([s["xc"]], p.L, N))
    rq = np.empty(N)
    r_th, _ = residual(s["theta"], s["dtheta"], s["ddtheta"], s["q"], s["dq"], s["ddq"], ph, dph, ddph,
                       s["dxc"], s["ddxc"], 0.5 * p.m_b * p.L, modal_stiffness(p.EI, p.L, N), p.m_c, p.m_p,
                       p.l, p.g, coupling, rq)
    return np.concatenate([[r_th], rq])


@pytest.mark.parametrize("N", [1, 2, 3])
def test_residual_equals_sympy_derivation(N):
    rng = np.random.default_rng(N)
    f = derive(N).lambdify()
    for _ in range(5):
        p = cl.CraneParams(n_modes=N).with_inputs(cl.CraneParams().inputs() * rng.uniform(0.5, 1.5, 5))
        s = _random_state(rng, N, p.L)
        ref = f((s["theta"], s["q"], s["dtheta"], s["dq"], s["ddtheta"], s["ddq"]), (s["xc"], s["dxc"], s["ddxc"]), p)
        got = _kernel_residual(p, s)
        scale = np.abs(ref).max()
        assert np.abs(got - ref).max() <= 1e-12 * scale


@pytest.mark.parametrize("N", [1, 3, 10])
def test_dense_matrices_reproduce_residual(N):
    """M u'' + C u' + K u - P (dense, the paper's Eq. 4 layout) equals the jitted residual."""
    rng = np.random.default_rng(10 + N)
    p = cl.CraneParams(n_modes=N)
    for _ in range(5):
        s = _random_state(rng, N, p.L)
        M, C, K, P = system_matrices(p, s["theta"], s["dtheta"], s["xc"], s["dxc"], s["ddxc"])
        u = np.concatenate([[s["theta"]], s["q"]])
        du = np.concatenate([[s["dtheta"]], s["dq"]])
        ddu = np.concatenate([[s["ddtheta"]], s["ddq"]])
        dense = M @ ddu + C @ du + K @ u - P
        got = _kernel_residual(p, s)
        assert np.abs(dense - got).max() <= 1e-12 * np.abs(got).max()
        assert np.allclose(M, M.T)


@pytest.mark.parametrize("N", [1, 2, 3])
def test_mass_matrix_equals_sympy(N):
    d = derive(N)
    rng = np.random.default_rng(7)
    p = cl.CraneParams(n_modes=N)
    th, xc = rng.uniform(-0.5, 0.5), rng.uniform(0, p.L)
    S = d.symbols
    subs = {S["m_b"]: p.m_b, S["m_c"]: p.m_c, S["m_p"]: p.m_p, S["l"]: p.l, S["L"]: p.L, S["g"]: p.g, S["EI"]: p.EI,
            d.coords[0]: th, d.x_c: xc}
    Msym = np.array(d.mass_matrix.subs(subs).evalf(), dtype=float)
    M, *_ = system_matrices(p, th, 0.0, xc, 0.0, 0.0)
    assert np.allclose(M, Msym, rtol=1e-13, atol=0)


@pytest.mark.parametrize("N", [1, 4, 10, 25])
def test_structured_solve_matches_dense(N):
    rng = np.random.default_rng(N)
    s, c = rng.uniform(1, 2), rng.normal()
    r, ph, w, fq = (rng.normal(size=N) for _ in range(4))
    d = rng.uniform(1, 3, N)
    fth = rng.normal()
    A = np.zeros((N + 1, N + 1))
    A[0, 0], A[0, 1:], A[1:, 0] = s, r, c * ph
    A[1:, 1:] = np.diag(d) + np.outer(ph, w)
    ref = np.linalg.solve(A, np.concatenate([[fth], fq]))
    q = np.empty(N)
    th = solve_structured(s, r, c, 1.0 / d, ph, w, fth, fq, q)
    assert np.allclose(np.concatenate([[th], q]), ref, rtol=1e-11, atol=1e-12)


def test_mode_tables_derivatives():
    L, N = 6.0, 5
    x = np.linspace(0.1, 5.9, 7)
    h = 1e-5
    ph, dph, ddph = mode_tables(x, L, N)
    php, phm = mode_tables(x + h, L, N)[0], mode_tables(x - h, L, N)[0]
    assert np.allclose(dph, (php - phm) / (2 * h), rtol=1e-8, atol=1e-8)
    assert np.allclose(ddph, (php - 2 * ph + phm) / h**2, rtol=1e-4, atol=1e-4)
    assert np.allclose(modal_stiffness(2.0, L, 2), 2.0 * math.pi**4 * np.array([1, 16]) / (2 * L**3))
