"""The crane itself: parameters, trolley motion, the model's matrices, the Newmark-β solver and the response.

- :mod:`.params`: :class:`CraneParams` (one configuration; SI units) and the five random inputs;
- :mod:`.trolley`: trolley motion laws (:class:`ConstantSpeed`, :class:`AtRest`);
- :mod:`.model`: mass, gyroscopic and stiffness matrices and the load vector derived from the energies;
- :mod:`.schemes`: the solver's constants (schemes, status codes, the lanes' sizes), without numba;
- :mod:`.newmark`: the jitted Newmark-β kernels (the paper's scheme and the implicit one), one per scheme;
- :mod:`.lanes`: the same kernels on SIMD blocks of configurations (:func:`simulate_batch`'s default);
- :mod:`.solver`: the kernels as the drivers call them: imported on first use (numba with them), a notice
  before a compilation, a damaged numba cache repaired;
- :mod:`.simulate`: :func:`simulate` (one configuration), :func:`simulate_batch` (many, in parallel) and
  :func:`warmup` (compile the kernels ahead, as the install does);
- :mod:`.response`: the :class:`Response` / :class:`BatchResponse` records and the batch file format;
- :mod:`.checks`: the solver's failure and physical-validity checks;
- :mod:`.analytic`: closed-form static and moving-force deflections;
- :mod:`.qoi`: quantities of interest of a curve (peak deflection, DAF, ...);
- :mod:`.simulator`: the :class:`Simulator` protocol (named inputs in, time grid and curves out, cost per run)
  and its modal implementation :class:`ModalSimulator`, with :class:`CallableSimulator` for a user's own model.

This layer imports nothing above it (tested).
"""

from .params import INPUT_NAMES, INPUT_UNITS, CraneParams, time_step
from .trolley import AtRest, ConstantSpeed
from .checks import PhysicalValidityError, PhysicalValidityWarning, SimulationError
from .response import BatchResponse, Response
from .simulate import simulate, simulate_batch, warmup
from .qoi import QOI_NAMES, Quantities, quantities, static_midspan_deflection
from .simulator import CallableSimulator, CraneSimulator, ModalSimulator, Simulator, check_simulator, peak_model

__all__ = ["INPUT_NAMES", "INPUT_UNITS", "CraneParams", "time_step", "AtRest", "ConstantSpeed", "SimulationError",
           "PhysicalValidityWarning", "PhysicalValidityError", "Response", "BatchResponse", "simulate",
           "simulate_batch", "warmup", "QOI_NAMES", "Quantities", "quantities", "static_midspan_deflection", "Simulator",
           "CraneSimulator", "ModalSimulator", "CallableSimulator", "check_simulator", "peak_model"]
