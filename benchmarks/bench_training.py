"""Training of the KL + neural-network surrogate: cranelib's Levenberg–Marquardt vs three peers.

Same process, same data: ``--samples`` configurations sampled with ``--seed`` and simulated with
``cranelib.simulate_batch``; 50 of them (a seeded permutation) are held out entirely, the other
ones (950 by default) form the pool every method is trained on. Compared:

1. **ours** – ``Surrogate.fit(pool, p=10, regressor=LMMLPRegressor(restarts=R))``: MATLAB ``trainlm``
   behaviour (Levenberg–Marquardt with ``mu`` adaptation, layer-wise ``J^T J``), the pool split
   760 / 95 / 95 (train / validation / test) per restart, early stopping on validation, the
   restart with the lowest validation MSE kept.
2. **adam** – ``LMMLPRegressor(trainer="adam")`` on the same network, splits and initial
   weights (same seed, same restarts). By default its budget is matched to ours in wall time
   (each restart may run as long as one of ours took on average, epochs unlimited, no
   early-stopping cut-off; the best-validation weights are kept); ``--adam-epochs`` fixes an
   epoch budget instead.
3. **scipy-lm** – ``scipy.optimize.least_squares(method="lm")`` (MINPACK ``lmder``) on the same
   network and the same normalized data as the restart ours kept: its 760 training rows, its
   min–max scalers, its Nguyen–Widrow initial weights, the analytic Jacobian from
   ``cranelib.nn.training.jacobian`` (torch.func). MINPACK has no early stopping, so it sees the training
   rows only. ``max_nfev`` defaults to the number of epochs of ours' kept run (capped by
   ``--scipy-max-nfev``: each MINPACK iteration QR-factorizes the 7600 x 500 Jacobian, ~2 s).
   The result is wrapped into a ``Surrogate`` (same scalers, same KL) to predict.
4. **sklearn** – what a plain user would pick: ``PCA(n_components=10)`` on the curves,
   ``MinMaxScaler`` on the inputs and on the PCA scores, ``MLPRegressor(hidden_layer_sizes=(10,)*4,
   activation="logistic", solver="lbfgs")`` with otherwise default settings, prediction through
   ``pca.inverse_transform``. L-BFGS has no early stopping, so it is trained on the 855
   train + validation rows of ours' kept split. With the logistic activation L-BFGS stops after
   a few iterations at the flat "predict the mean scores" start of the deep sigmoid network
   (``tol = 0`` does not change that), so a second row repeats the pipeline with
   ``activation="tanh"``, the fix a user would try first.

Reported per method: R² (``cranelib.kl.metrics.r2_score``, all 50 x 1501 held-out points pooled),
training wall time (everything from curves to a predictor, i.e. including the KL / PCA fit),
prediction time for 1000 fresh configurations (best of 5), and the ratios of the R² gap
(``1 - R²``) and of the times to ours; plus the R² of the 10-term KL projection of the held-out
curves, the ceiling any p = 10 surrogate can reach.

All methods run with ``--threads`` (default 1) torch and BLAS threads, set once for the whole
process (the default suits a shared 2-core machine).

scikit-learn is a benchmark-only dependency: ``pip install -r environment/requirements-bench.txt``.

Run: ``python benchmarks/bench_training.py [--samples 1000] [--restarts 3] [--seed 2023] [--quick]``
"""

from __future__ import annotations

import argparse
import math
import time
import warnings

import numpy as np
import torch

import cranelib as cl
from cranelib.nn.training import jacobian as cl_jacobian
from cranelib.kl.expansion import KLExpansion
from cranelib.kl.metrics import r2_score
from cranelib.surrogate.regressors import LMMLPRegressor
from cranelib.surrogate.surrogate import Surrogate

try:
    from scipy.optimize import least_squares
    from sklearn.decomposition import PCA
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPRegressor
    from sklearn.preprocessing import MinMaxScaler as SkMinMaxScaler
    from threadpoolctl import threadpool_limits
except ImportError as exc:  # pragma: no cover - benchmark-only dependency
    raise SystemExit(
        f"{exc}\nbench_training.py needs scikit-learn: pip install -r environment/requirements-bench.txt"
    ) from None

P = 10
HIDDEN = (10, 10, 10, 10)


def init_rng_of_restart(seed, restarts: int, index: int) -> np.random.Generator:
    """The generator ``Surrogate.fit`` used to initialize the weights of restart ``index``
    (same SeedSequence spawning as in :meth:`cranelib.surrogate.Surrogate.fit`)."""
    _, ss_init = np.random.SeedSequence(seed).spawn(2)
    if restarts == 1:
        return np.random.default_rng(ss_init)
    streams = [tuple(c.spawn(2)) for c in ss_init.spawn(restarts)]
    return np.random.default_rng(streams[index][1])


def best_time(fn, X, repeat: int = 5) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(X)
        best = min(best, time.perf_counter() - t0)
    return best


def fit_scipy(ours: Surrogate, X_pool, C_pool, t, seed, restarts, max_nfev):
    """MINPACK LM on the kept restart's training rows, scalers and initial weights."""
    t0 = time.perf_counter()
    kl = KLExpansion.fit(C_pool, t)  # refit (timed), identical to ours' KL
    eta = kl.transform(C_pool, P)
    tr = ours.split_indices["train"]
    reg = ours.regressor
    Xn = reg.x_scaler.transform(X_pool[tr])
    En = reg.eta_scaler.transform(eta[tr])
    net = reg.net
    theta0 = net.init_params(init_rng_of_restart(seed, restarts, ours.restart_index))
    Xt = torch.from_numpy(np.ascontiguousarray(Xn))

    def fun(theta):
        return (net.forward_numpy(theta, Xn) - En).ravel()

    def jac(theta):
        return cl_jacobian(net, theta, Xt).numpy()

    res = least_squares(fun, theta0, jac=jac, method="lm", max_nfev=max_nfev)
    sur = Surrogate(LMMLPRegressor.from_parts(net, res.x, reg.x_scaler, reg.eta_scaler), kl, P, reg.domain)
    wall = time.perf_counter() - t0
    init_mse = float(np.mean(fun(theta0) ** 2))
    return sur, wall, res, init_mse


class SkPipeline:
    """PCA + MinMax-scaled MLPRegressor, predicting curves."""

    def __init__(self, max_iter, random_state, activation="logistic"):
        self.pca = PCA(n_components=P)
        self.xs = SkMinMaxScaler()
        self.ys = SkMinMaxScaler()
        self.mlp = MLPRegressor(hidden_layer_sizes=HIDDEN, activation=activation, solver="lbfgs",
                                max_iter=max_iter, random_state=random_state)

    def fit(self, X, C):
        scores = self.pca.fit_transform(C)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.mlp.fit(self.xs.fit_transform(X), self.ys.fit_transform(scores))
        return self

    def predict(self, X):
        return self.pca.inverse_transform(self.ys.inverse_transform(self.mlp.predict(self.xs.transform(X))))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=1000, help="configurations simulated (default 1000)")
    ap.add_argument("--holdout", type=int, default=50, help="configurations held out entirely (default 50)")
    ap.add_argument("--restarts", type=int, default=3, help="restarts of ours and of Adam (default 3)")
    ap.add_argument("--seed", type=int, default=2023)
    ap.add_argument("--quick", action="store_true", help="smoke run: 200 samples, few epochs / iterations")
    ap.add_argument("--threads", type=int, default=1, help="torch and BLAS threads (default 1)")
    ap.add_argument("--adam-epochs", type=int, default=None,
                    help="fixed Adam epoch budget per restart (default: time-matched to ours)")
    ap.add_argument("--adam-lr", type=float, default=1e-2)
    ap.add_argument("--scipy-nfev", type=int, default=None,
                    help="max_nfev of least_squares (default: epochs of ours' kept run, capped)")
    ap.add_argument("--scipy-max-nfev", type=int, default=150, help="cap of the default max_nfev (default 150)")
    ap.add_argument("--sk-iter", type=int, default=5000, help="MLPRegressor max_iter (default 5000)")
    args = ap.parse_args(argv)
    lm_opts = {}
    if args.quick:
        args.samples = 200
        lm_opts["epochs"] = 20
        args.adam_epochs = args.adam_epochs or 200
        args.scipy_max_nfev = min(args.scipy_max_nfev, 10)
        args.sk_iter = min(args.sk_iter, 100)

    torch.set_num_threads(args.threads)
    limits = threadpool_limits(args.threads)  # noqa: F841 - keep the limit for the whole run

    # ------------------------------------------------------------------ data
    t0 = time.perf_counter()
    X = cl.sample_inputs(args.samples, seed=args.seed)
    R = cl.simulate_batch(X)
    C, t = R.displacement, R.t
    perm = np.random.default_rng(args.seed).permutation(args.samples)
    hold, pool = np.sort(perm[: args.holdout]), np.sort(perm[args.holdout:])
    X_pool, C_pool, X_hold, C_hold = X[pool], C[pool], X[hold], C[hold]
    X_fresh = cl.sample_inputs(1000, seed=args.seed + 1)
    print(f"data: {args.samples} configurations x {t.size} time steps simulated in "
          f"{time.perf_counter() - t0:.1f} s; held out {hold.size}, pool {pool.size}; "
          f"threads = {args.threads}{'; QUICK smoke run' if args.quick else ''}")

    rows = []  # (name, trained on, r2, train_s, predict_s, note)

    # ------------------------------------------------------------------ 1. ours (LM)
    t0 = time.perf_counter()
    ours = Surrogate.fit(X_pool, C_pool, t, p=P, seed=args.seed, regressor=LMMLPRegressor(
        trainer="lm", restarts=args.restarts, num_threads=args.threads, **lm_opts))
    ours_s = time.perf_counter() - t0
    n_tr = ours.split_indices["train"].size
    n_va = ours.split_indices["val"].size
    rows.append(("ours (LM, trainlm)", f"{n_tr} (+{n_va} val)", r2_score(C_hold, ours.predict(X_hold)), ours_s,
                 best_time(ours.predict, X_fresh),
                 f"{args.restarts} restarts, kept #{ours.restart_index}: {ours.n_epochs} epochs, "
                 f"best {ours.best_epoch}, stop {ours.stop_reason}"))

    # ------------------------------------------------------------------ 2. Adam
    if args.adam_epochs is None:
        adam_opts = dict(epochs=10**7, max_fail=10**7, max_time=1.05 * ours_s / args.restarts)
        budget = f"time-matched ({adam_opts['max_time']:.1f} s/restart)"
    else:
        adam_opts = dict(epochs=args.adam_epochs, max_fail=max(args.adam_epochs, 1))
        budget = f"{args.adam_epochs} epochs/restart"
    t0 = time.perf_counter()
    adam = Surrogate.fit(X_pool, C_pool, t, p=P, seed=args.seed, regressor=LMMLPRegressor(
        trainer="adam", restarts=args.restarts, lr=args.adam_lr, num_threads=args.threads, **adam_opts))
    adam_s = time.perf_counter() - t0
    rows.append(("adam (same net)", f"{n_tr} (+{n_va} val)", r2_score(C_hold, adam.predict(X_hold)), adam_s,
                 best_time(adam.predict, X_fresh),
                 f"{budget}, lr {args.adam_lr:g}; kept #{adam.restart_index}: {adam.n_epochs} epochs, "
                 f"best {adam.best_epoch}"))

    # ------------------------------------------------------------------ 3. scipy least_squares(lm)
    nfev = args.scipy_nfev or max(1, min(int(ours.n_epochs), args.scipy_max_nfev))
    sp, sp_s, sp_res, sp_init = fit_scipy(ours, X_pool, C_pool, t, args.seed, args.restarts, nfev)
    ours_init = float(ours.history["train_mse"][0])

    def ours_mse_at(k):
        return float(ours.history["train_mse"][min(int(k), ours.n_epochs)])

    same_init = abs(sp_init - ours_init) <= 1e-12 * max(1.0, ours_init)
    rows.append(("scipy least_squares(lm)", f"{n_tr}", r2_score(C_hold, sp.predict(X_hold)), sp_s,
                 best_time(sp.predict, X_fresh),
                 f"max_nfev {nfev}: nfev {sp_res.nfev}, njev {sp_res.njev}, status {sp_res.status}; "
                 f"train MSE {2 * sp_res.cost / sp_res.fun.size:.3e} (ours: {ours.best_mse('normalized')['train']:.3e} "
                 f"at its best epoch, {ours_mse_at(sp_res.njev):.3e} after {min(sp_res.njev, ours.n_epochs)} epochs)"))

    # ------------------------------------------------------------------ 4. scikit-learn
    tv = np.concatenate([ours.split_indices["train"], ours.split_indices["val"]])
    t0 = time.perf_counter()
    sk = SkPipeline(args.sk_iter, args.seed).fit(X_pool[tv], C_pool[tv])
    sk_s = time.perf_counter() - t0
    rows.append(("sklearn PCA+MLPRegressor", f"{tv.size}", r2_score(C_hold, sk.predict(X_hold)), sk_s,
                 best_time(sk.predict, X_fresh),
                 f"lbfgs max_iter {args.sk_iter}, default tol 1e-4: n_iter {sk.mlp.n_iter_}"))
    # with the logistic activation L-BFGS stops within a few iterations at the "predict the mean
    # scores" point of the deep sigmoid net (gradients vanish from the Glorot start; tol = 0 does not
    # help: it then stops on the relative-reduction test); the fix a user finds first is tanh
    t0 = time.perf_counter()
    skt = SkPipeline(args.sk_iter, args.seed, activation="tanh").fit(X_pool[tv], C_pool[tv])
    skt_s = time.perf_counter() - t0
    rows.append(("sklearn, tanh", f"{tv.size}", r2_score(C_hold, skt.predict(X_hold)), skt_s,
                 best_time(skt.predict, X_fresh),
                 f"same, activation tanh: n_iter {skt.mlp.n_iter_}"))

    # ------------------------------------------------------------------ report
    ceiling = r2_score(C_hold, ours.kl.project(C_hold, P))
    pca_ceiling = r2_score(C_hold, sk.pca.inverse_transform(sk.pca.transform(C_hold)))
    print(f"\nheld-out: {hold.size} configurations x {t.size} points; R² of the {P}-term KL projection "
          f"(ceiling) = {ceiling:.6f} (1-R² = {1 - ceiling:.2e}); PCA({P}) projection: {pca_ceiling:.6f}")
    print(f"scipy started from ours' initial weights: {'yes' if same_init else 'NO'} "
          f"(initial train MSE {sp_init:.6e} vs ours {ours_init:.6e})\n")
    r2_0, tr_0, pr_0 = rows[0][2], rows[0][3], rows[0][4]
    hdr = (f"{'method':<26}{'train rows':>14}{'R² held-out':>13}{'1-R²':>10}{'gap/ours':>10}"
           f"{'train s':>9}{'t/ours':>8}{'pred ms':>9}{'p/ours':>8}")
    print(hdr)
    print("-" * len(hdr))
    for name, rows_s, r2, tr_s, pr_s, _ in rows:
        print(f"{name:<26}{rows_s:>14}{r2:>13.6f}{1 - r2:>10.2e}{(1 - r2) / (1 - r2_0):>10.2f}"
              f"{tr_s:>9.2f}{tr_s / tr_0:>8.3f}{1e3 * pr_s:>9.2f}{pr_s / pr_0:>8.2f}")
    print()
    for name, *_, note in rows:
        print(f"{name}: {note}")
    print("\ntrain s: wall time from pool curves to a predictor (KL/PCA fit included); "
          "pred ms: 1000 fresh configurations, best of 5.")


if __name__ == "__main__":
    main()
