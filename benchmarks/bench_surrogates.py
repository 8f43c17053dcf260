"""Surrogates side by side: every cranelib regressor and the peers a practitioner would pick, one run.

Same process, same data, same split: ``--samples`` configurations (``cl.sample_inputs``, ``--seed``)
simulated with ``cl.simulate_batch``; ``--heldout`` of them held out (``cranelib.studies.reproduce.heldout_split``,
as the reproduce pipeline does), the rest (950 by default) train every method. Compared:

* ours: ``Surrogate.fit(..., p=10, regressor=...)`` for ``lm-mlp-fast`` (the default: the paper's network,
  our faster LM, one run of at most 80 epochs), ``lm-mlp`` (the paper's network and training, MATLAB
  ``trainlm`` rules, 3 restarts, 1000 epochs), ``mlp-lbfgs``, ``gp``, ``pce``, ``rbf`` with the paper-profile
  settings of :func:`cranelib.studies.comparison.regressor_options`;
* peers, each with the set-up a competent user would choose (issue 21): scikit-learn ``PCA(10)`` +
  ``MLPRegressor`` ((10,)*4, tanh, L-BFGS, ``max_iter=2000``) on ``StandardScaler``-ed inputs, the PCA scores
  centred and divided by *one* scale (the first score's standard deviation, :class:`_OneScale`) so that the
  network's squared loss weights each score by its variance, as the curves' error does (per-score
  standardization, used before, weights the 10th score, 2e-4 of the variance, like the first: fluctuation R²
  0.979 before, 0.9979 with one scale in the record 20261216T193535Z); scikit-learn ``PCA(10)`` +
  ``GaussianProcessRegressor`` (one anisotropic RBF kernel for all scores, ``normalize_y=True``, 2 optimizer
  restarts) on standardized inputs: here the per-score scaling is the better of the two, fluctuation R²
  0.99731 against 0.99721 with the MLP's one scale (a run of 2026-12-16 with that set-up, not kept) (the GP's prediction of each score does not depend on
  the score's scale, only the shared kernel's fit does); scipy ``RBFInterpolator`` (thin-plate spline, its
  default) straight from standardized inputs to the curves (an interpolant: no scores to scale).

Reported per method: held-out R² (the paper's, ``cranelib.kl.metrics.r2_score``) and fluctuation R²
(``r2_fluctuation``), max |error| (mm), fit wall time (curves to predictor, including the KL / PCA fit),
the regressor's own training time (``train_s``, of the fastest fit: without the KL / PCA and scalers),
prediction time for 1000 fresh configurations (best of 5), and each method's time ratio to the scikit-learn
MLP peer. With ``--repeats k`` every method is fitted k times (same seed, same model) and its fastest fit is
reported (all are recorded): this machine's timings vary by a third from run to run. Fits longer than
:data:`LONG_FIT_S` run once. Each method runs at its best on this machine: BLAS limited to one thread
(threadpoolctl) for all but the torch networks (:data:`OWN_THREADS`), which use their own threads as by
default (each row records ``blas_threads``).
Results go to ``benchmarks/results/bench_surrogates_<UTC time>.json`` with the machine and its load.

Run: ``python benchmarks/bench_surrogates.py [--samples 1000] [--heldout 50] [--sizes 100 400 950]
[--only gp pce ...] [--quick]``; ``--sizes`` repeats the comparison on the first n training curves.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import os
import time
import warnings

import numpy as np

import cranelib as cl
from cranelib.studies import comparison
from cranelib.kl import metrics
from _machine import machine  # noqa: E402  (benchmarks/_machine.py)
from cranelib._common.io import write_json_atomic
from cranelib.studies.reproduce import best_time, heldout_split
from cranelib.surrogate.surrogate import Surrogate


#: Methods that manage their own threads (torch); the others run with BLAS limited to one thread.
OWN_THREADS = ("cranelib lm-mlp-fast", "cranelib lm-mlp")
#: Fits longer than this (s) are not repeated by ``--repeats``.
LONG_FIT_S = 30.0


class _Peer:
    """A fitted peer: ``predict(X) -> curves``; ``train_time_s``: its regressor's fit alone (no PCA)."""

    def __init__(self, predict, train_time_s):
        self.predict = predict
        self.train_time_s = train_time_s


class _OneScale:
    """Centre the PCA scores and divide all of them by one number, the standard deviation of the first score:
    the scores keep their relative sizes, so a loss summed over them weights each by its variance (as the
    curves' own squared error does), instead of weighting the 10th score (2e-4 of the variance) like the first."""

    def fit(self, S):
        self.mean, self.scale = S.mean(axis=0), S[:, 0].std()
        return self

    def transform(self, S):
        return (S - self.mean) / self.scale

    def inverse_transform(self, S):
        return S * self.scale + self.mean


def peer_sklearn_mlp(X, C, seed):
    from sklearn.decomposition import PCA
    from sklearn.neural_network import MLPRegressor
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    pca = PCA(n_components=10).fit(C)
    net = make_pipeline(StandardScaler(), MLPRegressor(hidden_layer_sizes=(10,) * 4, activation="tanh", solver="lbfgs",
                                                       max_iter=2000, random_state=seed))
    ys = _OneScale().fit(pca.transform(C))
    t0 = time.perf_counter()
    net.fit(X, ys.transform(pca.transform(C)))
    return _Peer(lambda Xn: pca.inverse_transform(ys.inverse_transform(net.predict(Xn))), time.perf_counter() - t0)


def peer_sklearn_gp(X, C, seed):
    from sklearn.decomposition import PCA
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
    from sklearn.preprocessing import StandardScaler

    pca = PCA(n_components=10).fit(C)
    xs = StandardScaler().fit(X)
    kern = ConstantKernel() * RBF(np.ones(X.shape[1]), (1e-2, 1e3)) + WhiteKernel(1e-5, (1e-10, 1e-1))
    gp = GaussianProcessRegressor(kern, normalize_y=True, n_restarts_optimizer=2, random_state=seed)
    t0 = time.perf_counter()
    gp.fit(xs.transform(X), pca.transform(C))
    return _Peer(lambda Xn: pca.inverse_transform(gp.predict(xs.transform(Xn))), time.perf_counter() - t0)


def peer_scipy_rbf(X, C, seed):
    from scipy.interpolate import RBFInterpolator

    m, s = X.mean(axis=0), X.std(axis=0)
    t0 = time.perf_counter()
    rbf = RBFInterpolator((X - m) / s, C, kernel="thin_plate_spline")
    return _Peer(lambda Xn: rbf((Xn - m) / s), time.perf_counter() - t0)


PEERS = {"sklearn PCA+MLPRegressor (tanh, lbfgs)": peer_sklearn_mlp,
         "sklearn PCA+GaussianProcessRegressor": peer_sklearn_gp, "scipy RBFInterpolator on curves": peer_scipy_rbf}


def run_one(label, fit, Xtr, Ctr, Xh, Ch, X1000, repeats=1):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        times, train = [], []
        for _ in range(repeats):  # the same seed each time: the same model, the best time kept
            t0 = time.perf_counter()
            model = fit(Xtr, Ctr)
            times.append(time.perf_counter() - t0)
            train.append(float(model.train_time_s))
            if times[0] > LONG_FIT_S:  # long fits once: their run-to-run noise is small against their time
                break
        best = int(np.argmin(times))
        fit_s = times[best]
        pred = model.predict(Xh)
        model.predict(X1000)
        pred_s = best_time(lambda: model.predict(X1000))
    row = {"method": label, "r2": metrics.r2_score(Ch, pred), "r2_fluctuation": metrics.r2_fluctuation(Ch, pred),
           "max_error_mm": 1e3 * metrics.max_abs_error(Ch, pred), "fit_s": fit_s, "fit_s_all": times,
           "train_s": train[best], "train_s_all": train,
           "predict_1000_s": pred_s}
    print(f"{label:42s} R² {row['r2']:.7f}  R²_fl {row['r2_fluctuation']:.6f}  max {row['max_error_mm']:.4f} mm  "
          f"fit {fit_s:8.2f} s (training {row['train_s']:7.2f} s)  predict(1000) {pred_s * 1e3:8.2f} ms", flush=True)
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--heldout", type=int, default=50)
    ap.add_argument("--seed", type=int, default=2023)
    ap.add_argument("--sizes", type=int, nargs="+", default=None,
                    help="training sizes (the first n rows of the training pool; default: all of it)")
    ap.add_argument("--only", nargs="+", default=None, help="subset of method labels / regressor ids")
    ap.add_argument("--quick", action="store_true", help="quick-profile regressor settings")
    ap.add_argument("--repeats", type=int, default=1, help="fits per method (same seed), the fastest reported")
    ap.add_argument("--no-json", action="store_true")
    a = ap.parse_args()
    from threadpoolctl import threadpool_limits

    info = machine()
    X = cl.sample_inputs(a.samples, seed=a.seed)
    R = cl.simulate_batch(X)
    tr, held = heldout_split(a.samples, a.heldout, a.seed)
    Xtr, Ctr, Xh, Ch = X[tr], R.displacement[tr], X[held], R.displacement[held]
    X1000 = cl.sample_inputs(1000, seed=a.seed + 2)
    profile = "quick" if a.quick else "paper"
    methods = {f"cranelib {n}": (lambda n: lambda Xa, Ca: Surrogate.fit(
        Xa, Ca, R.t, p=10, seed=a.seed, input_names=cl.INPUT_NAMES, **comparison.regressor_options(n, profile)))(n)
        for n in comparison.REGRESSOR_IDS}
    methods.update({k: (lambda f: lambda Xa, Ca: f(Xa, Ca, a.seed))(f) for k, f in PEERS.items()})
    if a.only:
        methods = {k: v for k, v in methods.items() if any(o in k for o in a.only)}
    rows = []
    for n in a.sizes or [len(tr)]:
        print(f"--- {n} training curves, {a.heldout} held out", flush=True)
        block = []
        for label, fit in methods.items():
            # BLAS on one thread for every method but the torch networks, which run as by default (their
            # own threads): each at its best here (scikit-learn's MLP trained in 2.3 s with one BLAS
            # thread, 5.3 s with two; the fast LM in 2.1 s by default, 2.8 s inside a one-thread limit)
            own = label in OWN_THREADS
            with contextlib.nullcontext() if own else threadpool_limits(limits=1):
                row = run_one(label, fit, Xtr[:n], Ctr[:n], Xh, Ch, X1000, a.repeats)
            block.append(dict(row, n_train=n, blas_threads="default" if own else 1))
        ref = next((r for r in block if r["method"].startswith("sklearn PCA+MLP")), None)
        for r in block:
            if ref is not None:
                r["fit_ratio_to_sklearn_mlp"] = r["fit_s"] / ref["fit_s"]
                r["predict_ratio_to_sklearn_mlp"] = r["predict_1000_s"] / ref["predict_1000_s"]
                r["train_ratio_to_sklearn_mlp"] = r["train_s"] / ref["train_s"]
                print(f"{r['method']:42s} fit time / sklearn MLP {r['fit_ratio_to_sklearn_mlp']:7.2f}   "
                      f"training time / sklearn MLP {r['train_ratio_to_sklearn_mlp']:7.2f}   "
                      f"predict time / sklearn MLP {r['predict_ratio_to_sklearn_mlp']:7.2f}")
        best = max(block, key=lambda r: r["r2_fluctuation"])
        print(f"best fluctuation R² at {n}: {best['method']} ({best['r2_fluctuation']:.6f})")
        rows += block
    info["load_average_end"] = list(os.getloadavg())
    now = datetime.datetime.now(datetime.timezone.utc)
    res = {"benchmark": "bench_surrogates", "date": now.isoformat(timespec="seconds"), "machine": info,
           "peers": {"sklearn PCA+MLPRegressor (tanh, lbfgs)": "PCA(10) scores centred, one scale (std of score 1); inputs StandardScaler; (10,)*4 tanh lbfgs max_iter 2000",
                     "sklearn PCA+GaussianProcessRegressor": "PCA(10) scores, normalize_y=True (per score; one scale measured 1e-4 worse in fluctuation R²); inputs standardized; C*RBF(aniso)+White, 2 restarts",
                     "scipy RBFInterpolator on curves": "thin-plate spline on standardized inputs, curves directly"},
           "settings": {"samples": a.samples, "heldout": a.heldout, "seed": a.seed, "p": 10, "profile": profile,
                        "sizes": a.sizes or [len(tr)], "repeats": a.repeats},
           "runs": rows}
    if not a.no_json:
        folder = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
        os.makedirs(folder, exist_ok=True)
        print("wrote", write_json_atomic(os.path.join(folder, f"bench_surrogates_{now:%Y%m%dT%H%M%SZ}.json"), res))


if __name__ == "__main__":
    main()
