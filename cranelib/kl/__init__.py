"""The Karhunen–Loève expansion of a set of curves; knows nothing of the crane.

- :mod:`.covariance`: streaming moments (one Chan update), quadrature weights, the Cov(Ns) curve;
- :mod:`.expansion`: :class:`KLExpansion` (fit, project, reconstruct, Err(p)) and :class:`TruncatedKL`;
- :mod:`.metrics`: R², fluctuation R², relative errors and the regression line of predictions.
"""

from .covariance import MomentAccumulator, covariance_norm_curve, quadrature_weights
from .expansion import KLExpansion, NotFittedError, TruncatedKL, truncation_orders
from .metrics import (RegressionLine, error_split, max_abs_error, mse, r2_columns, r2_fluctuation, r2_score,
                      regression_line, relative_l2)

__all__ = ["MomentAccumulator", "covariance_norm_curve", "quadrature_weights", "KLExpansion", "TruncatedKL", "NotFittedError",
           "truncation_orders", "RegressionLine", "error_split", "max_abs_error", "mse", "r2_columns",
           "r2_fluctuation", "r2_score", "regression_line", "relative_l2"]
