"""Uncertainty quantification with any model ``X (n, 5) -> curves (n, nt)``: the direct solver or a surrogate.

- :mod:`.models`: the model protocol, chunked evaluation of the quantities of interest, seeded Monte Carlo,
  :class:`UQSetup` (the estimator settings the studies share; the inputs are a
  :class:`cranelib.inputs.InputDistribution`);
- :mod:`.distribution`: quantiles with order-statistic intervals, Kolmogorov–Smirnov distance, exceedance
  probabilities with Clopper–Pearson intervals;
- :mod:`.sobol`: Sobol' indices (SALib), time-resolved and generalized (KL) indices of the curve;
- :mod:`.rare`: FORM design point and importance sampling (OpenTURNS) for rare exceedances;
- :mod:`.speed`: the trolley-speed sweep (moving-load curve) with Frýba's moving-force check;
- :mod:`.study`: the direct-against-surrogate Monte Carlo comparison and the wording of its verdicts.

"""

from .distribution import (DEFAULT_LEVELS, Exceedance, QuantileTable, clopper_pearson, exceedance, ks_distance,
                           quantiles)
from .models import DEFAULT_CHUNK, QoISample, UQSetup, as_uq_setup, direct_model, draw_in_chunks, evaluate, sample_qoi
from .rare import DesignPoint, RareEstimate, along_ray, design_point, importance_sampling, limit_for_probability
from .sobol import SobolIndices, SobolStudy, aggregated_indices, pce_indices, sobol_design, sobol_indices, sobol_study
from .speed import SpeedSweep, first_frequency, params_at_speed, speed_alpha, speed_from_alpha, speed_sweep

__all__ = [
    "DEFAULT_LEVELS", "Exceedance", "QuantileTable", "clopper_pearson", "exceedance", "ks_distance", "quantiles",
    "DEFAULT_CHUNK", "QoISample", "UQSetup", "as_uq_setup", "direct_model", "draw_in_chunks", "evaluate", "sample_qoi",
    "DesignPoint", "RareEstimate", "along_ray", "design_point", "importance_sampling", "limit_for_probability",
    "SobolIndices", "SobolStudy", "aggregated_indices", "pce_indices", "sobol_design", "sobol_indices", "sobol_study",
    "SpeedSweep", "first_frequency", "params_at_speed", "speed_alpha", "speed_from_alpha", "speed_sweep",
]
from . import study  # noqa: E402  (the direct-against-surrogate comparison)
