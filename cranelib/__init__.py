"""cranelib: overhead-crane girder dynamics, Newmark-β Monte Carlo, KL expansion and NN surrogate.

A reference implementation of V.-H. Trinh (2023), *Study of dynamic response of crane system via
surrogates based on Karhunen–Loève expansion and neural networks*, J. Sci. Technol. Civ. Eng. 17(2).

Data flow (one way): ``CraneParams`` → model → Newmark solver → ``simulate_batch`` → ``KLExpansion``
→ ``Surrogate`` (KL + MLP trained by Levenberg–Marquardt) → figures / book.
"""

from ._common.version import __version__

from . import inputs, kl, physics
from .inputs import CraneSpec, InputDistribution, sample_inputs
from .kl import KLExpansion, covariance_norm_curve, error_split, max_abs_error, mse, r2_fluctuation, r2_score, relative_l2
from .physics import (INPUT_NAMES, INPUT_UNITS, AtRest, BatchResponse, ConstantSpeed, CraneParams,
                      PhysicalValidityError, PhysicalValidityWarning, Response, SimulationError, quantities, simulate,
                      simulate_batch)


def warmup(schemes=("implicit", "paper"), kernels=("simulate", "lanes")) -> dict:
    """Compile (or load from numba's cache) the solver's kernels and the KL's helpers: what the install runs.

    Arguments as :func:`cranelib.physics.simulate.warmup`; returns ``{(kernel, scheme): seconds, "kl": seconds}``.
    A first simulation in any later process then loads its kernel from numba's cache instead of compiling it
    (``cranelib: compiling the solver ..., once: ~N s`` on stderr says when it has to).
    """
    times = physics.warmup(schemes, kernels)
    times["kl"] = kl.covariance.warmup()
    return times


_LAZY = {"Surrogate": ("surrogate", "Surrogate"), "ExtrapolationWarning": ("surrogate", "ExtrapolationWarning")}


def __getattr__(name):
    # torch is imported only when the surrogate is used, so that simulation starts fast
    if name in ("surrogate", "nn", "studies", "paper", "figures", "book", "fe"):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    if name in _LAZY:
        import importlib

        mod, attr = _LAZY[name]
        return getattr(importlib.import_module(f".{mod}", __name__), attr)
    raise AttributeError(f"module 'cranelib' has no attribute {name!r}")


__all__ = [
    "INPUT_NAMES", "INPUT_UNITS", "CraneParams", "CraneSpec", "InputDistribution", "sample_inputs", "simulate", "simulate_batch", "warmup", "Response",
    "BatchResponse", "SimulationError", "PhysicalValidityWarning", "PhysicalValidityError", "AtRest", "ConstantSpeed", "KLExpansion", "covariance_norm_curve",
    "Surrogate", "ExtrapolationWarning", "quantities", "r2_score", "r2_fluctuation", "mse", "relative_l2", "max_abs_error", "error_split", "__version__",
]
