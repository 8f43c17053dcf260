"""The random inputs: the paper's input distribution and the sampling designs drawn from it.

- :mod:`.sampling`: :func:`sample_inputs` (the paper's seeded Monte Carlo draw);
- :mod:`.designs`: training designs (random, Latin hypercube, Sobol', a wider box).
"""

from .sampling import sample_inputs
from .designs import DESIGNS, design_inputs, design_unit

__all__ = ["sample_inputs", "DESIGNS", "design_inputs", "design_unit"]
