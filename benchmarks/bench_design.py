"""The girder design study (issue 20): the surrogate route against brute-force bisection, in one run.

For the speeds given (default 0.4, 1.5, 3.0 m/s) and ``P(u_max > L/600) <= 1e-3``, in one process on the same
solver:

1. ours, :func:`cranelib.studies.design.design`: one GP of ``log(u_max/u_static)`` over ``(log s, v, z)``, learned
   actively at every speed's limit state, the root of ``log P(s) = log pf`` by ``brentq`` on the GP, each answer
   verified by direct importance sampling (``P <= pf`` at ``s_design``, ``P > pf`` at ``0.995 s_design``);
2. the peer, :func:`cranelib.studies.design.brute_force`: bisection on ``s`` from the same bracket, direct
   importance sampling at every step (``--peer-samples`` draws from the FORM design point moved to the target
   index, common random numbers), until the bracket is 0.5 % wide; its ends are its certificates.

Each row records ``s_design``, the certificates, the direct runs and the seconds. Results go to
``benchmarks/results/bench_design_<UTC time>.json``.

Run: ``python benchmarks/bench_design.py [--speeds 0.4 1.5 3.0] [--peer-samples 4000] [--seed 0]``
"""

from __future__ import annotations

import argparse
import datetime
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, HERE)

from _machine import machine  # noqa: E402  (benchmarks/_machine.py)
from cranelib._common.io import write_json_atomic  # noqa: E402
from cranelib.studies.design import Requirement, brute_force, design  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.4, 1.5, 3.0])
    ap.add_argument("--peer-samples", type=int, default=4000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    req = Requirement()
    t0 = time.perf_counter()
    ours = design(a.speeds, req, seed=a.seed, progress=True)
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    peer = brute_force(a.speeds, req, seed=a.seed, n_samples=a.peer_samples, progress=True)
    t_peer = time.perf_counter() - t0
    rows = []
    for d, b in zip(ours.designs, peer):
        rows.append({"v": d.v, "ours": {"s_design": d.s_design, "s_root": d.s_root, "certified": d.certified,
                                        "p": d.verification.prob, "hi": d.verification.hi,
                                        "p_check": d.verification.prob_check, "lo_check": d.verification.lo_check,
                                        "verify_runs": sum(x.n_direct for x in d.verifications)},
                     "peer": {"s_design": b.s_design, "certified": b.certified, "steps": b.steps, "n_form": b.n_form,
                              "n_direct": b.n_direct, "seconds": b.seconds, "p": b.verification.prob,
                              "hi": b.verification.hi, "p_check": b.verification.prob_check,
                              "lo_check": b.verification.lo_check}})
    rec = {"benchmark": "design", "time": datetime.datetime.now(datetime.timezone.utc).isoformat(),
           "machine": machine(), "requirement": ours.requirement.__dict__, "speeds": a.speeds,
           "peer_samples": a.peer_samples, "seed": a.seed, "rows": rows,
           "ours": {"n_train": ours.n_train, "n_verify": ours.n_verify, "n_direct": ours.n_direct,
                    "seconds": t_ours, "seconds_learning": ours.seconds_learning,
                    "seconds_verification": ours.seconds_verification, "certified": ours.certified,
                    "accuracy": ours.accuracy},
           "peer": {"n_direct": sum(b.n_direct for b in peer), "seconds": t_peer,
                    "certified": all(b.certified for b in peer)}}
    out = a.out or os.path.join(HERE, "results", "bench_design_"
                                + datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ") + ".json")
    write_json_atomic(out, rec)
    print(f"ours: {ours.n_direct} direct runs ({ours.n_train} learning, {ours.n_verify} verifying), {t_ours:.1f} s, "
          f"certified {ours.certified}")
    print(f"peer: {rec['peer']['n_direct']} direct runs, {t_peer:.1f} s, certified {rec['peer']['certified']}")
    for r in rows:
        print(f"v = {r['v']:g}: ours s = {r['ours']['s_design']:.5f} ({r['ours']['certified']}), "
              f"peer s = {r['peer']['s_design']:.5f} ({r['peer']['certified']}, {r['peer']['steps']} steps)")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
