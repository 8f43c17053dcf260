"""Reliability: ``P(u_max > limit)`` by three methods that share one signature and one result record.

- :mod:`.methods`: :func:`reliability` (``"direct"``, ``"is"``, ``"active"``, each ``method(model, request,
  progress)``) and :func:`compare_methods`;
- :mod:`.record`: what the methods share: the :class:`~.record.Request`, the result record
  :class:`ReliabilityEstimate` (``to_dict`` / ``from_dict``: the JSON of ``python -m cranelib reliability --json``),
  the counted model and the progress bar;
- :mod:`.engine`: the active-learning engine (a GP of the log response on a linear trend, importance weights,
  the estimate and its misclassified share, the U function's point picking, the design-point search) that the
  ``"active"`` method and :mod:`cranelib.studies.design` both use.
"""

from .methods import METHODS, MIN_PROBABILITY, ReliabilityEstimate, compare_methods, reliability, u_max_model

__all__ = ["METHODS", "MIN_PROBABILITY", "ReliabilityEstimate", "reliability", "compare_methods", "u_max_model"]
