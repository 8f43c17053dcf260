"""The band of a prediction, measured: stated 95 % band, raw and calibrated coverage, ensemble against GP.

For each training size (``--sizes``, default 200, the quick profile's, and 950, the paper's training curves):
the paper's Monte Carlo (``sample_inputs(n, seed=2023)``, the implicit solver), KL order ``--p`` (10) of
``--target`` (``static``). :meth:`cranelib.surrogate.Ensemble.fit` holds 10 % of the rows out (seed 5) and fits
5 seeds of the default regressor (``lm-mlp-fast``); the ``gp`` surrogate is fitted on the same other rows
(chapter 10's paper settings: 2 optimizer starts, 200 iterations, hyper-parameters on at most 300 rows) and its
band calibrated on the same held-out rows (:meth:`cranelib.surrogate.Surrogate.calibrate_band`). Coverage is the
share of all curve points of 500 fresh configurations (``sample_inputs(500, seed=77)``) inside the band: raw
(scale 1) and calibrated. Writes ``benchmarks/results/bench_bands_<UTC time>.json``.

Run: ``python benchmarks/bench_bands.py [--sizes 200 950] [--target static] [--p 10]``
"""

from __future__ import annotations

import argparse
import datetime
import os
import sys
import time
import warnings

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

from _machine import machine  # noqa: E402  (benchmarks/_machine.py)
from cranelib._common.io import write_json_atomic  # noqa: E402
from cranelib.inputs import sample_inputs  # noqa: E402
from cranelib.physics import simulate_batch  # noqa: E402
from cranelib.surrogate import Ensemble, Surrogate  # noqa: E402
from cranelib.surrogate.band import coverage  # noqa: E402


def measure(n_train: int, target: str, p: int, X_fresh, C_fresh) -> dict:
    X = sample_inputs(n_train, seed=2023)
    R = simulate_batch(X)
    C, t = R.displacement, R.t
    out = {"n_train": n_train, "target": target, "p": p, "level": 0.95, "calibration": 0.1, "n_fresh": len(X_fresh)}
    t0 = time.perf_counter()
    ens = Ensemble.fit(X, C, t, p, n_members=5, calibration=0.1, seed=5, kl={"target": target})
    out["ens_fit_s"] = time.perf_counter() - t0
    m, sd = ens.mean_std(X_fresh, warn=False)
    out.update(ens_raw=coverage(C_fresh, m - ens.z * sd, m + ens.z * sd), ens_scale=ens.scale,
               ens_calibration_rows_coverage=ens.calibration_coverage, ens_calibrated=ens.coverage(X_fresh, C_fresh))
    cal = ens.calibration_rows
    train = np.setdiff1d(np.arange(n_train), cal)
    opts = dict(n_restarts_optimizer=1, max_iter=200, hyper_rows=None if train.size <= 300 else 300)
    t0 = time.perf_counter()
    gp = Surrogate.fit(X[train], C[train], t, p, regressor="gp", regressor_options=opts, kl={"target": target}, seed=5)
    out.update(gp_options=opts, gp_fit_s=time.perf_counter() - t0, gp_raw=gp.coverage(X_fresh, C_fresh))
    out["gp_calibration_rows_coverage"] = gp.calibrate_band(X[cal], C[cal])
    mean = ens.predict(X_fresh, warn=False)
    out.update(gp_scale=gp.band_scale, gp_calibrated=gp.coverage(X_fresh, C_fresh),
               gp_r2_fluctuation=gp.evaluate(X_fresh, C_fresh)["r2_fluctuation"],
               ens_r2_fluctuation=float(1 - np.sum((C_fresh - mean) ** 2) / np.sum((C_fresh - C_fresh.mean(axis=0)) ** 2)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[200, 950])
    ap.add_argument("--target", default="static", choices=["curve", "static"])
    ap.add_argument("--p", type=int, default=10)
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    out = a.out or os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", f"bench_bands_{stamp}.json")
    info = {"benchmark": "bench_bands", "date": datetime.datetime.now(datetime.timezone.utc).isoformat(),
            "machine": machine(), "rows": []}
    X_fresh = sample_inputs(500, seed=77)
    C_fresh = simulate_batch(X_fresh).displacement
    for n in a.sizes:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # extrapolation of the fresh rows: measured, not warned
            row = measure(n, a.target, a.p, X_fresh, C_fresh)
        info["rows"].append(row)
        info["machine"]["load_average_end"] = list(os.getloadavg())
        write_json_atomic(out, info, overwrite=True)
        print(f"{n} curves: ensemble raw {100 * row['ens_raw']:.1f} %, scale {row['ens_scale']:.3g}, calibrated "
              f"{100 * row['ens_calibrated']:.1f} %; gp raw {100 * row['gp_raw']:.1f} %, scale {row['gp_scale']:.3g}, "
              f"calibrated {100 * row['gp_calibrated']:.1f} %", flush=True)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
