"""One simulator protocol: named inputs with units in, a time grid and midspan curves out, the cost per run known.

A *simulator* is any object with

- ``input_names`` and ``input_units``: tuples naming the columns of the inputs ``X`` and their units;
- ``t``: the time grid of its curves, shape ``(nt,)``, s;
- ``run(X)``: the midspan deflection curves of the configurations in the rows of ``X`` (shape ``(n, len
  (input_names))``), shape ``(n, nt)``, m (positive downward);
- ``cost_per_run``: the measured wall time of one run, s (``None`` before a run has been timed).

:class:`ModalSimulator` is cranelib's modal solver (:func:`cranelib.simulate_batch`); the OpenSees girder is
:class:`cranelib.fe.FESimulator`; :class:`CallableSimulator` wraps a user's own model (a Python function, or one
that calls an external program) in the same protocol. :func:`check_simulator` says in one line what an object
lacks; :func:`peak_model` turns a simulator into the reliability and design studies' model of the peak deflection
(``X -> u_max``, or ``(X, params) -> u_max`` for a crane simulator that can be moved to other parameters:
:meth:`CraneSimulator.with_base`).
"""

from __future__ import annotations

import copy
import time
from typing import Callable, Protocol, runtime_checkable

import numpy as np

from .params import INPUT_NAMES, INPUT_UNITS, CraneParams, check_positive_inputs
from .simulate import simulate_batch


@runtime_checkable
class Simulator(Protocol):
    """The protocol (see the module docstring)."""

    input_names: tuple[str, ...]
    input_units: tuple[str, ...]

    @property
    def t(self) -> np.ndarray: ...

    @property
    def cost_per_run(self) -> float | None: ...

    def run(self, X) -> np.ndarray: ...


def check_simulator(sim) -> None:
    """Refuse an object that is not a :class:`Simulator`, naming what it lacks (one-line TypeError)."""
    missing = [a for a in ("input_names", "input_units", "t", "cost_per_run", "run") if not hasattr(sim, a)]
    if missing:
        raise TypeError(f"simulator {type(sim).__name__} lacks {', '.join(missing)}; a simulator has input_names, "
                        "input_units, t, cost_per_run and run(X) -> (n, nt) curves (cranelib.physics.simulator)")
    if len(sim.input_names) != len(sim.input_units):
        raise ValueError(f"simulator {type(sim).__name__}: {len(sim.input_names)} input_names but "
                         f"{len(sim.input_units)} input_units; allowed: one unit per input")


def is_simulator(obj) -> bool:
    """True for an object with a simulator's ``run`` and ``input_names`` (a plain function is a model, not one)."""
    return hasattr(obj, "run") and hasattr(obj, "input_names")


def peak_model(sim, per_params: bool = False):
    """The simulator as a model of the peak midspan deflection ``u_max = max_t u(L/2, t)`` (m).

    Parameters
    ----------
    sim : Simulator
        Its inputs must be :data:`INPUT_NAMES` (the crane's five random inputs, in that order).
    per_params : bool
        False: ``X (n, 5) -> u_max (n,)`` on the simulator as it is. True: ``(X, params) -> u_max``, the
        simulator moved to the configuration ``params`` (speed, time step, girder scale) by its ``with_base``
        (:class:`CraneSimulator` has it; a simulator without it is refused in one line).
    """
    check_simulator(sim)
    if tuple(sim.input_names) != INPUT_NAMES:
        raise ValueError(f"simulator {type(sim).__name__} has inputs {tuple(sim.input_names)}; allowed: the crane's "
                         f"{INPUT_NAMES} in that order")
    if not per_params:
        return lambda X: np.max(sim.run(X), axis=1)
    if not callable(getattr(sim, "with_base", None)):
        raise TypeError(f"simulator {type(sim).__name__} has no with_base(params): the design study runs each girder "
                        "scale and speed on its own configuration; give a CraneSimulator or a model (X, params) -> u_max")
    return lambda X, params: np.max(sim.with_base(params).run(X), axis=1)


def checked_inputs(sim, X) -> np.ndarray:
    """``X`` as a float array of shape ``(n, len(sim.input_names))``, or a one-line ValueError."""
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] != len(sim.input_names) or X.shape[0] < 1:
        raise ValueError(f"X has shape {X.shape}; allowed: (n >= 1, {len(sim.input_names)}) with columns "
                         f"{tuple(sim.input_names)}")
    if not np.all(np.isfinite(X)):
        raise ValueError("X has a non-finite entry; allowed: finite inputs")
    return X


class TimedRuns:
    """The cost bookkeeping of the implementations (a base class): wall seconds per run of the last ``run``."""

    _cost: float | None = None

    @property
    def cost_per_run(self) -> float | None:
        """Wall time of one run in the last :meth:`run` call, s (``None`` before any)."""
        return self._cost

    def _timed(self, fn, X):
        t0 = time.perf_counter()
        out = fn(X)
        self._cost = (time.perf_counter() - t0) / X.shape[0]
        return out


class CraneSimulator(TimedRuns):
    """A base for simulators of the crane: inputs :data:`INPUT_NAMES` set on the configuration ``base``.

    A subclass defines ``curves(X)`` (checked, positive inputs in; ``(n, nt)`` curves out); :meth:`run` checks the
    inputs and times it.

    Parameters
    ----------
    base : CraneParams, optional
        The fixed parameters (speed, span, time step, ...); default the paper's mean configuration.
    **options
        Passed to the underlying solver.
    """

    input_names = INPUT_NAMES
    input_units = INPUT_UNITS

    def __init__(self, base: CraneParams | None = None, **options):
        self.base = CraneParams() if base is None else base
        self.options = options

    @property
    def t(self) -> np.ndarray:
        """The time grid of the curves, s (``base.t``)."""
        return self.base.t

    def with_base(self, base: CraneParams):
        """The same simulator (same options) on the configuration ``base`` (a copy; its cost not yet timed)."""
        if not isinstance(base, CraneParams):
            raise TypeError(f"base must be a CraneParams, got {type(base).__name__}")
        new = copy.copy(self)
        new.base, new._cost = base, None
        return new

    def curves(self, X) -> np.ndarray:
        """The solver's midspan curves of checked inputs ``X`` (``(n, 5)``), shape ``(n, nt)``, m: a subclass's."""
        raise NotImplementedError(f"{type(self).__name__} does not define curves(X)")

    def run(self, X) -> np.ndarray:
        """Midspan deflection curves (m) of the rows of ``X`` (``(n, 5)``: EI, m_b, m_c, m_p, l), shape ``(n, nt)``."""
        X = checked_inputs(self, X)
        check_positive_inputs(X)
        return self._timed(self.curves, X)


class ModalSimulator(CraneSimulator):
    """cranelib's modal solver as a :class:`Simulator`; ``options`` go to :func:`cranelib.simulate_batch`
    (``scheme``, ``model``, ``x``, ...), ``base.n_modes`` is the number of modes."""

    def curves(self, X) -> np.ndarray:
        return simulate_batch(X, base=self.base, **self.options).displacement


class CallableSimulator(TimedRuns):
    """A user's own model as a :class:`Simulator`.

    Parameters
    ----------
    fn : callable
        ``fn(x) -> curve``: one configuration's inputs (shape ``(len(input_names),)``) to its midspan curve on
        ``t`` (shape ``(nt,)``, m). It may run an external program (``subprocess``) and read its output.
    input_names, input_units : sequence of str
        The inputs' names and units, in the order of ``x``.
    t : array_like
        The time grid of the curves, s (strictly increasing).
    """

    def __init__(self, fn: Callable, input_names, input_units, t):
        if not callable(fn):
            raise TypeError(f"fn must be callable, got {fn!r}")
        self.fn, self.input_names, self.input_units = fn, tuple(input_names), tuple(input_units)
        self._t = np.asarray(t, dtype=float)
        if self._t.ndim != 1 or self._t.size < 2 or np.any(np.diff(self._t) <= 0):
            raise ValueError(f"t has shape {self._t.shape}; allowed: a strictly increasing 1-D time grid (s)")
        check_simulator(self)

    @property
    def t(self) -> np.ndarray:
        return self._t

    def run(self, X) -> np.ndarray:
        X = checked_inputs(self, X)
        out = self._timed(lambda Z: np.array([np.asarray(self.fn(x), dtype=float) for x in Z]), X)
        if out.shape != (X.shape[0], self._t.size) or not np.all(np.isfinite(out)):
            raise ValueError(f"the simulator's function returned curves of shape {out.shape[1:]} (or non-finite); "
                             f"allowed: finite curves of shape ({self._t.size},) on its time grid")
        return out
