"""One run of the OpenSees girder (cranelib.fe) against one run of cranelib's modal solver (issue 34).

Same process, same configuration (the paper's mean one, dt = 0.01 s, 1501 steps):

* one modal run (``cl.simulate``, implicit scheme, N = 10 and N = 20 modes; compiled code warmed) and one FE run
  (``cl.fe.simulate_fe``, 10 / 20 / 40 / 80 elements, consistent mass), each the best of ``--repeat``; their ratio;
* the agreement table: u_max difference and the midspan curve's relative L2 difference of each FE mesh and
  mass matrix against the modal solver at N = 20, of the modal solver at N = 5..80 against the finest mesh (the
  modal truncation), and of the moving mass against the moving force (the coupling's size), with the time step;
* ``--dask B``: FE runs across the sweep's Dask ``LocalCluster`` (one single-threaded worker process per core),
  one task per block of ``--block`` configurations of ``sample_inputs``, against the same blocks in this process.

Run: ``python benchmarks/bench_fe.py [--repeat 3] [--dask 4 --block 2]``; the record goes to
``benchmarks/results/bench_fe_<UTC time>.json`` with the machine and its load.
"""

from __future__ import annotations

import argparse
import datetime
import os
import time

import numpy as np

import cranelib as cl
from _machine import machine, save_record  # noqa: E402  (benchmarks/_machine.py)
from cranelib.fe import simulate_fe

P = cl.CraneParams()


def _best(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _cmp(a, b) -> dict:
    return {"du_max": float(np.max(np.abs(a)) / np.max(np.abs(b)) - 1.0),
            "rel_l2": float(np.linalg.norm(a - b) / np.linalg.norm(b))}


def cost(repeat: int) -> dict:
    cl.simulate(P)  # compiled code loaded
    modal = {N: _best(lambda N=N: cl.simulate(P.replace(n_modes=N)), max(repeat, 20))[0] for N in (10, 20)}
    fe = {n: _best(lambda n=n: simulate_fe(P, n_elements=n), repeat)[0] for n in (10, 20, 40, 80)}
    return {"modal_s": {str(k): v for k, v in modal.items()}, "fe_s": {str(k): v for k, v in fe.items()},
            "ratio_fe_over_modal20": {str(n): fe[n] / modal[20] for n in fe}}


def agreement() -> list[dict]:
    ref = cl.simulate(P.replace(n_modes=20)).displacement
    rows = []
    for n in (10, 20, 40, 80):
        for mass in ("consistent", "lumped"):
            r = simulate_fe(P, n_elements=n, mass=mass)
            rows.append({"what": f"FE {n} elements, {mass} mass vs modal N=20", **_cmp(r.displacement, ref),
                         "solves_per_step": float(r.solves[1:].mean())})
    fine = simulate_fe(P, n_elements=80).displacement
    for N in (5, 10, 20, 40, 80):
        rows.append({"what": f"modal N={N} vs FE 80 elements", **_cmp(cl.simulate(P.replace(n_modes=N)).displacement, fine)})
    mf = cl.simulate(P.replace(n_modes=20), model="moving_force").displacement
    rows.append({"what": "modal N=20: moving mass vs moving force (the coupling)", **_cmp(ref, mf)})
    rows.append({"what": "moving force: FE 40 elements vs modal N=20",
                 **_cmp(simulate_fe(P, n_elements=40, model="moving_force").displacement, mf)})
    for dt in (0.02, 0.005):
        p = P.replace(dt=dt)
        rows.append({"what": f"dt = {dt} s: FE 20 elements vs modal N=20",
                     **_cmp(simulate_fe(p, n_elements=20).displacement, cl.simulate(p.replace(n_modes=20)).displacement)})
    return rows


def fe_block(X):
    """One task: the FE midspan curves of a block of configurations (rows of ``X``), 20 elements, and the CPU
    seconds the task's process spent on them."""
    c0 = time.process_time()
    curves = np.array([simulate_fe(P.with_inputs(mu), n_elements=20).displacement for mu in X])
    return curves, time.process_time() - c0


def dask_runs(n_blocks: int, block: int) -> dict:
    from cranelib.studies.sweep._local import own_cluster  # the sweep's own LocalCluster (needs distributed)

    X = cl.sample_inputs(n_blocks * block, seed=34)
    blocks = [X[i * block:(i + 1) * block] for i in range(n_blocks)]
    t0 = time.perf_counter()
    serial = [fe_block(b) for b in blocks]
    t_serial = time.perf_counter() - t0
    with own_cluster() as client:
        client.run(lambda: __import__("cranelib.fe").fe.opensees())  # OpenSees loaded in every worker
        t0 = time.perf_counter()
        futures = client.map(fe_block, blocks, pure=False)
        par = client.gather(futures)
        t_dask = time.perf_counter() - t0
        workers = len(client.scheduler_info()["workers"])
    same = all(np.array_equal(a[0], b[0]) for a, b in zip(serial, par))
    n = n_blocks * block
    return {"configurations": n, "tasks": n_blocks, "workers": workers, "serial_s": t_serial, "dask_s": t_dask,
            "speedup": t_serial / t_dask, "identical": same, "cpu_per_run_serial_s": sum(c for _, c in serial) / n,
            "cpu_per_run_workers_s": sum(c for _, c in par) / n, "load_1min_end": os.getloadavg()[0]}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dask", type=int, default=0, help="number of blocks run on the sweep's LocalCluster (0: none)")
    ap.add_argument("--block", type=int, default=2, help="configurations per block")
    a = ap.parse_args(argv)
    rec = {"benchmark": "bench_fe", "date": datetime.datetime.now(datetime.timezone.utc).isoformat(),
           "machine": machine(), "configuration": P.to_dict()}
    rec["cost"] = c = cost(a.repeat)
    print(f"one modal run: {c['modal_s']['10'] * 1e3:.3g} ms (N=10), {c['modal_s']['20'] * 1e3:.3g} ms (N=20)")
    for n, s in c["fe_s"].items():
        print(f"one FE run, {n:>2} elements: {s:.3g} s = {c['ratio_fe_over_modal20'][n]:.0f}x the modal run (N=20)")
    rec["agreement"] = rows = agreement()
    print(f"\n{'comparison (mean configuration, dt = 0.01 s unless said)':62s} {'u_max diff':>11s} {'rel. L2':>9s}")
    for r in rows:
        print(f"{r['what']:62s} {r['du_max']:11.2e} {r['rel_l2']:9.2e}")
    if a.dask:
        rec["dask"] = d = dask_runs(a.dask, a.block)
        print(f"\n{d['configurations']} FE runs in {d['tasks']} tasks on {d['workers']} workers: {d['dask_s']:.3g} s, "
              f"in this process {d['serial_s']:.3g} s ({d['speedup']:.2f}x); identical curves: {d['identical']}; CPU per "
              f"run {d['cpu_per_run_workers_s']:.3g} s on the workers, {d['cpu_per_run_serial_s']:.3g} s here "
              f"(load {d['load_1min_end']:.1f} at the end)")
    save_record("bench_fe", rec)
    return rec


if __name__ == "__main__":
    main()
