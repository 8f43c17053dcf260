"""KL + neural-network surrogate of the girder response (Trinh 2023, Sec. 3 and 4.2).

:class:`Surrogate` ties the truncated Karhunen–Loève expansion (:mod:`cranelib.kl`) to the
feed-forward network (:mod:`cranelib.nn`) trained by Levenberg–Marquardt (:mod:`cranelib.lm`):

1. fit the KL expansion on the curves and compute the reduced coordinates ``eta`` (Eq. 11),
2. split the rows at random into training / validation / test sets (MATLAB ``dividerand``:
   950 curves -> 760 / 95 / 95),
3. min–max normalize the inputs and ``eta`` with the training rows (Eq. 19),
4. train the 5 → (10, 10, 10, 10) → p network with early stopping on the validation set,
5. predict: de-normalize the network output and reconstruct the curves (Eq. 13).

A fitted surrogate is saved to a plain ``.npz`` file that holds only numeric and string arrays
(no pickle); see :meth:`Surrogate.save` for the format.
"""

from __future__ import annotations

import time

import numpy as np

from .kl import KLExpansion, TruncatedKL
from .lm import TrainResult, train_adam, train_lm
from ._common import as_2d_finite, as_positive_int
from ._surrogate_io import FORMAT_ID, FORMAT_VERSION  # noqa: F401  (re-exported)
from ._surrogate_io import load as _load
from ._surrogate_io import save as _save
from .nn import MLP, MinMaxScaler

__all__ = ["Surrogate", "TruncatedKL"]

_TRAINERS = ("lm", "adam")


# ------------------------------------------------------------------------------ helpers
def _split_sizes(n: int, split) -> tuple[int, int, int]:
    try:
        r = tuple(float(x) for x in split)
    except (TypeError, ValueError):
        raise ValueError(f"split = {split!r} is invalid; allowed: three fractions (train, val, test)") from None
    if len(r) != 3 or not all(np.isfinite(r)) or min(r) < 0 or abs(sum(r) - 1.0) > 1e-9 or r[0] <= 0:
        raise ValueError(
            f"split = {split!r} is invalid; allowed: (train, val, test) fractions >= 0 summing to 1 with train > 0"
        )
    n_val = int(round(r[1] * n))
    n_test = int(round(r[2] * n))
    n_train = n - n_val - n_test
    if n_train < 2:
        raise ValueError(
            f"split = {split!r} leaves {n_train} training rows out of {n}; at least 2 are required"
        )
    return n_train, n_val, n_test


def _train_one(trainer, net, X, Y, Xv, Yv, Xte, Yte, seed_seq, target_scale, options):
    """One training run (module level, so that worker processes can run it)."""
    train_fn = train_lm if trainer == "lm" else train_adam
    return train_fn(net, X, Y, Xv, Yv, Xte, Yte, seed=np.random.default_rng(seed_seq),
                    target_scale=target_scale, **options)


def _rows(Xn, En, rows):
    """``(Xn[rows], En[rows])``, or ``(None, None)`` for an empty set."""
    if rows.size == 0:
        return None, None
    return Xn[rows], En[rows]


def _mode_shares(eta_err, lam):
    """Share of each KL mode in the (weighted) squared curve error ``sum_i lambda_i sum_n e_ni²``."""
    per = lam * np.sum(eta_err ** 2, axis=0)
    tot = per.sum()
    return per / tot if tot > 0 else np.zeros_like(per)


# ---------------------------------------------------------------------------- surrogate
class Surrogate:
    """KL expansion + neural network mapping crane inputs to response curves.

    Create one with :meth:`fit` or :meth:`load`; the constructor takes the fitted parts.

    Parameters
    ----------
    net : MLP
        Architecture (``n_out = p``).
    theta : ndarray, shape (net.n_params,)
        Trained parameters.
    x_scaler, eta_scaler : MinMaxScaler
        Normalization of the inputs and of ``eta`` (fitted on the training rows).
    kl : KLExpansion or TruncatedKL
        The expansion; only its mean, first ``p`` eigenpairs, weights and grid are used to predict.
    input_names : sequence of str, optional
        Names of the input columns (for the crane: :data:`cranelib.INPUT_NAMES`). Default
        ``x0, x1, ...``: the surrogate knows nothing of what its inputs mean.
    train_result : TrainResult, optional
        Training record.
    split_indices : dict, optional
        ``{"train", "val", "test"}`` row indices into the data given to :meth:`fit`.

    Attributes
    ----------
    p : int
        KL truncation order = number of network outputs.
    kl : KLExpansion or TruncatedKL
    history : dict of ndarray
        Per-epoch training record (see :attr:`cranelib.lm.TrainResult.history`): MSE of the
        min–max normalized ``eta`` for train / val / test, ``mu``, gradient norm, and the MSE in
        ``eta`` units (``*_mse_orig``).
    best_epoch, n_epochs : int
        Epoch of the returned weights, and number of epochs run.
    stop_reason : str
    split_indices : dict of ndarray
    train_time_s : float
        Wall time of the network training (not of the KL fit).
    """

    def __init__(self, net: MLP, theta, x_scaler: MinMaxScaler, eta_scaler: MinMaxScaler, kl,
                 input_names=None, train_result: TrainResult | None = None, split_indices=None,
                 record: dict | None = None):
        self.net = net
        self.theta = np.array(theta, dtype=np.float64)
        self.theta.flags.writeable = False
        self.x_scaler = x_scaler
        self.eta_scaler = eta_scaler
        self.p = net.n_out
        if isinstance(kl, KLExpansion):
            self.kl = kl
            self._tkl = kl.truncate(self.p)
        else:
            self.kl = kl
            self._tkl = kl
        if input_names is None:
            input_names = tuple(f"x{k}" for k in range(net.n_in))
        input_names = tuple(str(s) for s in input_names)
        if len(input_names) != net.n_in:
            raise ValueError(f"input_names has {len(input_names)} entries, expected n_in = {net.n_in}")
        self.input_names = input_names
        self.train_result = train_result
        rec = dict(record or {})
        if train_result is not None:
            rec.setdefault("history", train_result.history)
            rec.setdefault("best_epoch", train_result.best_epoch)
            rec.setdefault("n_epochs", train_result.epochs)
            rec.setdefault("stop_reason", train_result.stop_reason)
            rec.setdefault("trainer", train_result.method)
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
        self._build_cache()

    # ------------------------------------------------------------------ fast evaluation
    def _build_cache(self):
        """Contiguous numpy copies of everything ``predict`` needs (no per-call overhead)."""
        layers = self.net.unflatten(self.theta)
        self._WT = [np.ascontiguousarray(W.T) for W, _ in layers]
        self._b = [np.ascontiguousarray(b) for _, b in layers]
        self._xmin = self.x_scaler.data_min.copy()
        self._xrange = self.x_scaler.data_max - self.x_scaler.data_min
        self._emin = self.eta_scaler.data_min.copy()
        self._erange = self.eta_scaler.data_max - self.eta_scaler.data_min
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
        if Xa.ndim != 2 or Xa.shape[1] != self.net.n_in:
            raise ValueError(
                f"{name} must have shape (n, {self.net.n_in}) (columns {', '.join(self.input_names)}) "
                f"or ({self.net.n_in},), got shape {np.shape(X)}"
            )
        if not np.all(np.isfinite(Xa)):
            bad = np.argwhere(~np.isfinite(Xa))[0]
            raise ValueError(f"{name} contains a non-finite value at row {bad[0]}, column {bad[1]}")
        return Xa, single

    def _eta(self, Xa, out=None):
        z = (Xa - self._xmin) / self._xrange
        last = len(self._WT) - 1
        sig = self.net.activation == "sigmoid"
        for k, (WT, b) in enumerate(zip(self._WT, self._b)):
            z = z @ WT
            z += b
            if k < last:
                if sig:
                    with np.errstate(over="ignore"):
                        np.negative(z, out=z)
                        np.exp(z, out=z)
                        z += 1.0
                        np.reciprocal(z, out=z)
                else:
                    np.tanh(z, out=z)
        return np.add(np.multiply(z, self._erange, out=z), self._emin, out=z if out is None else out)

    def predict_eta(self, X) -> np.ndarray:
        """Reduced coordinates predicted by the network (de-normalized).

        Parameters
        ----------
        X : array_like, shape (n, n_in) or (n_in,)
            Inputs in physical units, columns :attr:`input_names`.

        Returns
        -------
        ndarray, shape (n, p) or (p,)
        """
        Xa, single = self._check_X(X)
        eta = self._eta(Xa)
        return eta[0] if single else eta

    def predict(self, X) -> np.ndarray:
        """Response curves ``mean + sum_i sqrt(lambda_i) eta_i(X) phi_i`` (Eq. 13) for inputs ``X`` (as in
        :meth:`predict_eta`), shape ``(n, nt)`` or ``(nt,)`` on the grid :attr:`t`.

        Equal (to rounding) to ``kl.reconstruct(predict_eta(X))``; numpy only, no torch call.
        """
        Xa, single = self._check_X(X)
        eta1 = np.empty((Xa.shape[0], self.p + 1))
        eta1[:, self.p] = 1.0
        self._eta(Xa, out=eta1[:, : self.p])
        out = eta1 @ self._recon
        return out[0] if single else out

    @property
    def t(self) -> np.ndarray:
        """Time grid of the curves."""
        return self._tkl.t

    @property
    def nt(self) -> int:
        return self._tkl.nt

    # ------------------------------------------------------------------ fit
    @classmethod
    def fit(cls, X, curves, t, p: int = 10, *, hidden=(10, 10, 10, 10), activation: str = "sigmoid",
            trainer: str = "lm", split=(0.8, 0.1, 0.1), seed=2023, kl_weights="trapezoid",
            input_names=None, restarts: int = 1, n_jobs: int = 1, **trainer_options) -> "Surrogate":
        """Fit the KL expansion and train the network.

        Parameters
        ----------
        X : array_like, shape (Ns, n_in)
            Inputs (physical units), one configuration per row; finite, no constant column.
        curves : array_like, shape (Ns, nt)
            Response curves of the same configurations; finite.
        t : array_like, shape (nt,)
            Time grid of the curves.
        p : int
            KL truncation order = number of network outputs, ``1 <= p <= kl.rank``. Paper: 10.
        hidden : tuple of int
            Hidden-layer widths. Paper: ``(10, 10, 10, 10)``.
        activation : {"sigmoid", "tanh"}
        trainer : {"lm", "adam"}
            :func:`cranelib.lm.train_lm` (paper, MATLAB ``trainlm``) or :func:`cranelib.lm.train_adam`.
        split : (float, float, float)
            Train / validation / test fractions (>= 0, sum 1). Row counts: ``n_val = round(f_val Ns)``,
            ``n_test = round(f_test Ns)``, the rest for training (950 -> 760 / 95 / 95).
        seed : int
            Seeds the random split and the network initialization (two independent streams of
            ``numpy.random.SeedSequence(seed)``). The same seed reproduces the fit exactly.
        kl_weights : {"trapezoid", "none", None} or array_like
            Quadrature weights of the KL inner product, see :class:`cranelib.kl.KLExpansion`.
        input_names : sequence of str, optional
            Column names of ``X`` (the crane's: :data:`cranelib.INPUT_NAMES`); default ``x0, x1, ...``.
        restarts : int
            Number of independent trainings (>= 1), each with its own random train / validation /
            test division and initial weights, as MATLAB's ``train`` re-divides the data on every
            call. The run with the lowest validation MSE (in eta units) at its best epoch is kept.
            Early stopping with ``max_fail = 6`` can end a run within its first epochs when the
            validation set holds an input far in the tail of the distribution (the network must
            extrapolate there, and that one error dominates the validation MSE): a few restarts make
            the result robust. ``train_time_s`` is the total; ``restart_val_mse`` lists every run.
        n_jobs : int
            Train the restarts in this many worker processes (>= 1; default 1, in this process).
            The weights do not depend on it (each training uses the trainer's fixed thread count);
            the workers start with a fresh interpreter, which costs about a second.
        **trainer_options
            Passed to the trainer (e.g. ``epochs``, ``mu``, ``max_fail``, ``lr``).

        Returns
        -------
        Surrogate

        Notes
        -----
        The KL expansion is fitted on all ``Ns`` curves (as in the paper); only the network sees
        the split. The min–max scalers use the training rows only.
        """
        if trainer not in _TRAINERS:
            raise ValueError(f"trainer = {trainer!r} is invalid; allowed: {', '.join(map(repr, _TRAINERS))}")
        for key in ("X_val", "Y_val", "X_test", "Y_test", "seed", "target_scale"):
            if key in trainer_options:
                raise ValueError(f"trainer option {key!r} is set by Surrogate.fit and cannot be passed")
        X = as_2d_finite("X", X)
        curves = as_2d_finite("curves", curves)
        if curves.shape[0] != X.shape[0]:
            raise ValueError(
                f"curves has {curves.shape[0]} rows but X has {X.shape[0]}; they must match (one curve per row of X)"
            )
        Ns = X.shape[0]
        p = as_positive_int("p", p)
        net = MLP(n_in=X.shape[1], n_out=p, hidden=hidden, activation=activation)
        n_train, n_val, n_test = _split_sizes(Ns, split)
        ss_split, ss_init = np.random.SeedSequence(seed).spawn(2)

        kl = KLExpansion.fit(curves, t, weights=kl_weights)
        if p > kl.rank:
            raise ValueError(
                f"p = {p} is out of range; allowed range: 1 <= p <= KL rank = {kl.rank} "
                f"({Ns} curves give rank <= {Ns - 1})"
            )
        eta = kl.transform(curves, p)

        restarts = as_positive_int("restarts", restarts)
        streams = [(ss_split, ss_init)] if restarts == 1 else [tuple(c.spawn(2)) for c in ss_init.spawn(restarts)]
        jobs = []
        for st_split, st_init in streams:
            perm = np.random.default_rng(st_split).permutation(Ns)
            idx = {
                "train": np.sort(perm[:n_train]),
                "val": np.sort(perm[n_train:n_train + n_val]),
                "test": np.sort(perm[n_train + n_val:]),
            }
            x_scaler = MinMaxScaler().fit(X[idx["train"]], "X (training rows)")
            eta_scaler = MinMaxScaler().fit(eta[idx["train"]], "eta (training rows)")
            Xn = x_scaler.transform(X)
            En = eta_scaler.transform(eta)
            Xv, Yv = _rows(Xn, En, idx["val"])
            Xte, Yte = _rows(Xn, En, idx["test"])
            args = (trainer, net, Xn[idx["train"]], En[idx["train"]], Xv, Yv, Xte, Yte, st_init,
                    eta_scaler.scale, trainer_options)
            jobs.append((args, idx, x_scaler, eta_scaler))
        n_jobs = min(as_positive_int("n_jobs", n_jobs), len(jobs))
        t0 = time.perf_counter()
        if n_jobs == 1:
            results = [_train_one(*a) for a, *_ in jobs]
        else:
            import concurrent.futures
            import multiprocessing

            # "spawn": torch's thread pools are not fork-safe. Each worker trains with the trainer's
            # fixed thread count, so the weights are bit-identical to n_jobs = 1.
            with concurrent.futures.ProcessPoolExecutor(
                    max_workers=n_jobs, mp_context=multiprocessing.get_context("spawn")) as ex:
                results = list(ex.map(_train_one, *zip(*(a for a, *_ in jobs))))
        runs = [(res, idx, xs, es) for res, (_, idx, xs, es) in zip(results, jobs)]

        def score(r):
            h = r.val_mse_orig if r.val_mse_orig is not None else r.train_mse_orig
            return float(h[r.best_epoch])

        best = min(range(len(runs)), key=lambda i: score(runs[i][0]))
        res, idx, x_scaler, eta_scaler = runs[best]
        train_time = time.perf_counter() - t0
        record = {"train_time_s": train_time, "restart_index": best,
                  "restart_val_mse": np.array([score(r[0]) for r in runs])}
        return cls(net, res.theta, x_scaler, eta_scaler, kl, input_names=input_names, train_result=res,
                   split_indices=idx, record=record)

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
            (curve units) of the predicted curves (all points pooled, :mod:`cranelib.metrics`); ``split``: :func:`cranelib.metrics.error_split`
            into KL truncation (reference vs its p-term projection) and network regression
            (projection vs prediction); ``eta_mse`` and ``eta_r2``: of the predicted vs the
            projected reduced coordinates; ``eta_mse_per_mode`` (shape ``(p,)``) and
            ``mode_error_share`` (shape ``(p,)``, sums to 1): each KL coordinate's part of the network error.
        """
        from . import metrics

        Xa, _ = self._check_X(X)
        if Xa.ndim != 2 or np.ndim(X) != 2:
            raise ValueError(f"X must be 2-D (n, {self.net.n_in}), got shape {np.shape(X)}")
        C = as_2d_finite("curves", curves, self.nt)
        if C.shape[0] != Xa.shape[0]:
            raise ValueError(f"curves has {C.shape[0]} rows but X has {Xa.shape[0]}; they must match")
        pred = self.predict(Xa)
        eta_ref = self._tkl.transform(C, self.p)
        proj = self._tkl.reconstruct(eta_ref)
        eta_pred = self.predict_eta(Xa)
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
        """Write the surrogate to a ``.npz`` file (arrays only, no pickle; format in :mod:`cranelib._surrogate_io`).

        Parameters
        ----------
        path : str or os.PathLike
            File name, used exactly as given (no suffix is appended; ``.npz`` is conventional).
        overwrite : bool
            Replace an existing file. Default False: an existing ``path`` raises
            :class:`FileExistsError`. The file is written atomically (:func:`cranelib._io.atomic_write`):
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
        ValueError
            ``"not a cranelib surrogate file: ..."`` for anything else that is wrong: not an npz
            archive, truncated or corrupted, pickled content, members that are not arrays, wrong
            format id or version, missing keys, inconsistent shapes, non-finite values.
        """
        return _load(path, cls)

    def __repr__(self):
        layers = "-".join(str(s) for s in self.net.layer_sizes)
        tr = f", best_epoch={self.best_epoch}" if self.best_epoch is not None else ""
        return f"Surrogate({layers} {self.net.activation}, p={self.p}, nt={self.nt}{tr})"
