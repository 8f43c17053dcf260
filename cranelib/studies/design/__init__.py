"""Designing the girder under uncertainty (chapter 13): the lightest section for each trolley speed, verified by
the solver.

- :mod:`.problem`: the problem (:class:`GirderFamily`, :class:`Requirement`), the solver as its model, the result
  records;
- :mod:`.surrogate`: one GP over design and random inputs (:class:`DesignGP`) and the root of its estimate
  (:func:`surrogate_root`);
- :mod:`.search`: :func:`design` (the surrogate route), :func:`verify_design` (direct importance sampling) and the
  peer :func:`brute_force`.
"""

from .problem import (CHECK_RATIO, QUANTITIES, BruteForceDesign, DesignResult, DesignSettings, GirderFamily,
                      Requirement, SpeedDesign, Verification, solver_model, static_root)
from .search import brute_force, check_speeds, design, verify_design
from .surrogate import NoDesignError

__all__ = ["Requirement", "GirderFamily", "DesignSettings", "DesignResult", "SpeedDesign", "Verification",
           "BruteForceDesign", "NoDesignError", "CHECK_RATIO", "QUANTITIES", "solver_model", "static_root", "design",
           "verify_design", "brute_force", "check_speeds"]
