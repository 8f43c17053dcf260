"""The random inputs: the paper's input distribution and the sampling designs drawn from it.

- :mod:`.crane`: :class:`CraneSpec`, one crane (means, scatter, time-step rule) from a mapping;
- :mod:`.distribution`: :class:`InputDistribution`, the one object of the distribution (samples and
  designs, quantiles, z-scores and Mahalanobis distance, SALib / OpenTURNS / chaospy forms);
- :mod:`.sampling`: :func:`sample_inputs` (the paper's seeded Monte Carlo draw) and :func:`design_inputs`;
- :mod:`.designs`: the unit-cube designs (Latin hypercube, Sobol').
"""

from .crane import CRANE_KEYS, CRANE_UNITS, DT_MAX, CraneSpec
from .designs import DESIGNS, design_unit
from .distribution import SIGMA, InputDistribution, as_input_distribution
from .sampling import design_inputs, sample_inputs

__all__ = ["CraneSpec", "CRANE_KEYS", "CRANE_UNITS", "DT_MAX", "InputDistribution", "SIGMA", "as_input_distribution", "sample_inputs", "DESIGNS", "design_inputs", "design_unit"]
