"""Speed of uncertainty quantification: the surrogate against the direct solver, in the same process.

1. Monte Carlo of u_max and DAF: ``--surrogate-runs`` (default 10⁶) surrogate evaluations and
   ``--direct-runs`` (default 10⁵) direct simulations of the first of the same inputs, both chunked
   (``cranelib.studies.uq.evaluate``). When fewer direct runs than surrogate runs are made, the direct time is also
   scaled linearly to the surrogate's count, and the output says so.
2. A Sobol' study of u_max (SALib Saltelli design, ``--sobol-base`` base rows, 7 x that many runs), with
   time-resolved and KL-generalized indices, total wall time both ways (design, runs and analysis).

The surrogate is the paper's: ``Surrogate.fit(X[:950], curves[:950], t, p=10, regressor="lm-mlp", regressor_options={"restarts": 3})`` on
``sample_inputs(1000, seed=2023)`` (or ``--surrogate FILE``, a saved one). Results go to
``benchmarks/results/bench_uq_<UTC time>.json`` with the machine, its load and the date.

Run: ``python benchmarks/bench_uq.py [--surrogate-runs 1000000] [--direct-runs 100000] [--sobol-base 4096]``
"""

from __future__ import annotations

import argparse
import datetime
import os
import resource
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import cranelib as cl  # noqa: E402
from cranelib.studies import uq  # noqa: E402
from _machine import machine  # noqa: E402  (benchmarks/_machine.py)
from cranelib._common.io import write_json_atomic  # noqa: E402
from cranelib.studies.uq import study  # noqa: E402


def paper_surrogate(path: str | None):
    if path:
        return cl.Surrogate.load(path), None
    X = cl.sample_inputs(1000, seed=2023)
    R = cl.simulate_batch(X)
    t0 = time.perf_counter()
    sur = cl.Surrogate.fit(X[:950], R.displacement[:950], R.t, p=10, regressor="lm-mlp", regressor_options={"restarts": 3},
                          input_names=cl.INPUT_NAMES)
    return sur, time.perf_counter() - t0


def monte_carlo(sur, n_sur: int, n_dir: int, chunk: int) -> dict:
    direct = uq.direct_model()
    mc = study.compare_monte_carlo(direct, study.quiet(sur.predict), sur.t, n_dir, n_sur, 11,
                                   setup=uq.UQSetup(chunk=chunk))
    td, ts = mc.seconds["direct"], mc.seconds["surrogate"]
    scaled = td * n_sur / n_dir
    out = {"surrogate_runs": n_sur, "direct_runs": n_dir, "surrogate_s": ts, "direct_s": td,
           "direct_s_scaled_to_surrogate_runs": scaled, "direct_scaled": n_dir < n_sur,
           "ratio_direct_over_surrogate_per_run": (td / n_dir) / (ts / n_sur), "ks_u_max": mc.ks["u_max"][0],
           "ks_daf": mc.ks["daf"][0]}
    note = f" (direct {n_dir:,} runs, scaled linearly to {n_sur:,})" if n_dir < n_sur else ""
    print(f"Monte Carlo: surrogate {n_sur:,} runs {ts:.2f} s; direct {n_dir:,} runs {td:.2f} s -> {scaled:.1f} s for "
          f"{n_sur:,}{note}; per run the surrogate is {out['ratio_direct_over_surrogate_per_run']:.1f}x faster; "
          f"KS(u_max) = {out['ks_u_max']:.4f}")
    return out


def sobol(sur, n_base: int, chunk: int) -> dict:
    kw = dict(n_times=40, kl=sur.kl, p=sur.p, setup=uq.UQSetup(chunk=chunk))
    res = {}
    for name, model in (("direct", uq.direct_model()), ("surrogate", study.quiet(sur.predict))):
        t0 = time.perf_counter()
        s = uq.sobol_study(model, sur.t, n_base, 11, **kw)
        res[name] = {"total_s": time.perf_counter() - t0, "runs_s": s.seconds, "n_runs": s.n_runs,
                     "S1_u_max": s.u_max.S1.tolist(), "ST_u_max": s.u_max.ST.tolist()}
    d, s = res["direct"]["total_s"], res["surrogate"]["total_s"]
    res["ratio_direct_over_surrogate_total"] = d / s
    print(f"Sobol' study ({res['direct']['n_runs']:,} runs each, incl. design and SALib analysis): direct {d:.2f} s "
          f"(runs {res['direct']['runs_s']:.2f} s), surrogate {s:.2f} s (runs {res['surrogate']['runs_s']:.2f} s), "
          f"ratio {d / s:.1f}")
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--surrogate-runs", type=int, default=1_000_000)
    ap.add_argument("--direct-runs", type=int, default=100_000)
    ap.add_argument("--sobol-base", type=int, default=4096)
    ap.add_argument("--chunk", type=int, default=uq.DEFAULT_CHUNK)
    ap.add_argument("--surrogate", default=None, help="a saved surrogate (.npz) instead of training the paper's")
    ap.add_argument("--no-json", action="store_true")
    a = ap.parse_args()
    info = machine()
    cl.simulate_batch(cl.sample_inputs(10, seed=1))  # load the compiled kernels first
    sur, train_s = paper_surrogate(a.surrogate)
    res = {"benchmark": "bench_uq", "machine": info, "train_s": train_s,
           "monte_carlo": monte_carlo(sur, a.surrogate_runs, a.direct_runs, a.chunk),
           "sobol": sobol(sur, a.sobol_base, a.chunk)}
    info["load_average_end"] = list(os.getloadavg())
    res["peak_rss_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux reports KiB
    print(f"peak resident memory of the process: {res['peak_rss_bytes'] / 2**30:.2f} GiB")
    now = datetime.datetime.now(datetime.timezone.utc)
    res["date"] = now.isoformat(timespec="seconds")
    if not a.no_json:
        folder = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
        os.makedirs(folder, exist_ok=True)
        print("wrote", write_json_atomic(os.path.join(folder, f"bench_uq_{now:%Y%m%dT%H%M%SZ}.json"), res))


if __name__ == "__main__":
    main()
