"""Reliability at the tail limits: active learning against direct importance sampling and UQpy's AK-MCS.

For each limit (default 0.30, 0.35, 0.41 m: probabilities of about 1e-3, 5e-5, 1e-6 for the paper's crane),
in one process on the same solver:

1. a reference: direct FORM + importance sampling (OpenTURNS) to a 3 % half-width;
2. direct importance sampling to a 10 % half-width (the runs and seconds a direct answer of that quality costs);
3. ours, ``method="active"`` (AK-IS with a GP of log u_max, cranelib.studies.reliability), 10 % half-width;
4. the peer: UQpy's ``AdaptiveKriging`` (AK-MCS) with the U learning function and a scikit-learn GP (Matérn 5/2,
   normalized output), started from 25 Latin-hypercube points as ours, given the same number of direct runs as
   ours used (its own U >= 2 stop is switched off: with its first GPs it fired after one added point), its
   learning population drawn from the input distribution, and
   its probability counted on a fresh crude Monte Carlo population through its final GP. UQpy is installed
   with ``pip install --no-deps -r environment/requirements-bench-nodeps.txt`` (its pinned numpy, torch and
   scikit-learn would replace the project's); without it the peer is skipped and the record says so.

Each row records the estimate, its interval, the direct runs, the seconds and the error against the
reference. Results go to ``benchmarks/results/bench_reliability_<UTC time>.json``.

Run: ``python benchmarks/bench_reliability.py [--limits 0.30 0.35 0.41] [--uqpy-population 20000]``
"""

from __future__ import annotations

import argparse
import datetime
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, HERE)

import cranelib as cl  # noqa: E402
from _machine import machine  # noqa: E402  (benchmarks/_machine.py)
from cranelib._common.io import write_json_atomic  # noqa: E402
from cranelib.studies.reliability import reliability  # noqa: E402


def row(r, ref):
    d = {"prob": float(r.prob), "lo": float(r.lo), "hi": float(r.hi), "n_direct": int(r.n_direct), "seconds": float(r.seconds)}
    if ref is not None:
        d["error_vs_reference"] = r.prob / ref - 1
    return d


class _SkGP:
    """scikit-learn's GP with the call forms UQpy's AdaptiveKriging uses (``fit(X, y, optimizations_number=...)``,
    ``predict(X, return_std)``)."""

    def __init__(self, gp):
        self.gp = gp

    def fit(self, X, y, **_):
        self.gp.fit(np.asarray(X), np.ravel(y))

    def predict(self, X, return_std=False):
        return self.gp.predict(np.asarray(X), return_std=return_std)


def uqpy_akmcs(limit, budget, population, seed, n_estimate=1_000_000):
    """UQpy's AK-MCS (U function) with ``budget`` direct runs; P from its GP on a fresh crude MC population."""
    try:
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel
        from UQpy.distributions import Normal
        from UQpy.run_model.model_execution.PythonModel import PythonModel
        from UQpy.run_model.RunModel import RunModel
        from UQpy.sampling import AdaptiveKriging
        from UQpy.sampling.adaptive_kriging_functions import UFunction
    except ImportError as e:
        return {"skipped": f"UQpy not importable ({e})"}
    mu = cl.CraneParams().inputs()
    dists = [Normal(loc=float(m), scale=float(0.1 * m)) for m in mu]
    t0 = time.perf_counter()
    model = RunModel(model=PythonModel(model_script="_uqpy_crane.py", model_object_name="g", limit=float(limit)))
    gp = _SkGP(GaussianProcessRegressor(ConstantKernel() * Matern(mu * 0.1, nu=2.5) + WhiteKernel(1e-8),
                                        normalize_y=True, n_restarts_optimizer=1, random_state=seed))
    rng = np.random.default_rng(seed)
    from scipy.stats import norm, qmc

    start = mu * (1 + 0.1 * norm.ppf(qmc.LatinHypercube(5, seed=rng).random(25)))  # as ours: 25 LHS points
    # U's own stop (min U >= 2 on the learning population) would end after a few runs here with an overconfident GP:
    # the peer is given the same budget of direct runs as ours instead
    ak = AdaptiveKriging(distributions=dists, runmodel_object=model, surrogate=gp,
                         learning_function=UFunction(u_stop=10**9),
                         samples=start, learning_nsamples=int(population), random_state=seed)
    ak.run(nsamples=int(budget))
    X = mu * (1 + 0.1 * rng.standard_normal((n_estimate, 5)))
    g = np.concatenate([ak.surrogate.predict(X[a:a + 100_000]) for a in range(0, n_estimate, 100_000)])
    k = int(np.count_nonzero(g < 0))
    p = k / n_estimate
    from cranelib.studies.uq.distribution import clopper_pearson

    lo, hi = clopper_pearson(k, n_estimate, 0.95)
    return {"prob": float(p), "lo": float(np.squeeze(lo)), "hi": float(np.squeeze(hi)), "n_direct": int(ak.samples.shape[0]),
            "seconds": time.perf_counter() - t0,
            "learning_population": int(population), "estimate_population": n_estimate}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limits", type=float, nargs="+", default=[0.30, 0.35, 0.41])
    ap.add_argument("--uqpy-population", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    os.chdir(HERE)  # UQpy's PythonModel imports its script from the working directory
    rows = []
    for lim in a.limits:
        ref = reliability(lim, method="is", seed=a.seed + 100, rel_halfwidth=0.03, max_direct=200_000)
        is10 = reliability(lim, method="is", seed=a.seed + 200, rel_halfwidth=0.10, max_direct=200_000)
        act = reliability(lim, method="active", seed=a.seed, rel_halfwidth=0.10, max_direct=1000)
        peer = uqpy_akmcs(lim, act.n_direct, a.uqpy_population, a.seed)
        if "prob" in peer:
            peer["error_vs_reference"] = peer["prob"] / ref.prob - 1
        r = {"limit": lim, "reference": row(ref, None), "direct_is_10pc": row(is10, ref.prob),
             "active": {**row(act, ref.prob), "misclassified": act.misclassified, "check_agreement": act.check_agreement},
             "uqpy_akmcs": peer,
             "direct_runs_ratio_is_over_active": is10.n_direct / act.n_direct,
             "seconds_ratio_is_over_active": is10.seconds / act.seconds}
        rows.append(r)
        sys.stdout.flush()
        print(f"limit {lim} m: reference P = {ref.prob:.4g} [{ref.lo:.4g}, {ref.hi:.4g}] ({ref.n_direct} runs)")
        print(f"  direct IS to 10 %: {is10.prob:.4g} ({is10.prob / ref.prob - 1:+.1%}), {is10.n_direct} runs, {is10.seconds:.1f} s")
        print(f"  active (ours):     {act.prob:.4g} ({act.prob / ref.prob - 1:+.1%}) [{act.lo:.4g}, {act.hi:.4g}], "
              f"{act.n_direct} runs, {act.seconds:.1f} s -> {r['direct_runs_ratio_is_over_active']:.0f}x fewer runs "
              f"than direct IS")
        if "prob" in peer:
            print(f"  UQpy AK-MCS:       {peer['prob']:.4g} ({peer['error_vs_reference']:+.1%}) [{peer['lo']:.4g}, "
                  f"{peer['hi']:.4g}], {peer['n_direct']} runs, {peer['seconds']:.1f} s")
        else:
            print(f"  UQpy AK-MCS:       {peer['skipped']}")
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    out = os.path.join(HERE, "results", f"bench_reliability_{stamp}.json")
    write_json_atomic(out, {"benchmark": "reliability", "date": datetime.datetime.now(datetime.timezone.utc).isoformat(),
                            "machine": machine(), "seed": a.seed, "rows": rows})
    print(f"wrote {out}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
