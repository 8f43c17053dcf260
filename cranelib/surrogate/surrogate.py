"""KL reduction + regressor surrogate of the girder response (Trinh 2023, Sec. 3 and 4.2).

:class:`Surrogate` ties the truncated Karhunen–Loève expansion (:mod:`cranelib.kl.expansion`) to a regressor of the
KL coordinates from the inputs (:mod:`cranelib.surrogate.regressors`, one protocol for all). The paper's,
``regressor="lm-mlp"``, is a feed-forward network (:mod:`cranelib.nn.network`) trained by Levenberg–Marquardt
(:mod:`cranelib.nn.training.lm`):

1. fit the KL expansion on the curves and compute the reduced coordinates ``eta`` (Eq. 11),
2. split the rows at random into training / validation / test sets (MATLAB ``dividerand``:
   950 curves -> 760 / 95 / 95),
3. min–max normalize the inputs and ``eta`` with the training rows (Eq. 19),
4. train the 5 → (10, 10, 10, 10) → p network with early stopping on the validation set,
5. predict: de-normalize the network output and reconstruct the curves (Eq. 13).

The default, ``"lm-mlp-fast"``, trains the same network by a faster LM on curve-weighted coordinates; the
others (``"mlp-lbfgs"``, ``"gp"``, ``"pce"``, ``"rbf"``) replace steps 2–4 by their own fit on the training rows. Predictions outside the training domain (the per-column range of the training
inputs) raise an :class:`ExtrapolationWarning` naming the columns; :meth:`Surrogate.outside_domain`
gives the flags.

With ``kl={"target": "static"}`` (:mod:`cranelib.surrogate.target`) steps 1–5 work on each curve divided by its
configuration's static midspan deflection ``(m_c + m_p) g L³ / (48 EI)``, and the prediction is multiplied
back; the default target ``"curve"`` is the paper's surrogate, unchanged. :class:`cranelib.surrogate.Ensemble`
gives a prediction with a calibrated band from several seeds.

A fitted surrogate is saved to a plain ``.npz`` file that holds only numeric and string arrays
(no pickle); see :meth:`Surrogate.save` for the format.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..kl import metrics
from ..physics.params import check_named_inputs
from ..kl.expansion import KLExpansion, TruncatedKL
from .._common.validation import as_2d_finite, as_positive_int, as_real
from .band import band_level, band_scale, coverage, z_of
from .browser import browser_json
from .fileformat import load as _load, save as _save
from .regressors import Regressor, check_split, fit_on_rows, make_regressor
from .kl_options import as_kl_options
from .target import CurveTarget, Target, make_target

__all__ = ["Surrogate", "ExtrapolationWarning"]


class ExtrapolationWarning(UserWarning):
    """:meth:`Surrogate.predict` was asked for inputs outside the training domain (it extrapolates)."""


# ------------------------------------------------------------------------------ helpers
def _mode_shares(eta_err, lam):
    """Share of each KL mode in the (weighted) squared curve error ``sum_i lambda_i sum_n e_ni²``."""
    per = lam * np.sum(eta_err ** 2, axis=0)
    tot = per.sum()
    return per / tot if tot > 0 else np.zeros_like(per)


# ---------------------------------------------------------------------------- surrogate
class Surrogate:
    """KL expansion + regressor mapping crane inputs to response curves.

    Create one with :meth:`fit` or :meth:`load`; the constructor takes the fitted parts.

    Parameters
    ----------
    regressor : cranelib.surrogate.regressors.Regressor
        A fitted regressor of the ``p`` KL coordinates.
    kl : KLExpansion or TruncatedKL
        The expansion; only its mean, first ``p`` eigenpairs, weights and grid are used to predict.
    p : int
        KL truncation order = number of regressor outputs.
    domain : (array_like, array_like)
        Per-column ``(min, max)`` of the training inputs; outside it :meth:`predict` warns.
    input_names : sequence of str, optional
        Names of the input columns (for the crane: :data:`cranelib.INPUT_NAMES`). Default
        ``x0, x1, ...``: the surrogate knows nothing of what its inputs mean.
    split_indices : dict, optional
        ``{"train", "val", "test"}`` row indices into the data given to :meth:`fit`.
    record : dict, optional
        Training record: ``train_time_s``, and for a network ``history``, ``best_epoch``, ``n_epochs``,
        ``stop_reason``, ``trainer``, ``restart_index``, ``restart_val_mse``.
    target : cranelib.surrogate.target.Target, optional
        What ``kl`` and ``regressor`` describe (:mod:`cranelib.surrogate.target`): default the curves
        themselves (:class:`~cranelib.surrogate.target.CurveTarget`).

    Attributes
    ----------
    p, n_in : int
    regressor : cranelib.surrogate.regressors.Regressor
        The fitted regressor (``regressor.name`` its id; for the networks ``regressor.net``, ``regressor.theta``).
    domain : (ndarray, ndarray)
    kl : KLExpansion or TruncatedKL
    target : cranelib.surrogate.target.Target
        ``target.name`` is ``"curve"`` or ``"static"`` (the curves divided by their static deflection).
    train_result : TrainResult or None
        The kept training run of a network fitted in this session (``None`` after :meth:`load`).
    history : dict of ndarray
        Per-epoch training record (see :attr:`cranelib.nn.training.TrainResult.history`): MSE of the
        trainer's targets for train / val / test, ``mu``, gradient norm, and for ``"lm-mlp"`` the MSE in
        ``eta`` units (``*_mse_orig``); empty for the regressors that are not trained by epochs.
    best_epoch, n_epochs : int or None
        Epoch of the returned weights, and number of epochs run.
    stop_reason, trainer : str or None
    restart_index : int or None
    restart_val_mse : ndarray or None
    split_indices : dict of ndarray or None
    train_time_s : float or None
        Wall time of the regressor's fit (not of the KL fit).
    band_scale, band_level : float, float or None
        The band's scale fitted by :meth:`calibrate_band` at ``band_level`` (None: not calibrated, scale 1).
    """

    def __init__(self, regressor: Regressor, kl, p: int, domain, input_names=None, split_indices=None,
                 record: dict | None = None, target: Target | None = None):
        self.regressor = regressor
        self.p = int(p)
        lo, hi = (np.array(d, dtype=np.float64).reshape(-1) for d in domain)
        self.n_in = lo.size
        self.domain = (lo, hi)
        self.kl = kl
        self._tkl = kl.truncate(self.p) if isinstance(kl, KLExpansion) else kl
        if input_names is None:
            input_names = tuple(f"x{k}" for k in range(self.n_in))
        input_names = tuple(str(s) for s in input_names)
        if len(input_names) != self.n_in:
            raise ValueError(f"input_names has {len(input_names)} entries, expected n_in = {self.n_in}")
        self.input_names = input_names
        self.target = CurveTarget() if target is None else make_target(target)
        self.target.check_inputs(self.n_in)
        self.train_result = getattr(regressor, "train_result", None)
        rec = dict(record or {})
        self.history: dict = rec.get("history", {})
        self.best_epoch: int | None = rec.get("best_epoch")
        self.n_epochs: int | None = rec.get("n_epochs")
        self.stop_reason: str | None = rec.get("stop_reason")
        self.trainer: str | None = rec.get("trainer")
        self.train_time_s: float | None = rec.get("train_time_s")
        ri = rec.get("restart_index")
        self.restart_index: int | None = None if ri is None else int(ri)
        self.restart_val_mse = rec.get("restart_val_mse")
        self.split_indices = split_indices
        self.band_scale: float = 1.0  # set by calibrate_band, with the level it was fitted at
        self.band_level: float | None = None
        tk = self._tkl
        # curves = [eta, 1] @ B with B = [sqrt(lambda_i) phi_i^T ; mean]: one GEMM, no extra pass
        B = np.empty((self.p + 1, tk.nt))
        B[: self.p] = np.sqrt(tk.eigenvalues[: self.p])[:, None] * tk.eigenfunctions[:, : self.p].T
        B[self.p] = tk.mean
        self._recon = B

    def _check_X(self, X, name="X"):
        Xa = np.asarray(X, dtype=np.float64)
        single = Xa.ndim == 1
        if single:
            Xa = Xa[None, :]
        if Xa.ndim != 2 or Xa.shape[1] != self.n_in:
            raise ValueError(
                f"{name} must have shape (n, {self.n_in}) (columns {', '.join(self.input_names)}) "
                f"or ({self.n_in},), got shape {np.shape(X)}"
            )
        check_named_inputs(Xa, self.input_names, name)  # the same check as fit's
        return Xa, single

    def outside_domain(self, X) -> np.ndarray:
        """Flags ``X < min`` or ``X > max`` of the training inputs, per entry: bool, shape ``(n, n_in)`` or ``(n_in,)``."""
        Xa, single = self._check_X(X)
        out = (Xa < self.domain[0]) | (Xa > self.domain[1])
        return out[0] if single else out

    def _warn_outside(self, Xa):
        out = (Xa < self.domain[0]) | (Xa > self.domain[1])
        if out.any():
            cols = np.flatnonzero(out.any(axis=0))
            names = ", ".join(f"{self.input_names[j]} ({int(out[:, j].sum())} rows)" for j in cols)
            warnings.warn(f"{int(out.any(axis=1).sum())} of {Xa.shape[0]} input rows lie outside the training "
                          f"domain in columns {names}; the surrogate extrapolates there",
                          ExtrapolationWarning, stacklevel=3)

    def _eta(self, Xa, out=None):
        if out is None:
            out = np.empty((Xa.shape[0], self.p))
        return self.regressor.predict_into(Xa, out)

    def predict_eta(self, X, *, warn: bool = True) -> np.ndarray:
        """Reduced coordinates predicted by the regressor (de-normalized): of the curves, or with
        ``target = "static"`` of the curves divided by their static deflection.

        Parameters
        ----------
        X : array_like, shape (n, n_in) or (n_in,)
            Inputs in physical units, columns :attr:`input_names`.
        warn : bool
            Warn (:class:`ExtrapolationWarning`, naming the columns) when a row lies outside the training
            domain. Default True.

        Returns
        -------
        ndarray, shape (n, p) or (p,)
        """
        Xa, single = self._check_X(X)
        if warn:
            self._warn_outside(Xa)
        eta = self._eta(Xa)
        return eta[0] if single else eta

    def predict(self, X, *, warn: bool = True, return_band: bool = False, level: float | None = None):
        """Response curves ``mean + sum_i sqrt(lambda_i) eta_i(X) phi_i`` (Eq. 13) for inputs ``X`` (as in
        :meth:`predict_eta`), shape ``(n, nt)`` or ``(nt,)`` on the grid :attr:`t`.

        Equal (to rounding) to ``kl.reconstruct(predict_eta(X))`` (times the target's scale ``s(X)`` with
        ``target = "static"``); for the networks numpy only, no torch call.
        Inputs outside the training domain give an :class:`ExtrapolationWarning` unless ``warn=False``.

        With ``return_band=True`` (regressors that state their uncertainty: ``"gp"``) the result is
        ``(mean, lo, hi)``, the pointwise band ``mean ∓ band_scale z sigma`` of :meth:`predict_std` at the
        stated ``level`` (``z = Phi^-1((1 + level) / 2)``; default the calibrated level, else 0.95), the same
        call as :meth:`Ensemble.predict <cranelib.surrogate.Ensemble.predict>`. Uncalibrated (``band_scale``
        1) the band is the GP's own; :meth:`calibrate_band` fits the scale on rows no fit saw, and then the
        band states that level only. Any other regressor raises a one-line ValueError.
        """
        Xa, single = self._check_X(X)
        s = self.target.scale(Xa)  # refuses a row it cannot scale, before any work
        if level is not None and not return_band:
            raise ValueError("level is given without return_band=True; allowed: level with return_band=True")
        if return_band:
            level = band_level(level, self.band_level)
            sd = self._curve_std(Xa)  # before any work: refuses a regressor without a posterior
        if warn:
            self._warn_outside(Xa)
        eta1 = np.empty((Xa.shape[0], self.p + 1))
        eta1[:, self.p] = 1.0
        self._eta(Xa, out=eta1[:, : self.p])
        out = eta1 @ self._recon
        if s is not None:
            out *= s[:, None]
        if not return_band:
            return out[0] if single else out
        half = self.band_scale * z_of(level) * sd
        lo, hi = out - half, out + half
        return (out[0], lo[0], hi[0]) if single else (out, lo, hi)

    def _curve_std(self, Xa, asked="return_band=True"):  # s(x) sqrt(sigma(x)² @ B²), B: sqrt(lambda_i) phi_i
        std = getattr(self.regressor, "predict_std", None)
        if std is None:
            raise ValueError(f"{asked} is invalid for regressor = {self.regressor.name!r}: it states no "
                             "uncertainty of its predictions; allowed: regressor 'gp' (its posterior), or an Ensemble "
                             "of several seeds (cranelib.surrogate.Ensemble)")
        sd, s = np.sqrt(np.square(std(Xa)) @ np.square(self._recon[: self.p])), self.target.scale(Xa)
        return sd if s is None else sd * s[:, None]

    def predict_std(self, X) -> np.ndarray:
        """Pointwise standard deviation of the predicted curve (curve units), shape ``(n, nt)`` or ``(nt,)``
        (``"gp"`` only): the regressor's posterior standard deviation ``sigma_i(x)`` of each KL coordinate
        carried through the basis, ``s(x) sqrt(sum_i lambda_i phi_i(t)² sigma_i(x)²)``.

        It ignores the KL truncation error (the modes beyond ``p``, which no regressor predicts), the
        correlations between the coordinates' errors (one independent GP each) and the uncertainty of the
        GPs' hyper-parameters: uncalibrated it is a lower bound of the error, not an estimate;
        :meth:`calibrate_band` scales it to a stated coverage on rows no fit saw.
        """
        Xa, single = self._check_X(X)
        sd = self._curve_std(Xa, "predict_std")
        return sd[0] if single else sd

    def calibrate_band(self, X, curves, level: float = 0.95) -> float:
        """Fit :attr:`band_scale` on rows no fit saw (:func:`cranelib.surrogate.band.band_scale`, as the
        :class:`~cranelib.surrogate.Ensemble` does): the band then covers at least ``level`` of their curve
        points, and states that level only. Returns the coverage on these rows (measure it on other fresh rows
        with :meth:`coverage`).

        Parameters
        ----------
        X : array_like, shape (n, n_in)
            Calibration inputs: rows neither the KL expansion nor the regressor was fitted on.
        curves : array_like, shape (n, nt)
            Their reference curves.
        level : float
            Stated coverage, in (0, 1).
        """
        level = as_real("level", level, 0.0, 1.0, lo_open=True, hi_open=True)
        Xa, C = self._rows_and_curves(X, curves)
        mean = self.predict(Xa, warn=False)
        self.band_scale = band_scale(C, mean, self._curve_std(Xa, "calibrate_band"), level)
        self.band_level = level
        return self.coverage(Xa, C)

    def coverage(self, X, curves, level: float | None = None) -> float:
        """Share of the points of the reference ``curves`` (n, nt) at ``X`` inside the stated band."""
        Xa, C = self._rows_and_curves(X, curves)
        _, lo, hi = self.predict(Xa, warn=False, return_band=True, level=level)
        return coverage(C, lo, hi)

    def _rows_and_curves(self, X, curves):
        Xa, _ = self._check_X(X)
        C = as_2d_finite("curves", curves, self.nt)
        if C.shape[0] != Xa.shape[0]:
            raise ValueError(f"curves has {C.shape[0]} rows but X has {Xa.shape[0]}; they must match")
        return Xa, C

    def reconstruction_matrix(self) -> np.ndarray:
        """``B`` of shape ``(p + 1, nt)``: rows ``sqrt(lambda_i) phi_i`` (``i < p``), then the mean curve, so that
        ``predict(X) = [predict_eta(X), 1] @ B`` (Eq. 13). A copy."""
        return self._recon.copy()

    def export_json(self, path=None, *, overwrite: bool = False, **meta) -> str:
        """This surrogate as JSON for a web page (networks only): :func:`cranelib.surrogate.browser.browser_json`.

        Parameters
        ----------
        path : str or os.PathLike, optional
            File to write atomically; an existing one raises :class:`FileExistsError` unless ``overwrite``.
        overwrite : bool
            Replace an existing ``path``. Default False.
        **meta
            ``input_units``, ``defaults`` (the inputs the page starts from), ``curve_unit``.

        Returns
        -------
        str
            The JSON text; a page that evaluates it as the module docstring says reproduces
            :meth:`predict` to rounding.
        """
        return browser_json(self, path, overwrite=overwrite, **meta)

    def sobol_indices(self):
        """Pointwise first-order and total Sobol indices of the predicted curve (``"pce"`` only).

        Returns
        -------
        first, total : ndarray, shape (nt, n_in)
            From the chaos coefficients of the KL coordinates on the chaos's input distribution
            (:meth:`cranelib.surrogate.regressors.PCERegressor.sobol_indices`); NaN where the curve has no variance.
        """
        if not hasattr(self.regressor, "sobol_indices"):
            raise ValueError(f"regressor = {self.regressor.name!r} has no Sobol indices; allowed: 'pce'")
        if self.target.scale(np.ones((1, self.n_in))) is not None:
            raise ValueError(f"target = {self.target.name!r}: the chaos describes the scaled curve, not the curve; "
                             "allowed: target = 'curve'")
        return self.regressor.sobol_indices(self._recon[: self.p])

    @property
    def t(self) -> np.ndarray:
        """Time grid of the curves."""
        return self._tkl.t

    @property
    def nt(self) -> int:
        return self._tkl.nt

    # ------------------------------------------------------------------ fit
    @classmethod
    def fit(cls, X, curves, t, p: int = 10, *, regressor="lm-mlp-fast", regressor_options=None, split=None,
            seed=2023, input_names=None, kl=None) -> "Surrogate":
        """Fit the KL expansion and train the regressor of its coordinates.

        Parameters
        ----------
        X : array_like, shape (Ns, n_in)
            Inputs (physical units), one configuration per row; finite, no constant column.
        curves : array_like, shape (Ns, nt)
            Response curves of the same configurations; finite.
        t : array_like, shape (nt,)
            Time grid of the curves.
        p : int
            KL truncation order = number of regressor outputs, ``1 <= p <= kl.rank``. Paper: 10.
        regressor : str or cranelib.surrogate.regressors.Regressor
            ``"lm-mlp-fast"`` (default: the paper's network trained by our faster Levenberg–Marquardt),
            ``"lm-mlp"`` (the paper's network trained as the paper trains it, MATLAB ``trainlm``), ``"mlp-lbfgs"``,
            ``"gp"``, ``"pce"``, ``"rbf"`` (:mod:`cranelib.surrogate.regressors`), or an unfitted regressor
            object (its settings set on it, e.g. ``LMMLPRegressor(hidden=(10,) * 4, restarts=3, epochs=1000)``).
        regressor_options : dict, optional
            Constructor options of a regressor given by id (e.g. ``{"max_degree": 4}`` for ``"pce"``,
            ``{"restarts": 3, "epochs": 1000}`` for ``"lm-mlp"``).
        split : (float, float, float), optional
            Train / validation / test fractions (>= 0, sum 1). Row counts: ``n_val = round(f_val Ns)``,
            ``n_test = round(f_test Ns)``, the rest for training (950 -> 760 / 95 / 95). ``"lm-mlp"``
            divides the rows itself (early stopping on the validation rows), by default ``(0.8, 0.1, 0.1)``;
            the other regressors train on all rows, or with a ``split`` on its training rows only.
        seed : int
            Seeds the random split and the regressor's own draws (network initialization). The same seed
            reproduces the fit exactly.
        input_names : sequence of str, optional
            Column names of ``X`` (the crane's: :data:`cranelib.INPUT_NAMES`); default ``x0, x1, ...``.
        kl : KLOptions, dict, KLExpansion or None
            The KL choices in one record (:class:`cranelib.surrogate.KLOptions`): ``target`` (``"curve"``, the
            default and the paper's; ``"static"``: the curves divided by their static deflection), ``weights`` (the
            quadrature, default ``"trapezoid"``) and ``fitted`` (an expansion already fitted on exactly these scaled
            curves, to share one fit); e.g. ``kl={"target": "static"}``. A fitted ``KLExpansion`` alone is
            ``KLOptions(fitted=kl)``.

        Returns
        -------
        Surrogate

        Notes
        -----
        The KL expansion is fitted on all ``Ns`` curves (as in the paper); only the regressor sees
        the split. Normalizations use the training rows only.
        """
        reg = make_regressor(regressor, regressor_options)
        options = as_kl_options(kl)
        target = options.target
        X = as_2d_finite("X", X)
        curves = as_2d_finite("curves", curves)
        if curves.shape[0] != X.shape[0]:
            raise ValueError(
                f"curves has {curves.shape[0]} rows but X has {X.shape[0]}; they must match (one curve per row of X)"
            )
        Ns = X.shape[0]
        p = as_positive_int("p", p)
        check_split(reg, Ns, split)
        check_named_inputs(X, () if input_names is None else input_names)  # the same check as predict's
        target.check_inputs(X.shape[1])
        s = target.scale(X)
        if s is not None:
            curves = curves / s[:, None]
        kl = options.expansion(curves, t)
        if p > kl.rank:
            raise ValueError(
                f"p = {p} is out of range; allowed range: 1 <= p <= KL rank = {kl.rank} "
                f"({Ns} curves give rank <= {Ns - 1})"
            )
        eta = kl.transform(curves, p)
        idx, rows, record = fit_on_rows(reg, X, eta, split, seed, eigenvalues=kl.eigenvalues[:p])
        return cls(reg, kl, p, (X[rows].min(axis=0), X[rows].max(axis=0)), input_names=input_names,
                   split_indices=idx, record=record, target=target)

    def best_mse(self, units: str = "eta") -> dict:
        """MSE at the best epoch for the train / val / test rows (NaN for an empty set).

        Parameters
        ----------
        units : {"eta", "normalized"}
            ``"eta"``: in units of the KL coordinates (unit variance), as MATLAB reports the
            performance after reversing ``mapminmax``; ``"normalized"``: of the min–max
            normalized coordinates, the quantity minimized by the trainer.
        """
        if units not in ("eta", "normalized"):
            raise ValueError(f"units = {units!r} is invalid; allowed: 'eta', 'normalized'")
        if self.best_epoch is None or not self.history:
            raise ValueError("this surrogate has no training record")
        suffix = "_mse_orig" if units == "eta" else "_mse"
        out = {}
        for name in ("train", "val", "test"):
            h = self.history.get(name + suffix)
            out[name] = float(h[self.best_epoch]) if h is not None else float("nan")
        return out

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, X, curves) -> dict:
        """Accuracy of the surrogate on reference data.

        Parameters
        ----------
        X : array_like, shape (n, n_in)
        curves : array_like, shape (n, nt)
            Reference curves on the grid :attr:`t`.

        Returns
        -------
        dict
            ``r2`` (the paper's, against the pooled mean), ``r2_fluctuation`` (against the pointwise
            mean curve of ``curves``: the stricter one), ``mse``, ``relative_l2``, ``max_abs_error``
            (curve units) of the predicted curves (all points pooled, :mod:`cranelib.kl.metrics`); ``split``: :func:`cranelib.kl.metrics.error_split`
            into KL truncation (reference vs its p-term projection) and network regression
            (projection vs prediction); ``eta_mse`` and ``eta_r2``: of the predicted vs the
            projected reduced coordinates (of the scaled curves with ``target = "static"``); ``eta_mse_per_mode`` (shape ``(p,)``) and
            ``mode_error_share`` (shape ``(p,)``, sums to 1): each KL coordinate's part of the network error.
        """
        self._check_X(X)
        if np.ndim(X) != 2:
            raise ValueError(f"X must be 2-D (n, {self.n_in}), got shape {np.shape(X)}")
        Xa, C = self._rows_and_curves(X, curves)
        pred = self.predict(Xa, warn=False)
        s = self.target.scale(Xa)
        eta_ref = self._tkl.transform(C if s is None else C / s[:, None], self.p)
        proj = self._tkl.reconstruct(eta_ref)
        if s is not None:
            proj = proj * s[:, None]
        eta_pred = self.predict_eta(Xa, warn=False)
        return {
            "r2": metrics.r2_score(C, pred),
            "r2_fluctuation": metrics.r2_fluctuation(C, pred) if C.shape[0] > 1 else float("nan"),
            "mse": metrics.mse(C, pred),
            "relative_l2": metrics.relative_l2(C, pred),
            "max_abs_error": metrics.max_abs_error(C, pred),
            "split": metrics.error_split(C, proj, pred),
            "eta_mse": metrics.mse(eta_ref, eta_pred),
            "eta_r2": metrics.r2_score(eta_ref, eta_pred) if C.shape[0] > 1 else float("nan"),
            # which reduced coordinate carries the residual: per-mode MSE of eta and its share of the
            # network's curve error (modes are orthonormal, so curve error = sum_i lambda_i (eta error)²)
            "eta_mse_per_mode": np.mean((eta_ref - eta_pred) ** 2, axis=0),
            "mode_error_share": _mode_shares(eta_ref - eta_pred, self._tkl.eigenvalues[: self.p]),
        }

    # ------------------------------------------------------------------ persistence
    def save(self, path, overwrite: bool = False) -> None:
        """Write the surrogate to a ``.npz`` file (arrays only, no pickle; format in :mod:`cranelib.surrogate.fileformat`).

        Parameters
        ----------
        path : str or os.PathLike
            File name, used exactly as given (no suffix is appended; ``.npz`` is conventional).
        overwrite : bool
            Replace an existing file. Default False: an existing ``path`` raises
            :class:`FileExistsError`. The file is written atomically (:func:`cranelib._common.io.atomic_write`):
            an interrupted save never leaves a partial file at ``path`` or a temporary file beside it.
        """
        _save(self, path, overwrite=overwrite)

    @classmethod
    def load(cls, path) -> "Surrogate":
        """Read a surrogate written by :meth:`save`; predicts bit-identically to the saved one.

        Raises
        ------
        FileNotFoundError
            If ``path`` does not exist.
        cranelib.surrogate.FormatError
            (a ``ValueError``) ``"not a cranelib surrogate file: ..."`` for anything else that is wrong: not an
            npz archive, truncated or corrupted, pickled content, members that are not arrays, wrong format id
            or version, missing keys, inconsistent shapes, non-finite values. Files of format versions 1, 2
            and 3 are read (1 and 2 as ``target = "curve"``).
        """
        return _load(path, cls)

    def __repr__(self):
        tr = f", best_epoch={self.best_epoch}" if self.best_epoch is not None else ""
        tg = "" if self.target.name == "curve" else f", target={self.target.name!r}"
        return f"Surrogate({self.regressor.name}, n_in={self.n_in}, p={self.p}, nt={self.nt}{tg}{tr})"
