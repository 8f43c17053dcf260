"""cranelib: overhead-crane girder dynamics, Newmark-β Monte Carlo, KL expansion and NN surrogate.

A reference implementation of V.-H. Trinh (2023), *Study of dynamic response of crane system via
surrogates based on Karhunen–Loève expansion and neural networks*, J. Sci. Technol. Civ. Eng. 17(2).
"""

from .params import INPUT_NAMES, INPUT_UNITS, CraneParams
from .sampling import sample_inputs
from .simulate import BatchResponse, Response, SimulationError, simulate, simulate_batch
from .trolley import AtRest, ConstantSpeed

__version__ = "0.1.0"

__all__ = [
    "INPUT_NAMES", "INPUT_UNITS", "CraneParams", "sample_inputs", "simulate", "simulate_batch", "Response",
    "BatchResponse", "SimulationError", "AtRest", "ConstantSpeed", "__version__",
]
