"""The non-uniform girder in OpenSees (issue 34): its reliability by active learning against a direct
importance-sampling reference, and its design certified on the FE model itself.

The girder is one the modal model cannot represent: :class:`cranelib.fe.EndSegments` (1 m end segments at both
supports with twice the bending stiffness and 1.5 times the mass per metre), on a coarse mesh of ``--elements``
(default 6, whose element ends fall on the segments' ends; at the mean configuration 6 elements are within
5e-5 of the modal solver's u_max on the uniform girder, ``benchmarks/bench_fe.py``), in the design study's
girder family (:class:`cranelib.studies.design.GirderFamily`: mean ``EI = 4.5e4 s^4``, ``m_b = 163.2 s^2``).

* ``reliability``: ``P(u_max > L/600)`` of girder ``--scale`` (default 2.35) at ``--speed`` (default 3.0 m/s, the
  cheapest pass: 200 steps), once by direct importance sampling (``method="is"``: FORM on the FE model, then
  sampling to a relative half-width of ``--halfwidth``, default 0.1; the reference) and once by active learning
  (``method="active"``, the same half-width asked),
  each with its FE runs and seconds; the active estimate's relative difference from the reference.
* ``design`` (``--design``): ``s*(v)`` for v = 0.4, 1.5, 3.0 m/s on the FE girder by the surrogate route with
  meta-model importance-sampling certificates (``DesignSettings(certificate="meta")``: the density from the
  learned limit state), the FE runs of each certificate, and the brute-force peer's FE time extrapolated from
  the measured cost of one FE run at each speed (its run count measured on the modal solver, which needs the
  same bisection: ``brute_force`` at the same settings).

Recorded (2 shared cores, load 6-9): the reference ``P = 3.504e-3 [3.345e-3, 3.663e-3]`` (6550 FE runs, 594 s, half-width
0.05), active learning ``3.689e-3`` with 107 FE runs (+5.3 %; at half-width 0.1: 3.668e-3, 75 runs, against a 0.1
reference of 3.312e-3 from 2550 runs: +10.7 %, inside that reference's own +-8 %); the design s* = 2.3303, 2.3661,
2.3907 at 0.4, 1.5, 3.0 m/s, each certified by 50 FE runs, 234 FE runs in all, 94-210 s against brute force's
109 978 runs extrapolated to 6.6-15 h (0.4 % of it).

Run: ``python benchmarks/bench_fe_reliability.py [--design] [--no-reliability] [--halfwidth 0.05]``; the record goes to
``benchmarks/results/bench_fe_reliability_<UTC time>.json`` with the machine and its load.
"""

from __future__ import annotations

import argparse
import datetime
import os
import time

import numpy as np

from _machine import machine, save_record  # noqa: E402  (benchmarks/_machine.py)
from cranelib.fe import EndSegments, FESimulator
from cranelib.studies.design import DesignSettings, GirderFamily, brute_force, design
from cranelib.studies.reliability import reliability

SPEEDS = (0.4, 1.5, 3.0)


def girder(family, s, v, n_elements):
    return FESimulator(family.params(s, v), n_elements=n_elements, section=EndSegments(L=family.base.L))


def reliability_check(family, s, v, n_elements, seed, halfwidth=0.1) -> dict:
    sim = girder(family, s, v, n_elements)
    limit = family.base.L / 600
    out = {"scale": s, "speed": v, "limit": limit, "n_elements": n_elements, "section": repr(sim.options["section"])}
    out["rel_halfwidth"] = halfwidth
    for method, budget in (("is", 40_000), ("active", 1000)):
        r = reliability(limit, method=method, inputs=family.inputs(s, v), model=sim, seed=seed, max_direct=budget,
                        rel_halfwidth=halfwidth)
        out[method] = r.to_dict()
        print(f"{method:6s}: P = {r.prob:.4g} [{r.lo:.4g}, {r.hi:.4g}], {r.n_direct} FE runs, {r.seconds:.1f} s")
    out["active_rel_diff"] = out["active"]["prob"] / out["is"]["prob"] - 1.0
    print(f"active vs the reference: {out['active_rel_diff']:+.3%}")
    return out


def fe_cost(family, s, n_elements) -> dict:
    """Seconds of one FE run at each speed (the best of two)."""
    out = {}
    for v in SPEEDS:
        sim = girder(family, s, v, n_elements)
        out[str(v)] = min(_timed(sim) for _ in range(2))
    return out


def _timed(sim):
    t0 = time.perf_counter()
    sim.run(sim.base.inputs()[None])
    return time.perf_counter() - t0


def design_check(family, n_elements, seed) -> dict:
    sim = girder(family, 2.35, 1.5, n_elements)
    t0 = time.perf_counter()
    res = design(SPEEDS, family=family, model=sim, seed=seed, settings=DesignSettings(certificate="meta"))
    wall = time.perf_counter() - t0
    rows = [{"v": d.v, "s_design": d.s_design, "certified": d.certified, "certificate_runs": d.verification.n_direct,
             "rounds": len(d.verifications), "p": d.verification.prob, "hi": d.verification.hi,
             "p_check": d.verification.prob_check, "lo_check": d.verification.lo_check} for d in res.designs]
    for r in rows:
        print(f"v = {r['v']} m/s: s* = {r['s_design']:.5f}, certified {r['certified']} by {r['certificate_runs']} FE runs")
    cost = fe_cost(family, float(np.mean([d.s_design for d in res.designs])), n_elements)
    peer = brute_force(SPEEDS, family=family, seed=seed)  # the modal solver: the bisection's run count
    peer_runs = {str(b.v): b.n_direct for b in peer}
    peer_fe_s = sum(peer_runs[str(v)] * cost[str(v)] for v in SPEEDS)
    print(f"surrogate route on FE: {res.n_direct} FE runs, {wall:.1f} s; brute force: "
          f"{sum(peer_runs.values())} runs, {peer_fe_s / 3600:.1f} h extrapolated ({wall / peer_fe_s:.2e} of it)")
    return {"n_elements": n_elements, "rows": rows, "n_train": res.n_train, "n_verify": res.n_verify, "seconds": wall,
            "certified": res.certified, "accuracy": res.accuracy, "fe_run_s": cost, "peer_runs": peer_runs,
            "peer_fe_seconds_extrapolated": peer_fe_s, "ratio": wall / peer_fe_s,
            "peer_s_design_modal_uniform": {str(b.v): b.s_design for b in peer}}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, default=6)
    ap.add_argument("--scale", type=float, default=2.35)
    ap.add_argument("--speed", type=float, default=3.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--halfwidth", type=float, default=0.1, help="relative half-width asked of both estimates")
    ap.add_argument("--design", action="store_true")
    ap.add_argument("--no-reliability", action="store_true", help="the design alone")
    a = ap.parse_args(argv)
    family = GirderFamily()
    rec = {"benchmark": "bench_fe_reliability", "date": datetime.datetime.now(datetime.timezone.utc).isoformat(),
           "machine": machine(), "seed": a.seed}
    if not a.no_reliability:
        rec["reliability"] = reliability_check(family, a.scale, a.speed, a.elements, a.seed, a.halfwidth)
    if a.design:
        rec["design"] = design_check(family, a.elements, a.seed)
    rec["machine"]["load_average_end"] = list(os.getloadavg())
    save_record("bench_fe_reliability", rec)
    return rec


if __name__ == "__main__":
    main()
