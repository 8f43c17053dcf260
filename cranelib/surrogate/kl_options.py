"""The KL choices of a surrogate in one record (:class:`KLOptions`), as ``regressor_options`` holds the regressor's.

``Surrogate.fit(X, curves, t, p, kl=...)`` takes what the expansion learns (``target``: the curves, or the curves
divided by their static deflection), its quadrature weights (``weights``) and, to share one fit between several
regressors, an expansion already fitted on exactly these (scaled) curves (``fitted``), as a :class:`KLOptions`, a
dict of its fields, or a fitted :class:`~cranelib.kl.KLExpansion` alone.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..kl import KLExpansion
from .target import make_target

__all__ = ["KLOptions", "as_kl_options"]


@dataclass(frozen=True)
class KLOptions:
    """What a surrogate's KL expansion describes and how it is fitted.

    Parameters
    ----------
    target : {"curve", "static"} or cranelib.surrogate.target.Target
        What the expansion and the regressor learn (:mod:`cranelib.surrogate.target`). ``"curve"`` (default): the
        curves, as the paper. ``"static"``: each curve divided by its configuration's static midspan deflection
        ``(m_c + m_p) g L³ / (48 EI)`` (the paper's ``L`` and ``g``; ``StaticTarget(base)`` for another girder), the
        prediction multiplied back; needs the crane's five input columns.
    weights : {"trapezoid", "none", None} or array_like
        Quadrature weights of the KL inner product (:class:`cranelib.kl.KLExpansion`). Default ``"trapezoid"``.
    fitted : KLExpansion, optional
        The expansion already fitted on exactly these curves (scaled by ``target``, with these ``weights``), to share
        one fit between several regressors; checked by its sample count, grid and mean curve.
    """

    target: object = "curve"
    weights: object = "trapezoid"
    fitted: KLExpansion | None = None

    def __post_init__(self):
        object.__setattr__(self, "target", make_target(self.target))
        if self.fitted is not None and not isinstance(self.fitted, KLExpansion):
            raise ValueError(f"kl fitted = {self.fitted!r} is invalid; allowed: None or a KLExpansion "
                             "(KLExpansion.fit(curves, t))")

    def expansion(self, curves, t) -> KLExpansion:
        """The expansion of ``curves`` (already scaled by the target) on grid ``t``: :attr:`fitted`, checked against
        them (its sample count, grid and mean), or a new fit with :attr:`weights`."""
        kl = self.fitted
        if kl is None:
            return KLExpansion.fit(curves, t, weights=self.weights)
        if (kl.n_samples != curves.shape[0] or kl.nt != curves.shape[1]
                or not np.array_equal(kl.t, np.asarray(t, dtype=np.float64))
                or not np.allclose(kl.mean, curves.mean(axis=0), rtol=1e-10, atol=0.0)):
            raise ValueError("kl = a KLExpansion that was not fitted on these curves; allowed: None or "
                             "KLExpansion.fit(curves, t)")
        return kl


def as_kl_options(kl) -> KLOptions:
    """``kl`` of :meth:`Surrogate.fit` as a :class:`KLOptions`: None (the defaults), a :class:`KLOptions`, a dict of
    its fields, or a fitted :class:`~cranelib.kl.KLExpansion` (``KLOptions(fitted=kl)``)."""
    if kl is None:
        return KLOptions()
    if isinstance(kl, KLOptions):
        return kl
    if isinstance(kl, KLExpansion):
        return KLOptions(fitted=kl)
    if isinstance(kl, dict):
        fields = [f.name for f in dataclasses.fields(KLOptions)]
        unknown = sorted(map(str, set(kl) - set(fields)))
        if unknown:
            raise ValueError(f"kl has unknown key {unknown[0]!r}; allowed: {', '.join(fields)}")
        return KLOptions(**kl)
    raise ValueError(f"kl = {kl!r} is invalid; allowed: None, a KLOptions, a dict of its fields (target, weights, "
                     "fitted) or a fitted KLExpansion")

