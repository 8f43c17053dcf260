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

import os
import tempfile
import time
import zipfile
import zlib

import numpy as np

from .kl import KLExpansion
from .lm import TrainResult, train_adam, train_lm
from .nn import ACTIVATIONS, MLP, MinMaxScaler, _as_2d_finite, _as_positive_int

__all__ = ["Surrogate", "TruncatedKL", "FORMAT_ID", "FORMAT_VERSION"]

#: Identifier stored in every surrogate file (key ``format``).
FORMAT_ID = "cranelib-surrogate"
#: Version of the file layout (key ``format_version``).
FORMAT_VERSION = 1

_ACT_NAMES = {code: name for name, code in ACTIVATIONS.items()}
_TRAINERS = ("lm", "adam")


# ------------------------------------------------------------------------- truncated KL
class TruncatedKL:
    """The part of a fitted :class:`~cranelib.kl.KLExpansion` a surrogate needs: the mean, all
    eigenvalues and the first ``p`` eigenfunctions.

    It offers the same :meth:`transform`, :meth:`reconstruct`, :meth:`project` and :meth:`err`
    as ``KLExpansion`` for orders ``<= p`` (formulas identical, Eqs. 11, 13, 15), and is what a
    loaded surrogate exposes as :attr:`Surrogate.kl`.

    Parameters
    ----------
    t : ndarray, shape (nt,)
    weights : ndarray, shape (nt,)
        Quadrature weights of the inner product.
    mean : ndarray, shape (nt,)
    eigenvalues : ndarray, shape (n_eig,)
        All eigenvalues, descending (only the first ``p`` are needed for prediction; the rest
        give :meth:`err`).
    eigenfunctions : ndarray, shape (nt, p)
    rank : int
        Numerical rank of the original expansion.
    """

    def __init__(self, t, weights, mean, eigenvalues, eigenfunctions, rank):
        self.t = np.asarray(t, dtype=np.float64)
        self.weights = np.asarray(weights, dtype=np.float64)
        self.mean = np.asarray(mean, dtype=np.float64)
        self.eigenvalues = np.asarray(eigenvalues, dtype=np.float64)
        self.eigenfunctions = np.asarray(eigenfunctions, dtype=np.float64)
        self.rank = int(rank)
        for a in (self.t, self.weights, self.mean, self.eigenvalues, self.eigenfunctions):
            a.flags.writeable = False

    @classmethod
    def from_kl(cls, kl: KLExpansion, p: int) -> "TruncatedKL":
        """Copy the first ``p`` eigenpairs (and all eigenvalues) of a fitted expansion."""
        return cls(kl.t.copy(), kl.weights.copy(), kl.mean.copy(), kl.eigenvalues.copy(),
                   np.ascontiguousarray(kl.eigenfunctions[:, :p]), kl.rank)

    @property
    def p(self) -> int:
        """Number of stored eigenfunctions."""
        return self.eigenfunctions.shape[1]

    @property
    def nt(self) -> int:
        return self.t.size

    def _check_p(self, p) -> int:
        if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or not 0 <= p <= self.p:
            raise ValueError(f"p = {p!r} is out of range; allowed range: 0 <= p <= {self.p} (stored eigenfunctions)")
        return int(p)

    def _curves(self, curves, name="curves"):
        x = np.asarray(curves, dtype=np.float64)
        if x.ndim not in (1, 2) or x.shape[-1] != self.nt:
            raise ValueError(f"{name} must have shape (n, {self.nt}) or ({self.nt},), got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{name} contains non-finite values; all entries must be finite")
        return x

    def transform(self, curves, p: int) -> np.ndarray:
        """``eta_i = <tau - mean, phi_i> / sqrt(lambda_i)`` (Eq. 11) for ``i <= p``."""
        p = self._check_p(p)
        x = self._curves(curves)
        return (((x - self.mean) * self.weights) @ self.eigenfunctions[:, :p]) / np.sqrt(self.eigenvalues[:p])

    def reconstruct(self, eta) -> np.ndarray:
        """``mean + sum_i sqrt(lambda_i) eta_i phi_i`` (Eq. 13)."""
        e = np.asarray(eta, dtype=np.float64)
        if e.ndim not in (1, 2) or e.shape[-1] > self.p:
            raise ValueError(f"eta must have shape (n, p) or (p,) with p <= {self.p}, got {e.shape}")
        if not np.all(np.isfinite(e)):
            raise ValueError("eta contains non-finite values; all entries must be finite")
        p = e.shape[-1]
        return self.mean + (e * np.sqrt(self.eigenvalues[:p])) @ self.eigenfunctions[:, :p].T

    def project(self, curves, p: int) -> np.ndarray:
        """``reconstruct(transform(curves, p))``."""
        return self.reconstruct(self.transform(curves, p))

    def err(self, p):
        """``Err(p)`` of Eq. 15 as the tail sum ``sum_{i>p} lambda_i / sum_i lambda_i``."""
        lam = self.eigenvalues
        tail = np.zeros(lam.size + 1)
        tail[:-1] = np.cumsum(lam[::-1])[::-1]
        pa = np.asarray(p)
        if pa.dtype.kind not in "iu" or np.any(pa < 0) or np.any(pa > self.rank):
            raise ValueError(f"p = {p!r} is out of range; allowed range: 0 <= p <= rank = {self.rank}")
        out = tail[pa] / tail[0]
        return float(out) if np.ndim(out) == 0 else out

    def __repr__(self):
        return f"TruncatedKL(nt={self.nt}, p={self.p}, rank={self.rank})"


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


def _fmt_err(path, why):
    return ValueError(f"not a cranelib surrogate file: {os.fspath(path)!r}: {why}")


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
        Names of the input columns. Default: :data:`cranelib.params.INPUT_NAMES` for 5 inputs,
        else ``x0, x1, ...``.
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
            self._tkl = TruncatedKL.from_kl(kl, self.p)
        else:
            self.kl = kl
            self._tkl = kl
        if input_names is None:
            if net.n_in == 5:
                from .params import INPUT_NAMES

                input_names = INPUT_NAMES
            else:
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
        self.restart_index: int = int(rec.get("restart_index", 0))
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
        """Response curves ``mean + sum_i sqrt(lambda_i) eta_i(X) phi_i`` (Eq. 13).

        Parameters
        ----------
        X : array_like, shape (n, n_in) or (n_in,)
            Inputs in physical units, columns :attr:`input_names`.

        Returns
        -------
        ndarray, shape (n, nt) or (nt,)
            Curves on the grid :attr:`t`. Equal (to rounding) to
            ``kl.reconstruct(predict_eta(X))``; numpy only, no torch call.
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
            Column names of ``X``; default the paper's ``("EI", "m_b", "m_c", "m_p", "l")`` for 5 columns.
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
        X = _as_2d_finite("X", X)
        curves = _as_2d_finite("curves", curves)
        if curves.shape[0] != X.shape[0]:
            raise ValueError(
                f"curves has {curves.shape[0]} rows but X has {X.shape[0]}; they must match (one curve per row of X)"
            )
        Ns = X.shape[0]
        p = _as_positive_int("p", p)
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

        restarts = _as_positive_int("restarts", restarts)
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
        n_jobs = min(_as_positive_int("n_jobs", n_jobs), len(jobs))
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
            ``r2``, ``mse``, ``relative_l2``, ``max_abs_error`` of the predicted curves (all
            points pooled, :mod:`cranelib.metrics`); ``split``: :func:`cranelib.metrics.error_split`
            into KL truncation (reference vs its p-term projection) and network regression
            (projection vs prediction); ``eta_mse`` and ``eta_r2``: of the predicted vs the
            projected reduced coordinates.
        """
        from . import metrics

        Xa, _ = self._check_X(X)
        if Xa.ndim != 2 or np.ndim(X) != 2:
            raise ValueError(f"X must be 2-D (n, {self.net.n_in}), got shape {np.shape(X)}")
        C = _as_2d_finite("curves", curves, self.nt)
        if C.shape[0] != Xa.shape[0]:
            raise ValueError(f"curves has {C.shape[0]} rows but X has {Xa.shape[0]}; they must match")
        pred = self.predict(Xa)
        eta_ref = self._tkl.transform(C, self.p)
        proj = self._tkl.reconstruct(eta_ref)
        eta_pred = self.predict_eta(Xa)
        return {
            "r2": metrics.r2_score(C, pred),
            "mse": metrics.mse(C, pred),
            "relative_l2": metrics.relative_l2(C, pred),
            "max_abs_error": metrics.max_abs_error(C, pred),
            "split": metrics.error_split(C, proj, pred),
            "eta_mse": metrics.mse(eta_ref, eta_pred),
            "eta_r2": metrics.r2_score(eta_ref, eta_pred) if C.shape[0] > 1 else float("nan"),
        }

    # ------------------------------------------------------------------ persistence
    def _arrays(self) -> dict:
        tk = self._tkl
        a = {
            "format": np.array(FORMAT_ID),
            "format_version": np.array(FORMAT_VERSION, dtype=np.int64),
            "n_in": np.array(self.net.n_in, dtype=np.int64),
            "p": np.array(self.p, dtype=np.int64),
            "hidden": np.array(self.net.hidden, dtype=np.int64),
            "activation": np.array(ACTIVATIONS[self.net.activation], dtype=np.int64),
            "input_names": np.array(self.input_names, dtype=np.str_),
            "x_min": self.x_scaler.data_min,
            "x_max": self.x_scaler.data_max,
            "eta_min": self.eta_scaler.data_min,
            "eta_max": self.eta_scaler.data_max,
            "t": tk.t,
            "kl_weights": tk.weights,
            "kl_mean": tk.mean,
            "kl_eigenvalues": tk.eigenvalues,
            "kl_eigenfunctions": np.ascontiguousarray(tk.eigenfunctions[:, : self.p]),
            "kl_rank": np.array(tk.rank, dtype=np.int64),
        }
        for k, (W, b) in enumerate(self.net.unflatten(self.theta)):
            a[f"weight_{k}"] = np.ascontiguousarray(W)
            a[f"bias_{k}"] = np.ascontiguousarray(b)
        # optional training record
        if self.best_epoch is not None:
            a["best_epoch"] = np.array(self.best_epoch, dtype=np.int64)
            a["n_epochs"] = np.array(self.n_epochs, dtype=np.int64)
            a["stop_reason"] = np.array(self.stop_reason or "", dtype=np.str_)
            a["trainer"] = np.array(self.trainer or "", dtype=np.str_)
            if self.train_time_s is not None:
                a["train_time_s"] = np.array(self.train_time_s, dtype=np.float64)
            for key, val in self.history.items():
                a[f"history_{key}"] = np.asarray(val)
        if self.split_indices is not None:
            for key, val in self.split_indices.items():
                a[f"split_{key}"] = np.asarray(val, dtype=np.int64)
        return a

    def save(self, path, overwrite: bool = False) -> None:
        """Write the surrogate to a ``.npz`` file (``numpy.savez``, arrays only, no pickle).

        Parameters
        ----------
        path : str or os.PathLike
            File name, used exactly as given (no suffix is appended; ``.npz`` is conventional).
        overwrite : bool
            Replace an existing file. Default False: an existing ``path`` raises
            :class:`FileExistsError`. The file is written to a temporary name and renamed, so an
            interrupted save never leaves a partial file at ``path``.

        Notes
        -----
        Keys (format version 1): ``format`` (str ``"cranelib-surrogate"``), ``format_version``
        (int), ``n_in``, ``p``, ``hidden`` (int array), ``activation`` (0 sigmoid, 1 tanh),
        ``input_names`` (str array), ``weight_k`` ``(n_{k+1}, n_k)`` and ``bias_k`` for each
        layer ``k`` (``z_{k+1} = f(z_k @ weight_k.T + bias_k)``), ``x_min``/``x_max`` and
        ``eta_min``/``eta_max`` (Eq. 19 ranges), ``t``, ``kl_weights``, ``kl_mean``,
        ``kl_eigenvalues`` (all), ``kl_eigenfunctions`` ``(nt, p)``, ``kl_rank``; optionally the
        training record ``best_epoch``, ``n_epochs``, ``stop_reason``, ``trainer``,
        ``train_time_s``, ``history_*`` and the split ``split_train``/``split_val``/``split_test``.
        """
        path = os.fspath(path)
        if not overwrite and os.path.exists(path):
            raise FileExistsError(f"{path!r} already exists; pass overwrite=True to replace it")
        arrays = self._arrays()
        d = os.path.dirname(os.path.abspath(path))
        fd, tmp = tempfile.mkstemp(prefix=".surrogate-", suffix=".npz.tmp", dir=d)
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **arrays)
            if overwrite:
                os.replace(tmp, path)
            else:
                try:
                    os.link(tmp, path)  # atomic "create only if absent"
                except FileExistsError:
                    raise FileExistsError(f"{path!r} already exists; pass overwrite=True to replace it") from None
                except OSError:  # file systems without hard links
                    if os.path.exists(path):
                        raise FileExistsError(f"{path!r} already exists; pass overwrite=True to replace it") from None
                    os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)

    @classmethod
    def load(cls, path) -> "Surrogate":
        """Read a surrogate written by :meth:`save`.

        Parameters
        ----------
        path : str or os.PathLike

        Returns
        -------
        Surrogate
            Predicts bit-identically to the saved surrogate. :attr:`kl` is a :class:`TruncatedKL`.

        Raises
        ------
        FileNotFoundError
            If ``path`` does not exist.
        ValueError
            ``"not a cranelib surrogate file: ..."`` for anything else that is wrong: not an npz
            archive, truncated or corrupted, pickled content, wrong format id or version, missing
            keys, inconsistent shapes, non-finite values.
        """
        path = os.fspath(path)
        if not os.path.exists(path):
            raise FileNotFoundError(f"surrogate file {path!r} does not exist")
        try:
            f = np.load(path, allow_pickle=False)
            if not isinstance(f, np.lib.npyio.NpzFile):
                raise _fmt_err(path, f"not an npz archive (a single {type(f).__name__})")
            with f:
                data = {k: f[k] for k in f.files}
        except ValueError as exc:
            if str(exc).startswith("not a cranelib surrogate file"):
                raise
            raise _fmt_err(path, f"cannot be read as an npz archive of plain arrays ({exc})") from None
        except (OSError, EOFError, zipfile.BadZipFile, zlib.error, KeyError, RuntimeError,
                NotImplementedError) as exc:
            raise _fmt_err(path, f"truncated or corrupted archive ({type(exc).__name__}: {exc})") from None
        return cls._from_arrays(path, data)

    @classmethod
    def _from_arrays(cls, path, d: dict) -> "Surrogate":
        def need(key):
            if key not in d:
                raise _fmt_err(path, f"missing key {key!r}")
            return d[key]

        def scalar_int(key):
            v = need(key)
            if v.shape != () or v.dtype.kind not in "iu":
                raise _fmt_err(path, f"{key!r} must be an integer scalar, got dtype {v.dtype} shape {v.shape}")
            return int(v)

        def text(key):
            v = need(key)
            if v.shape != () or v.dtype.kind != "U":
                raise _fmt_err(path, f"{key!r} must be a string scalar, got dtype {v.dtype} shape {v.shape}")
            return str(v)

        def floats(key, shape):
            v = need(key)
            if v.dtype != np.float64:
                raise _fmt_err(path, f"{key!r} must be float64, got {v.dtype}")
            if v.shape != shape:
                raise _fmt_err(path, f"{key!r} has shape {v.shape}, expected {shape}")
            if not np.all(np.isfinite(v)):
                raise _fmt_err(path, f"{key!r} contains NaN or inf")
            return v

        fmt = text("format")
        if fmt != FORMAT_ID:
            raise _fmt_err(path, f"format id {fmt!r}, expected {FORMAT_ID!r}")
        ver = scalar_int("format_version")
        if ver != FORMAT_VERSION:
            raise _fmt_err(path, f"format_version {ver}, this cranelib reads version {FORMAT_VERSION}")
        n_in = scalar_int("n_in")
        p = scalar_int("p")
        hidden = need("hidden")
        if hidden.ndim != 1 or (hidden.size and hidden.dtype.kind not in "iu"):
            raise _fmt_err(path, f"'hidden' must be a 1-D integer array, got dtype {hidden.dtype} shape {hidden.shape}")
        code = scalar_int("activation")
        if code not in _ACT_NAMES:
            raise _fmt_err(path, f"activation code {code}, allowed {sorted(_ACT_NAMES)}")
        try:
            net = MLP(n_in=n_in, n_out=p, hidden=tuple(int(h) for h in hidden), activation=_ACT_NAMES[code])
        except ValueError as exc:
            raise _fmt_err(path, f"invalid architecture ({exc})") from None
        layers = []
        for k, (_, _, shape) in enumerate(net.layer_slices()):
            layers.append((floats(f"weight_{k}", shape), floats(f"bias_{k}", (shape[0],))))
        extra = [k for k in d if k.startswith(("weight_", "bias_"))
                 and k.split("_", 1)[1].isdigit() and int(k.split("_", 1)[1]) >= net.n_layers]
        if extra:
            raise _fmt_err(path, f"unexpected layer arrays {sorted(extra)} for hidden = {tuple(net.hidden)}")
        names = need("input_names")
        if names.shape != (n_in,) or names.dtype.kind != "U":
            raise _fmt_err(path, f"'input_names' must be {n_in} strings, got dtype {names.dtype} shape {names.shape}")
        try:
            x_scaler = MinMaxScaler(floats("x_min", (n_in,)), floats("x_max", (n_in,)))
            eta_scaler = MinMaxScaler(floats("eta_min", (p,)), floats("eta_max", (p,)))
        except ValueError as exc:
            if str(exc).startswith("not a cranelib"):
                raise
            raise _fmt_err(path, f"invalid normalization ranges ({exc})") from None
        t = need("t")
        if t.ndim != 1 or t.size < 2:
            raise _fmt_err(path, f"'t' must be 1-D with at least 2 points, got shape {t.shape}")
        nt = t.size
        t = floats("t", (nt,))
        if not np.all(np.diff(t) > 0):
            raise _fmt_err(path, "'t' is not strictly increasing")
        w = floats("kl_weights", (nt,))
        if not np.all(w > 0):
            raise _fmt_err(path, "'kl_weights' must be positive")
        mean = floats("kl_mean", (nt,))
        lam = need("kl_eigenvalues")
        if lam.ndim != 1 or lam.size < p:
            raise _fmt_err(path, f"'kl_eigenvalues' must be 1-D with at least p = {p} entries, got shape {lam.shape}")
        lam = floats("kl_eigenvalues", lam.shape)
        if not np.all(lam[:p] > 0):
            raise _fmt_err(path, f"the first p = {p} KL eigenvalues must be positive")
        phi = floats("kl_eigenfunctions", (nt, p))
        rank = scalar_int("kl_rank")
        if not p <= rank <= lam.size:
            raise _fmt_err(path, f"kl_rank = {rank} inconsistent with p = {p} and {lam.size} eigenvalues")
        tkl = TruncatedKL(t, w, mean, lam, phi, rank)
        theta = net.flatten(layers)

        record = {}
        if "best_epoch" in d:
            try:
                record["best_epoch"] = scalar_int("best_epoch")
                record["n_epochs"] = scalar_int("n_epochs")
                record["stop_reason"] = text("stop_reason") or None
                record["trainer"] = text("trainer") or None
                if "train_time_s" in d:
                    record["train_time_s"] = float(d["train_time_s"])
            except ValueError as exc:
                if str(exc).startswith("not a cranelib"):
                    raise
                raise _fmt_err(path, f"invalid training record ({exc})") from None
            record["history"] = {k[len("history_"):]: v for k, v in d.items() if k.startswith("history_")}
            if not 0 <= record["best_epoch"] <= record["n_epochs"]:
                raise _fmt_err(path, "best_epoch out of range 0..n_epochs")
            for k, v in record["history"].items():
                if v.shape != (record["n_epochs"] + 1,):
                    raise _fmt_err(path, f"'history_{k}' has shape {v.shape}, expected ({record['n_epochs'] + 1},)")
        split = None
        if "split_train" in d:
            split = {}
            for k in ("train", "val", "test"):
                v = need(f"split_{k}")
                if v.ndim != 1 or (v.size and v.dtype.kind not in "iu"):
                    raise _fmt_err(path, f"'split_{k}' must be a 1-D integer array")
                split[k] = v
        return cls(net, theta, x_scaler, eta_scaler, tkl, input_names=[str(s) for s in names],
                   split_indices=split, record=record)

    def __repr__(self):
        layers = "-".join(str(s) for s in self.net.layer_sizes)
        tr = f", best_epoch={self.best_epoch}" if self.best_epoch is not None else ""
        return f"Surrogate({layers} {self.net.activation}, p={self.p}, nt={self.nt}{tr})"
