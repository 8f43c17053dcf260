"""The paper's girder in OpenSees, the field's finite-element engine (optional extra ``[fe]``: ``openseespy``).

- :mod:`.girder`: :class:`Girder`, the simply supported ``elasticBeamColumn`` model with consistent mass and
  OpenSees's Newmark average-acceleration rule, loaded and read through the elements' Hermite shape functions;
- :mod:`.coupled`: :func:`simulate_fe`, the trolley and the swinging payload coupled to it step by step (the
  same physics as :func:`cranelib.simulate`, another discretization of the girder), returning an :class:`FEResponse`;
  :class:`FESimulator`, the same as a :class:`cranelib.physics.simulator.Simulator` (inputs in, curves out).

OpenSees is imported when a girder is built: importing this package needs no extra; building a girder without
it raises the one-line :class:`~cranelib._validation.MissingExtraError`. This layer imports ``physics`` (and
``inputs``) only. OpenSees's licence is not cranelib's MIT licence (see the README).
"""

from .girder import Girder, hermite, opensees
from .coupled import MODELS, FEResponse, FESimulator, simulate_fe

__all__ = ["Girder", "hermite", "opensees", "MODELS", "FEResponse", "FESimulator", "simulate_fe"]
