"""The simulation API: batch equals single, reproducibility, outputs, and clear errors."""

import importlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cranelib as cl

ROOT = Path(__file__).resolve().parents[2]

simmod = importlib.import_module("cranelib.physics.simulate")

P0 = cl.CraneParams()


def test_response_shapes_and_initial_conditions():
    r = cl.simulate()
    assert r.t.shape == (1501,) and r.t[-1] == pytest.approx(15.0)
    for a in (r.displacement, r.velocity, r.acceleration, r.theta):
        assert a.shape == (1501,) and np.all(np.isfinite(a))
    assert r.q.shape == (1501, 10)
    assert r.theta[0] == -0.01 and r.dtheta[0] == 0 and np.all(r.q[0] == 0) and np.all(r.dq[0] == 0)
    # deflection positive downward: the girder sags under the trolley
    assert r.displacement[750] > 0.15
    # consistent initial acceleration: the pendulum starts with theta'' = -g sin(theta0)/l
    assert r.ddtheta[0] == pytest.approx(-P0.g * np.sin(P0.theta0) / P0.l, rel=1e-12)


def test_outputs_at_other_positions():
    r = cl.simulate()
    w, v, a = r.at(P0.L / 2)
    assert np.allclose(w, r.displacement) and np.allclose(v, r.velocity) and np.allclose(a, r.acceleration)
    r2 = cl.simulate(x=1.5)
    assert np.allclose(r.at(1.5)[0], r2.displacement, rtol=1e-12, atol=1e-15)
    W = r.at([1.0, 3.0])[0]
    assert W.shape == (1501, 2)
    # velocity is the time derivative of displacement (trapezoidal relation of Newmark, gamma = 1/2)
    dw = np.diff(r.displacement) / P0.dt
    assert np.allclose(dw, 0.5 * (r.velocity[1:] + r.velocity[:-1]), rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match=r"x = .* allowed range: 0 <= x <= L"):
        r.at(7.0)
    with pytest.raises(ValueError, match="allowed range"):
        cl.simulate(x=-1.0)


@pytest.mark.parametrize("scheme", ["implicit", "paper"])
def test_batch_equals_single_and_is_reproducible(scheme):
    X = cl.sample_inputs(12, seed=2023)
    R = cl.simulate_batch(X, base=P0, scheme=scheme)
    assert R.displacement.shape == (12, 1501) and R.theta.shape == (12, 1501)
    for i in (0, 5, 11):
        r = cl.simulate(P0.with_inputs(X[i]), scheme=scheme)
        for name in ("displacement", "velocity", "acceleration", "theta"):
            assert np.array_equal(getattr(R, name)[i], getattr(r, name)), name
    R2 = cl.simulate_batch(X, base=P0, scheme=scheme, chunk_size=5)
    assert np.array_equal(R.displacement, R2.displacement)
    R3 = cl.simulate_batch(cl.sample_inputs(12, seed=2023), base=P0, scheme=scheme)
    assert np.array_equal(R.acceleration, R3.acceleration)


def test_batch_rejects_bad_samples():
    X = cl.sample_inputs(4, seed=1)
    X[2, 0] = -1.0
    with pytest.raises(ValueError, match=r"sample 2: EI = -1.0 is invalid; allowed range: EI > 0"):
        cl.simulate_batch(X)
    X[2, 0] = np.nan
    with pytest.raises(ValueError, match="EI = nan"):
        cl.simulate_batch(X)
    with pytest.raises(ValueError, match=r"shape \(ns, 5\)"):
        cl.simulate_batch(np.ones((3, 4)))


def test_bad_options():
    with pytest.raises(ValueError, match="scheme = 'rk4' is invalid"):
        cl.simulate(scheme="rk4")
    with pytest.raises(ValueError, match="model = 'x' is invalid"):
        cl.simulate(model="x")
    with pytest.raises(ValueError, match="trolley position leaves the girder"):
        cl.simulate(trolley=cl.ConstantSpeed(v=1.0))


def test_too_large_time_step_is_refused():
    with pytest.raises(ValueError, match=r"dt = 0.5 s is invalid: the fundamental girder period is 1.38 s"):
        cl.simulate(P0.replace(dt=0.5))
    with pytest.raises(ValueError, match="dt = 0.5 s is invalid"):
        cl.simulate_batch(cl.sample_inputs(3, seed=0), base=P0.replace(dt=0.5))
    with pytest.raises(ValueError, match="pendulum period"):
        cl.simulate(P0.replace(dt=0.25, l=0.05))
    with pytest.warns(UserWarning, match="fewer than 8 steps"):
        cl.simulate(P0.replace(dt=0.25))


def test_divergence_raises_not_nan(monkeypatch):
    # Newton starved of iterations cannot converge: the failure must surface as an error, not a NaN curve
    with monkeypatch.context() as m:
        m.setattr(simmod, "NEWTON_MAXIT", 1)
        with pytest.raises(cl.SimulationError, match=r"failed at t = .* Newton's iteration did not converge"):
            cl.simulate()
        with pytest.raises(cl.SimulationError, match=r"sample 0 .* failed"):
            cl.simulate_batch(cl.sample_inputs(2, seed=0))
    # the implicit scheme with an absurd dt drives the pendulum over: reported as a divergence
    with pytest.raises(cl.SimulationError, match="swing angle left the physical range"):
        cl.simulate(P0.replace(dt=7.5), check_dt=False)


def test_new_parameter_values_do_not_recompile():
    """The wrappers coerce every argument, so the kernels keep a single compiled signature."""
    from cranelib.physics import newmark

    cl.simulate(cl.CraneParams(EI=45000, n_modes=3))  # an int EI, another mode count
    cl.simulate(cl.CraneParams(m_b=150, dt=0.005), scheme="paper")
    cl.simulate(model="moving_force", x=1)
    cl.simulate_batch(cl.sample_inputs(5, seed=1), chunk_size=2)
    cl.simulate_batch(cl.sample_inputs(5, seed=1), scheme="paper", x=2)
    cl.simulate_batch(cl.sample_inputs(3, seed=1), kernel="lanes_fast", outputs="peak")
    from cranelib.physics import lanes

    assert [len(k.signatures) for k in (*newmark.SINGLE, *lanes.KERNELS)] == [1, 1, 1, 1]
    assert all(len(k.signatures) <= 1 for k in newmark.BATCH)


def test_prepare_returns_a_named_record():
    c = simmod._prepare(P0, None, None, "implicit", "moving_mass")
    assert c._fields[:4] == ("t", "x", "xc", "vc") and c.PH.shape == (1501, 10) and c.x == 3.0
    assert c.tables[2] is c.PH and len(c.tables) == 8


def test_failure_diagnosis_and_validity_keep_one_kernel_signature():
    from cranelib.physics import newmark

    with pytest.raises(cl.SimulationError):
        cl.simulate(P0.replace(dt=7.5), check_dt=False)
    with pytest.raises(cl.SimulationError):
        cl.simulate_batch(np.tile(P0.inputs(), (2, 1)), base=P0.replace(theta0=0.5, dtheta0=6.0))
    with pytest.warns(cl.PhysicalValidityWarning):
        cl.simulate_batch(np.tile(P0.replace(m_p=1e7).inputs(), (2, 1)))
    cl.simulate(trolley=cl.AtRest(2.0))  # read-only kinematics arrays are coerced too
    assert len(newmark.SINGLE[0].signatures) == 1 and len(newmark.BATCH[0].signatures) == 1  # the diagnosis' kernel
    assert all(len(k.signatures) <= 1 for k in (*newmark.SINGLE, *newmark.BATCH))


def _in_child(code, **env):
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                       env=dict(os.environ, PYTHONPATH=str(ROOT), **env), cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    return r


_ONE_SCHEME = ("import sys, cranelib as cl; before = 'numba' in sys.modules; cl.simulate(cl.CraneParams(n_modes=2)); "
               "from cranelib.physics import newmark as n, lanes; "
               "print(before, [len(k.signatures) for k in (*n.SINGLE, *n.BATCH, *lanes.KERNELS)], "
               "len(n._integrate_paper.signatures), len(n._integrate_implicit.signatures))")


def test_numba_is_imported_by_the_first_simulation_which_loads_one_kernel():
    out = _in_child(_ONE_SCHEME).stdout.split()
    assert out[:7] == ["False", "[1,", "0,", "0,", "0,", "0,", "0]"], out


@pytest.mark.slow  # compiles the implicit single-run kernel in a private cache (~5 s on a quiet core)
def test_a_call_compiles_the_kernel_of_its_own_scheme_only(tmp_path):
    """The scheme is a constant of the compiled code: compiling the implicit kernel never types the paper's step."""
    r = _in_child(_ONE_SCHEME, NUMBA_CACHE_DIR=str(tmp_path))
    assert r.stdout.split() == ["False", "[1,", "0,", "0,", "0,", "0,", "0]", "0", "1"], r.stdout
    assert r.stderr.count("cranelib: compiling the solver (simulate, implicit scheme), once: ~") == 1, r.stderr



def test_batch_rows_are_independent_of_internal_chunks(monkeypatch):
    X = cl.sample_inputs(9, seed=3)
    ref = cl.simulate_batch(X)
    monkeypatch.setattr(simmod, "FIRST_CHUNK_WORK", 1.0)
    R = cl.simulate_batch(X, chunk_size=4)
    assert np.array_equal(R.theta, ref.theta) and np.array_equal(R.acceleration, ref.acceleration)


def test_warmup_prepares_the_kernels_asked_for_and_refuses_unknown_ones():
    times = cl.warmup(schemes=("implicit",), kernels=("simulate", "lanes"))
    assert set(times) == {("simulate", "implicit"), ("lanes", "implicit"), "kl"}
    assert all(v >= 0 for v in times.values())
    from cranelib.physics import lanes, newmark

    assert len(newmark.SINGLE[0].signatures) == 1 and len(lanes.KERNELS[0].signatures) == 1
    with pytest.raises(ValueError, match=r"^schemes = \('explicit',\) is invalid: 'explicit'; allowed: any of implicit"):
        cl.warmup(schemes=("explicit",))
    with pytest.raises(ValueError, match=r"^kernels = 'fast' is invalid: 'fast'; allowed: any of simulate, lanes"):
        cl.warmup(kernels="fast")
