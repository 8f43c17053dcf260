"""The ``gp`` regressor before and after issue 21, on the paper's data, in one process.

Data: ``cl.sample_inputs(1000, seed=2023)``, ``cl.simulate_batch``, the 50 held-out rows of
``cranelib.studies.reproduce.heldout_split`` (as benchmarks/bench_surrogates.py), ``Surrogate.fit(..., p=10,
regressor="gp")`` on the other 950 curves. Variants: ``start="default"`` (today's fit before issue 21: every KL
coordinate optimized by scikit-learn from its default start plus one random restart) and ``start="shared"``
(one kernel for all coordinates, fitted with our likelihood, 2 starts, then each coordinate refined from it),
each with the paper profile's hyper-parameters on 300 rows and (``--all-rows``, ``--default-all-rows``) on all 950
rows (the default's all-rows fit, the one of issue 21's "12 minutes", runs once). BLAS on one
thread. Reported: wall and CPU time (``time.process_time``: on this shared 2-core machine the CPU time is the
load-robust measure) of the whole fit (KL included), held-out R² and fluctuation R², predict time for 1000
configurations. The variants run in turn, ``--repeats`` rounds, the best of each kept.

Run: ``python benchmarks/bench_gp.py [--repeats 2] [--all-rows] [--default-all-rows]``; the record goes to
``benchmarks/results/bench_gp_<UTC time>.json`` with the machine and its load.
"""

from __future__ import annotations

import argparse
import datetime
import os
import time
import warnings

import numpy as np

import cranelib as cl
from _machine import machine  # noqa: E402  (benchmarks/_machine.py)
from cranelib._common.io import write_json_atomic
from cranelib.kl import metrics
from cranelib.studies.reproduce import best_time, heldout_split
from cranelib.surrogate.surrogate import Surrogate


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--all-rows", action="store_true", help="also the shared start on all 950 rows")
    ap.add_argument("--default-all-rows", action="store_true",
                    help="also today's default start on all 950 rows (about 30 minutes on a loaded machine: once)")
    ap.add_argument("--no-json", action="store_true")
    a = ap.parse_args()
    from threadpoolctl import threadpool_limits

    info = machine()
    X = cl.sample_inputs(1000, seed=2023)
    R = cl.simulate_batch(X)
    tr, held = heldout_split(1000, 50, 2023)
    X1000 = cl.sample_inputs(1000, seed=2025)
    variants = {f"{start}, hyper_rows=300": dict(n_restarts_optimizer=1, max_iter=200, hyper_rows=300, start=start)
                for start in ("default", "shared")}
    if a.all_rows or a.default_all_rows:
        variants["shared, all rows"] = dict(n_restarts_optimizer=1, max_iter=200, start="shared")
    if a.default_all_rows:
        variants["default, all rows"] = dict(n_restarts_optimizer=1, max_iter=200, start="default")
    rows = {k: None for k in variants}
    for rep in range(a.repeats):
        for label, opts in variants.items():
            if rep and (label.endswith("all rows") and label.startswith("default")):
                continue  # 10+ minutes: once
            with threadpool_limits(limits=1), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0, c0 = time.perf_counter(), time.process_time()
                s = Surrogate.fit(X[tr], R.displacement[tr], R.t, p=10, seed=2023, input_names=cl.INPUT_NAMES,
                                  regressor="gp", regressor_options=opts)
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                P = s.predict(X[held], warn=False)
                s.predict(X1000, warn=False)
                pred = best_time(lambda: s.predict(X1000, warn=False))
            row = {"variant": label, "options": opts, "fit_s": wall, "fit_cpu_s": cpu, "predict_1000_s": pred,
                   "r2": metrics.r2_score(R.displacement[held], P),
                   "r2_fluctuation": metrics.r2_fluctuation(R.displacement[held], P),
                   "load_average": list(os.getloadavg())}
            print(f"{label:26s} fit {wall:7.1f} s wall, {cpu:7.1f} s CPU; R² {row['r2']:.8f} R²_fl "
                  f"{row['r2_fluctuation']:.8f}; predict(1000) {pred * 1e3:.0f} ms; load {row['load_average'][0]:.1f}",
                  flush=True)
            if rows[label] is None or cpu < rows[label]["fit_cpu_s"]:
                rows[label] = dict(row, fits_cpu_s=(rows[label] or {}).get("fits_cpu_s", []) + [cpu])
            else:
                rows[label]["fits_cpu_s"].append(cpu)
    base = rows["default, hyper_rows=300"]
    for r in rows.values():
        r["cpu_ratio_default_300_over_this"] = base["fit_cpu_s"] / r["fit_cpu_s"]
    info["load_average_end"] = list(os.getloadavg())
    now = datetime.datetime.now(datetime.timezone.utc)
    res = {"benchmark": "bench_gp", "date": now.isoformat(timespec="seconds"), "machine": info,
           "settings": {"samples": 1000, "heldout": 50, "seed": 2023, "p": 10, "repeats": a.repeats},
           "runs": list(rows.values())}
    if not a.no_json:
        folder = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
        os.makedirs(folder, exist_ok=True)
        print("wrote", write_json_atomic(os.path.join(folder, f"bench_gp_{now:%Y%m%dT%H%M%SZ}.json"), res))


if __name__ == "__main__":
    main()
