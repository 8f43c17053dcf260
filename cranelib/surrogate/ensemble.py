"""An ensemble of surrogates for the uncertainty of a prediction: a mean curve and a calibrated pointwise band.

:meth:`Ensemble.fit` holds a seeded share of the rows out (the *calibration* rows), fits one KL expansion on
the others and trains ``n_members`` regressors of its coordinates that differ only in their seed (their
initial weights and, for the networks, their validation rows). A prediction is the members' mean curve; its
band is ``mean ± k z sigma`` pointwise, with ``sigma`` the members' standard deviation at that point,
``z = Phi^-1((1 + level) / 2)`` and ``k`` the *band scale*, fitted on the calibration rows so that the band
covers the share ``level`` of their curve points (:func:`band_scale`). The members' spread alone knows
nothing of the KL truncation or of what all members get wrong alike, so uncalibrated (``k = 1``) it is
usually too narrow; the scale is fitted on rows no member saw, and its coverage on other fresh rows is
:meth:`Ensemble.coverage`, measured, not assumed.

The band's API is shared with a ``gp`` surrogate's posterior band (:mod:`cranelib.surrogate.band`):
``predict(X, return_band=True, level=None)`` gives ``(mean, lo, hi)`` for both. :meth:`Ensemble.save` and
:meth:`Ensemble.load` keep an ensemble in one ``.npz`` file (format ``"cranelib-ensemble"``,
:mod:`cranelib.surrogate.fileformat`): the loaded ensemble predicts and bands bit-identically.
"""

from __future__ import annotations

import numpy as np

from .._common.validation import as_2d_finite, as_positive_int, as_real
from ..kl.expansion import KLExpansion
from . import fileformat
from .band import band_level, band_scale, coverage, running_mean_std, z_of
from .surrogate import Surrogate
from .kl_options import KLOptions, as_kl_options

__all__ = ["Ensemble", "band_scale", "coverage"]


class Ensemble:
    """Surrogates sharing one KL basis, trained with different seeds; mean curve and calibrated band.

    Create one with :meth:`fit`; the constructor takes fitted members.

    Parameters
    ----------
    members : sequence of Surrogate
        At least 2, with one input count and one time grid.
    scale : float
        Band scale ``k`` (> 0; 1: the members' spread as it is).
    level : float
        Stated coverage of the band, in (0, 1).
    calibration_rows : ndarray of int, optional
        Rows of the data given to :meth:`fit` that were held out to fit ``scale``.

    Attributes
    ----------
    members, scale, level, calibration_rows
    calibration_coverage : float or None
        Share of the calibration rows' curve points inside the band (at least ``level`` by construction).
    """

    def __init__(self, members, scale: float = 1.0, level: float = 0.95, calibration_rows=None,
                 calibration_coverage: float | None = None):
        members = list(members)
        if len(members) < 2 or not all(isinstance(m, Surrogate) for m in members):
            raise ValueError(f"members = {len(members)} objects is invalid; allowed: 2 or more Surrogate objects")
        m0 = members[0]
        if any(m.n_in != m0.n_in or not np.array_equal(m.t, m0.t) for m in members):
            raise ValueError("members must have one input count and one time grid")
        self.members = members
        self.scale = as_real("scale", scale, 0.0, np.inf, lo_open=True, hi_open=True)
        self.level = as_real("level", level, 0.0, 1.0, lo_open=True, hi_open=True)
        self.calibration_rows = calibration_rows
        self.calibration_coverage = calibration_coverage

    @property
    def n_members(self) -> int:
        return len(self.members)

    @property
    def t(self) -> np.ndarray:
        return self.members[0].t

    @property
    def z(self) -> float:
        """The normal quantile ``Phi^-1((1 + level) / 2)`` of the band (1.96 for 95 %)."""
        return z_of(self.level)

    @property
    def calibrated(self) -> bool:
        """Whether the band scale was fitted (then the band states :attr:`level` only)."""
        return self.calibration_rows is not None or self.scale != 1.0

    # ------------------------------------------------------------------ fit
    @classmethod
    def fit(cls, X, curves, t, p: int = 10, *, n_members: int = 5, calibration: float = 0.1, level: float = 0.95,
            seed=2023, **fit_options) -> "Ensemble":
        """Hold out calibration rows, fit one KL expansion and ``n_members`` seeds of the regressor, fit the band.

        Parameters
        ----------
        X : array_like, shape (Ns, n_in)
        curves : array_like, shape (Ns, nt)
        t : array_like, shape (nt,)
        p : int
            KL truncation order (as :meth:`Surrogate.fit`).
        n_members : int
            Surrogates in the ensemble (>= 2). Their seeds are drawn from ``seed``.
        calibration : float
            Share of the rows held out of the KL and the members to fit the band scale, in ``[0, 0.5]``
            (at least 2 rows); 0: no calibration, band scale 1.
        level : float
            Stated coverage of the band, in (0, 1). Default 0.95.
        seed : int
            Seeds the calibration rows and the members.
        **fit_options
            Passed to every :meth:`Surrogate.fit` (``regressor``, ``regressor_options``, ``input_names``, ``split``,
            ``kl``: its ``target`` and ``weights``, e.g. ``kl={"target": "static"}``; the ensemble fits the one
            expansion its members share, so not ``kl``'s ``fitted``); not ``seed``.

        Returns
        -------
        Ensemble
        """
        n_members = as_positive_int("n_members", n_members, 2)
        calibration = as_real("calibration", calibration, 0.0, 0.5)
        level = as_real("level", level, 0.0, 1.0, lo_open=True, hi_open=True)
        seed = as_positive_int("seed", seed, 0)
        options = as_kl_options(fit_options.pop("kl", None))
        if options.fitted is not None:
            raise ValueError("kl fitted cannot be given to Ensemble.fit; allowed: kl's target and weights (the "
                             "ensemble fits the expansion its members share)")
        X = as_2d_finite("X", X)
        curves = as_2d_finite("curves", curves)
        if curves.shape[0] != X.shape[0]:
            raise ValueError(f"curves has {curves.shape[0]} rows but X has {X.shape[0]}; they must match")
        ss_rows, ss_members = np.random.SeedSequence(seed).spawn(2)
        n = X.shape[0]
        n_cal = int(round(calibration * n))
        if calibration > 0 and n_cal < 2:
            raise ValueError(f"calibration = {calibration} of {n} rows gives {n_cal} rows; allowed: at least 2 "
                             "rows (a larger share or more rows), or calibration = 0")
        perm = np.random.default_rng(ss_rows).permutation(n)
        cal, train = np.sort(perm[:n_cal]), np.sort(perm[n_cal:])
        target = options.target
        target.check_inputs(X.shape[1])
        s = target.scale(X[train])
        scaled = curves[train] if s is None else curves[train] / s[:, None]
        kl = KLExpansion.fit(scaled, t, weights=options.weights)
        seeds = [int(v) for v in ss_members.generate_state(n_members)]
        shared = KLOptions(target=target, weights=options.weights, fitted=kl)
        members = [Surrogate.fit(X[train], curves[train], t, p, seed=sd, kl=shared, **fit_options)
                   for sd in seeds]
        ens = cls(members, 1.0, level)
        if n_cal:
            mean, sd = ens.mean_std(X[cal], warn=False)
            ens.scale = band_scale(curves[cal], mean, sd, level)
            ens.calibration_rows = cal
            ens.calibration_coverage = ens.coverage(X[cal], curves[cal])
        return ens

    # ------------------------------------------------------------------ predict
    def mean_std(self, X, *, warn: bool = True):
        """Mean and standard deviation (``ddof = 1``) of the members' curves at ``X``: two arrays ``(n, nt)``
        (or ``(nt,)`` for one row), curve units."""
        return running_mean_std(m.predict(X, warn=warn and k == 0) for k, m in enumerate(self.members))

    def predict_std(self, X) -> np.ndarray:
        """The members' pointwise standard deviation at ``X`` (curve units; as :meth:`Surrogate.predict_std
        <cranelib.surrogate.Surrogate.predict_std>` of a ``gp`` surrogate), before the band scale."""
        return self.mean_std(X, warn=False)[1]

    def predict(self, X, *, return_band: bool = False, level: float | None = None, warn: bool = True):
        """The members' mean curve at ``X``; with ``return_band`` also the band ``(lo, hi)``.

        The same call as :meth:`Surrogate.predict <cranelib.surrogate.Surrogate.predict>` of a ``gp`` surrogate.

        Parameters
        ----------
        X : array_like, shape (n, n_in) or (n_in,)
        return_band : bool
            Return ``(mean, lo, hi)`` with ``lo, hi = mean ∓ scale z sigma`` (curve units), ``sigma`` the
            members' standard deviation, ``z = Phi^-1((1 + level) / 2)``.
        level : float, optional
            Stated coverage of the band; default :attr:`level`. A calibrated ensemble states its :attr:`level`
            only (another level is refused); an uncalibrated one (scale 1) any level in (0, 1).
        warn : bool
            Warn outside the training domain (:class:`~cranelib.surrogate.ExtrapolationWarning`).

        Returns
        -------
        ndarray, shape (n, nt) or (nt,), or a tuple of three of them
        """
        if not return_band:
            if level is not None:
                raise ValueError("level is given without return_band=True; allowed: level with return_band=True")
            return self.mean_std(X, warn=warn)[0]
        level = band_level(self.level if level is None else level, self.level if self.calibrated else None)
        mean, sd = self.mean_std(X, warn=warn)
        half = self.scale * z_of(level) * sd
        return mean, mean - half, mean + half

    def __call__(self, X):
        """The mean curve (the model protocol of :mod:`cranelib.studies.uq`), without extrapolation warnings."""
        return self.predict(X, warn=False)

    def coverage(self, X, curves, level: float | None = None) -> float:
        """Share of the points of the reference ``curves`` (n, nt) at ``X`` inside the stated band."""
        mean, lo, hi = self.predict(X, return_band=True, level=level, warn=False)
        C = as_2d_finite("curves", curves, mean.shape[-1])
        if C.shape != np.atleast_2d(mean).shape:
            raise ValueError(f"curves has shape {C.shape}; expected {np.atleast_2d(mean).shape} for these X")
        return coverage(C, np.atleast_2d(lo), np.atleast_2d(hi))

    # ------------------------------------------------------------------ persistence
    def save(self, path, *, overwrite: bool = False) -> None:
        """Write the ensemble to a ``.npz`` file (arrays only, no pickle): every member in the surrogate
        layout, the band scale, level and calibration rows (:func:`cranelib.surrogate.fileformat.save_ensemble`).

        Parameters
        ----------
        path : str or os.PathLike
            File name, used exactly as given.
        overwrite : bool
            Replace an existing file. Default False: an existing ``path`` raises :class:`FileExistsError`.
            Written atomically (:func:`cranelib._common.io.atomic_write`): an interrupted save leaves nothing.
        """
        fileformat.save_ensemble(self, path, overwrite=overwrite)

    @classmethod
    def load(cls, path) -> "Ensemble":
        """Read an ensemble written by :meth:`save`; its predictions and bands are bit-identical to the saved one's.

        Raises
        ------
        FileNotFoundError
            If ``path`` does not exist.
        cranelib.surrogate.FormatError
            (a ``ValueError``) ``"not a cranelib ensemble file: <path>: <why>"`` for anything else that is wrong
            (truncated, not an archive, another format or version, a missing or malformed key, a broken member).
        """
        return fileformat.load_ensemble(path, cls, Surrogate)

    def __repr__(self):
        return (f"Ensemble({self.n_members} x {self.members[0].regressor.name}, target={self.members[0].target.name!r}, "
                f"level={self.level}, scale={self.scale:.3g})")
