"""A surrogate of any simulator (:mod:`cranelib.physics.simulator`): the modal solver, the OpenSees girder, a
user's own model.

:func:`fit_simulator` runs the simulator on the design ``X`` and fits a :class:`~.surrogate.Surrogate` of its
curves on its time grid, with its input names; it also returns what the runs cost (the simulator's measured
seconds per run), the number the surrogate route is weighed against.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ..physics.simulator import check_simulator, checked_inputs
from .surrogate import Surrogate


@dataclass(frozen=True)
class SimulatorFit:
    """A surrogate fitted on a simulator's runs: ``surrogate``; ``n_runs`` the simulator's runs, ``run_s`` their
    wall time (s) and ``cost_per_run`` (s); ``fit_s`` the surrogate's own fitting time (s)."""

    surrogate: Surrogate
    n_runs: int
    run_s: float
    cost_per_run: float
    fit_s: float


def fit_simulator(simulator, X, p: int = 10, **options) -> SimulatorFit:
    """Run ``simulator`` on the rows of ``X`` and fit a :class:`~.surrogate.Surrogate` of its curves.

    Parameters
    ----------
    simulator : cranelib.physics.simulator.Simulator
        Any simulator (``input_names``, ``input_units``, ``t``, ``run``, ``cost_per_run``).
    X : array_like, shape (n, len(simulator.input_names))
        The training design, in the simulator's units.
    p : int
        KL truncation order.
    **options
        Passed to :meth:`Surrogate.fit` (``regressor``, ``regressor_options``, ``seed``, ``kl``, ...);
        ``input_names`` is the simulator's.

    Returns
    -------
    SimulatorFit
    """
    check_simulator(simulator)
    if "input_names" in options:
        raise ValueError("input_names is the simulator's own (simulator.input_names); do not pass it")
    X = checked_inputs(simulator, X)
    t0 = time.perf_counter()
    curves = simulator.run(X)
    run_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    sur = Surrogate.fit(X, curves, simulator.t, p, input_names=list(simulator.input_names), **options)
    return SimulatorFit(surrogate=sur, n_runs=X.shape[0], run_s=run_s, cost_per_run=simulator.cost_per_run,
                        fit_s=time.perf_counter() - t1)
