"""The surrogate: a truncated KL basis plus one regressor of its coordinates.

- :mod:`.surrogate`: :class:`Surrogate` (fit, predict, save, load) and :class:`ExtrapolationWarning`;
- :mod:`.target`: what the KL expansion describes: the curves, or the curves divided by their static deflection;
- :mod:`.kl_options`: :class:`KLOptions`, the KL choices of a fit in one record (target, weights, a shared fit);
- :mod:`.ensemble`: :class:`Ensemble`, several seeds of a surrogate with a calibrated pointwise band;
- :mod:`.band`: the band shared by the ensemble and the ``gp`` surrogate's posterior (scale, level, coverage);
- :mod:`.fileformat`: the safe ``.npz`` file format of a surrogate;
- :mod:`.from_simulator`: :func:`fit_simulator`, a surrogate of any simulator's runs (modal, OpenSees, your own);
- :mod:`.regressors`: the interchangeable regressors (``lm-mlp-fast``, ``lm-mlp``, ``mlp-lbfgs``, ``gp``,
  ``pce``, ``rbf``) behind one protocol.
"""

from .._common.validation import require

require("torch", "surrogates", "cranelib.surrogate")

from .surrogate import ExtrapolationWarning, Surrogate
from .regressors import REGRESSORS, FormatError, Regressor, make_regressor
from .target import TARGETS, StaticTarget
from .kl_options import KLOptions
from .ensemble import Ensemble
from .from_simulator import SimulatorFit, fit_simulator

__all__ = ["Surrogate", "ExtrapolationWarning", "FormatError", "REGRESSORS", "Regressor", "make_regressor",
           "TARGETS", "StaticTarget", "KLOptions", "Ensemble", "SimulatorFit", "fit_simulator"]
