"""Is the surrogate right in the tails? The variants of ``cranelib.studies.tails`` against the direct solver.

Each variant (``--variants``, default every one of ``tails.VARIANTS``) is built on ``--replicates`` training sets
(default 20) of 950 curves and measured as chapter 11 measures the paper's surrogate: 10⁵ direct and 10⁶
surrogate Monte Carlo runs of u_max and DAF (one direct sample, seed 11, shared), quantile tables, KS distances,
the exceedance at the 8 tail limits against the direct interval; plus held-out R², the error against the
Mahalanobis distance out to 5 sigma, the DAF's KS distance on the direct inputs alone (paired) and with the
direct curves through the variant's own KL at its order (the KL order's part), and, for models with a band, the
coverage of the stated 95 % band (curve points, and peaks on held-out inputs and along the rays). ``--quick`` uses
``tails.QUICK``'s sizes. The record (``benchmarks/results/bench_tails_<UTC time>.json``) is rewritten after
every replicate, so an interrupted run keeps what it finished.

Run: ``python benchmarks/bench_tails.py [--replicates 20] [--variants paper static ...] [--quick]``
"""

from __future__ import annotations

import argparse
import datetime
import os
import sys
import time
from dataclasses import asdict, replace

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from _machine import machine  # noqa: E402  (benchmarks/_machine.py)
from cranelib._common.io import write_json_atomic  # noqa: E402
from cranelib.studies import tails  # noqa: E402


def record_row(r) -> dict:
    return {"variant": r.variant, "replicate": r.replicate, "r2": r.r2, "r2_fluctuation": r.r2_fluctuation,
            "err_max_by_radius": r.err_max.tolist(), "err_median_by_radius": r.err_median.tolist(),
            "max_rel_err_mc": r.max_rel_err_mc, "median_rel_err_mc": r.median_rel_err_mc, "ks_u": r.ks_u,
            "ks_daf": r.ks_daf, "n_inside": r.n_inside, "inside": r.inside.tolist(),
            "p_surrogate": r.exc_surrogate.p.tolist(), "q999_mm": float(r.quantiles["u_max"]["surrogate"].value[-1] * 1e3),
            "q999_inside": r.q999_inside, "quantiles_u_mm": r.quantiles["u_max"]["surrogate"].value.tolist(),
            "quantiles_daf": r.quantiles["daf"]["surrogate"].value.tolist(), "band_coverage": r.band_coverage,
            "band_scale": r.band_scale, "band_coverage_u": r.band_coverage_u,
            "band_coverage_u_by_radius": None if r.band_coverage_u_by_radius is None else r.band_coverage_u_by_radius.tolist(),
            "ks_daf_paired": r.ks_daf_paired, "ks_daf_truncation": r.ks_daf_truncation,
            "targets": tails.targets_met(r), "fit_s": r.fit_s}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--replicates", type=int, default=None)
    ap.add_argument("--variants", nargs="+", default=list(tails.VARIANTS))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    settings = tails.QUICK if a.quick else tails.FULL
    if a.replicates is not None:
        settings = replace(settings, n_replicates=a.replicates)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    out = a.out or os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", f"bench_tails_{stamp}.json")
    info = {"benchmark": "bench_tails", "date": datetime.datetime.now(datetime.timezone.utc).isoformat(),
            "machine": machine(), "settings": asdict(settings), "variants": {v: asdict(tails.VARIANTS[v]) if v in tails.VARIANTS else v for v in a.variants}}
    rows, done = [], []
    t0 = time.perf_counter()

    def on_record(r):
        rows.append(record_row(r))
        done.append(r)
        print(f"{r.variant:20s} rep {r.replicate:2d}: R2f {r.r2_fluctuation:.6f} max rel err {100 * r.max_rel_err_mc:.2f} % "
              f"KS u {r.ks_u:.4f} DAF {r.ks_daf:.4f} (paired {r.ks_daf_paired:.4f}, KL alone {r.ks_daf_truncation:.4f}) inside {r.n_inside}/{r.inside.size} q999 "
              f"{rows[-1]['q999_mm']:.1f} mm ({'in' if r.q999_inside else 'OUT'})"
              + (f" band {100 * r.band_coverage:.1f} % (u_max {100 * r.band_coverage_u:.1f} %)"
                 if r.band_coverage is not None else "")
              + f" fit {r.fit_s:.0f} s [{time.perf_counter() - t0:.0f} s]", flush=True)
        study = tails.TailStudy(records=list(done), settings=settings,
                                variants={v: tails.VARIANTS[v] for v in a.variants})
        info["summary"] = tails.summarize(study)
        info["records"] = rows
        info["elapsed_s"] = time.perf_counter() - t0
        info["machine"]["load_average_end"] = list(os.getloadavg())
        write_json_atomic(out, info, overwrite=True)

    tails.tail_study(a.variants, settings, progress=on_record)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
