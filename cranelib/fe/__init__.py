"""The paper's girder in OpenSees, the field's finite-element engine (optional extra ``[fe]``: ``openseespy``).

- :mod:`.girder`: :class:`Girder`, the simply supported ``elasticBeamColumn`` model with consistent mass and
  OpenSees's Newmark average-acceleration rule, loaded and read through the elements' Hermite shape functions
  (its section may vary element by element, e.g. :class:`EndSegments`, its end at ``x = L`` may sit on a spring);
- :mod:`.coupled`: :func:`simulate_fe`, the trolley and the swinging payload coupled to it step by step (the
  same physics as :func:`cranelib.simulate`, another discretization of the girder), returning an :class:`FEResponse`;
  :class:`FESimulator`, the same as a :class:`cranelib.physics.simulator.Simulator` (inputs in, curves out).

Agreement with the modal solver (the paper's mean configuration, dt = 0.01 s, 1501 steps; relative difference
of the peak midspan deflection u_max and relative L2 difference of the midspan curve; ``benchmarks/bench_fe.py``
prints this table from a fresh run, 2026-12-25):

=====================================================  ===========  =========
comparison                                              u_max diff   rel. L2
=====================================================  ===========  =========
FE 10 elements (consistent mass) vs modal N = 20        -4.3e-04     5.5e-04
FE 20 elements vs modal N = 20                           3.4e-07     1.0e-05
FE 40 elements vs modal N = 20                          -7.5e-06     8.0e-06
FE 80 elements vs modal N = 20                          -6.3e-06     7.7e-06
FE 20 / 40 elements, lumped mass vs modal N = 20         2.1e-06 /   1.0e-05 /
                                                        -7.5e-06     8.2e-06
modal N = 5 / 10 / 40 / 80 vs FE 80 elements            -5.1e-04 /   4.6e-04 /
                                                        -5.9e-05 /   9.1e-05 /
                                                         9.3e-07 /   9.0e-07 /
                                                        -5.5e-07     5.4e-07
moving mass vs moving force (modal N = 20)              -3.7e-04     5.3e-02
moving force: FE 40 elements vs modal N = 20            -1.0e-05     7.4e-06
dt = 0.02 s / 0.005 s: FE 20 elements vs modal N = 20    1.6e-06 /   9.7e-06 /
                                                        -5.9e-07     1.0e-05
200 random configurations, FE 20 elements vs N = 20     max 2.0e-05  max 1.1e-05
=====================================================  ===========  =========

Where they differ, why: at 10 elements the FE mesh's own error (4e-4) dominates; from 20 elements on the
difference (about 1e-5) is the modal solver's *mode truncation* at N = 20: it falls to 9e-7 and 5e-7 with 40
and 80 modes, while the mesh barely changes it (20 to 80 elements). The *mass matrix* (consistent against
lumped) moves it by at most 2e-6 from 20 elements on. The *coupling* is modelled alike: the moving mass changes
the curve by 5 % against a moving force, thousands of times the FE–modal difference, and the moving force alone
differs as much as the coupled crane. The difference does not change with dt (the two share Newmark's time
error: it is spatial). Against Frýba's series the moving force's u_max is within 1e-5 at 20–80 elements.

OpenSees is imported when a girder is built: importing this package needs no extra; building a girder without
it raises the one-line :class:`~cranelib._common.validation.MissingExtraError`. This layer imports ``physics`` (and
``inputs``) only. OpenSees's licence is not cranelib's MIT licence (see the README).
"""

from .girder import EndSegments, Girder, hermite, opensees
from .coupled import MODELS, FEResponse, FESimulator, simulate_fe

__all__ = ["EndSegments", "Girder", "hermite", "opensees", "MODELS", "FEResponse", "FESimulator", "simulate_fe"]
