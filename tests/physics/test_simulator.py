"""The simulator protocol (cranelib.physics.simulator): the modal solver, the OpenSees girder and a user's own model
behind one interface, and a surrogate fitted on any of them."""

from __future__ import annotations

import numpy as np
import pytest

import cranelib as cl

P = cl.CraneParams()


def _rel_l2(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def test_the_modal_solver_and_the_fe_model_are_two_simulators_of_one_protocol():
    from cranelib.fe import FESimulator
    from cranelib.physics import CallableSimulator, ModalSimulator, Simulator, check_simulator

    X = cl.sample_inputs(1, seed=7)
    modal, fe = ModalSimulator(P.replace(n_modes=20)), FESimulator(P, n_elements=10)
    own = CallableSimulator(lambda x: cl.simulate(P.with_inputs(x)).displacement, cl.INPUT_NAMES, cl.INPUT_UNITS, P.t)
    for sim in (modal, fe, own):
        check_simulator(sim)
        assert isinstance(sim, Simulator) and sim.cost_per_run is None and np.array_equal(sim.t, P.t)
        assert tuple(sim.input_names) == cl.INPUT_NAMES and tuple(sim.input_units) == cl.INPUT_UNITS
    cm, cf = modal.run(X), fe.run(X)
    assert cm.shape == cf.shape == (1, P.n_steps + 1) and _rel_l2(cf[0], cm[0]) < 1e-3
    assert np.array_equal(own.run(X), cl.simulate_batch(X, base=P).displacement)
    assert fe.cost_per_run > 0 and modal.cost_per_run > 0  # measured, per run (their ratio: benchmarks/bench_fe.py)
    with pytest.raises(TypeError, match="lacks input_names, input_units, t, cost_per_run"):
        check_simulator(lambda x: x)
    with pytest.raises(ValueError, match=r"curves of shape \(3,\)"):
        CallableSimulator(lambda x: np.zeros(3), cl.INPUT_NAMES, cl.INPUT_UNITS, P.t).run(X)



def test_a_surrogate_of_any_simulator():
    from cranelib.physics import CallableSimulator, ModalSimulator
    from cranelib.surrogate import fit_simulator

    X = cl.sample_inputs(40, seed=3)
    coarse = P.replace(dt=0.05)  # 301 samples: the KL's eigenproblem stays small
    modal = ModalSimulator(coarse)
    fit = fit_simulator(modal, X[:30], p=4, regressor="rbf")
    assert fit.n_runs == 30 and fit.cost_per_run == modal.cost_per_run > 0 and fit.run_s > 0 and fit.fit_s > 0
    assert fit.surrogate.input_names == cl.INPUT_NAMES
    Y = X[30:][np.all((X[30:] >= X[:30].min(0)) & (X[30:] <= X[:30].max(0)), axis=1)]  # inside the training box
    assert len(Y) >= 5
    assert cl.r2_score(cl.simulate_batch(Y, base=coarse).displacement, fit.surrogate.predict(Y)) > 0.99
    # a user's model with its own inputs and time grid: two inputs, a damped sine
    t = np.linspace(0.0, 1.0, 50)
    own = CallableSimulator(lambda x: x[0] * np.sin(x[1] * t), ("a", "k"), ("m", "rad/s"), t)
    Z = np.random.default_rng(5).uniform([1.0, 2.0], [2.0, 3.0], size=(30, 2))
    fit = fit_simulator(own, Z, p=3, regressor="rbf")
    assert fit.surrogate.input_names == ("a", "k") and fit.surrogate.predict(Z[:2]).shape == (2, 50)
    with pytest.raises(ValueError, match="input_names is the simulator's own"):
        fit_simulator(own, Z, p=3, input_names=("b", "c"))
