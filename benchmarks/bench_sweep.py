"""Throughput of the Dask sweep against the same work in one process.

Same process, same configurations (the sweep's own seeded blocks): the peer runs ``simulate_batch``
(numba, all cores) block by block in this process, with the same streaming accumulator and QoIs
(one ``simulate_batch`` of all rows would need ``4 x N x nt x 8`` bytes: 4.8 GB at N = 10^5) and the
same KL eigenproblem at the end (timed apart: it is the same on both sides); the sweep
runs on a ``LocalCluster`` (one worker process per core, one thread each). Up to N = 20000 all rows
are also timed as one ``simulate_batch`` call (curves only). Both clusters and compiled
code are warmed up first (not timed). Printed: wall times, throughput, the ratio sweep/peer, the extra
wall time per task, peak memory of the driver and of each worker (``ru_maxrss``), and the agreement of
the two covariances (a check that both did the same work).

Each size is swept with every kernel of ``--kernels`` (default ``lanes``, the exact one, then ``lanes_fast``, the
inline sin/cos: :class:`cranelib.studies.sweep.SweepSetup`), on the same configurations, with the distance of each
one's covariance and leading eigenvalues from the first's. ``--baseline DIR`` also sweeps the same configurations
with the cranelib of ``DIR`` (a worktree of an earlier commit, e.g. the one an issue measured), first, in a child
process with its own cluster of the same shape, and records each kernel's throughput against it.

Run: ``python benchmarks/bench_sweep.py [--samples 100000 ...] [--chunk 10000] [--sweep-only] [--kernels ...]
[--baseline DIR]``; results go to
``benchmarks/results/bench_sweep_<UTC time>.json`` with the machine and its load.
"""

from __future__ import annotations

import argparse
import datetime
import os
import resource
import sys
import threading
import time

import numpy as np

import cranelib as cl
from cranelib.studies.sweep import run as sw
from _machine import machine  # noqa: E402  (benchmarks/_machine.py)
from cranelib._common.io import write_json_atomic
from cranelib.kl.covariance import MomentAccumulator


def in_process(plan) -> tuple[float, float, object]:
    """The sweep's work in this process, block by block: (wall time without the final eigenproblem, of it in
    simulate_batch, the KL)."""
    acc = MomentAccumulator(plan.base.n_steps + 1)
    t_sim = 0.0
    t0 = time.perf_counter()
    for b in range(plan.n_blocks):
        X = sw.block_inputs(plan, b)
        t1 = time.perf_counter()
        R = cl.simulate_batch(X, base=plan.base)
        t_sim += time.perf_counter() - t1
        acc.update(R.displacement)
        cl.quantities(X, R.displacement, R.t, base=plan.base)
    t_work = time.perf_counter() - t0
    kl = sw._kl_from(acc, plan.base.t, "trapezoid")  # timed on the sweep's side too, but apart
    return t_work, t_sim, kl


def one_batch(plan) -> float:
    """Wall time of all rows as one ``simulate_batch`` call (no moments, no QoIs)."""
    X = np.concatenate([sw.block_inputs(plan, b) for b in range(plan.n_blocks)])
    t0 = time.perf_counter()
    cl.simulate_batch(X, base=plan.base)
    return time.perf_counter() - t0


class PeakRSS:
    """Samples this process's resident memory every 50 ms (psutil)."""

    def __init__(self):
        import psutil

        self.proc, self.peak, self._stop = psutil.Process(), 0, threading.Event()
        self._th = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self._stop.is_set():
            self.peak = max(self.peak, self.proc.memory_info().rss)
            time.sleep(0.05)

    def __enter__(self):
        self.peak = self.proc.memory_info().rss
        self._th.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._th.join()


def _worker_peak():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # bytes (Linux reports KiB)


def _noop(i):
    return i


def _make_moments(nt):
    acc = MomentAccumulator(nt)
    acc.update(np.random.default_rng(0).normal(size=(3, nt)))
    return acc


def _touch(acc):
    return acc.n


def dask_costs(client, nt: int, n_tasks: int = 400) -> dict:
    """Wall time per trivial task (scheduling overhead) and of moving one nt x nt accumulator between workers."""
    from distributed import wait

    t0 = time.perf_counter()
    client.gather(client.map(_noop, range(n_tasks), pure=False))
    per_task = (time.perf_counter() - t0) / n_tasks
    a, b = sorted(client.scheduler_info()["workers"])[:2]
    fut = client.submit(_make_moments, nt, workers=[a], pure=False)
    wait(fut)
    t0 = time.perf_counter()
    client.submit(_touch, fut, workers=[b], pure=False).result()
    wire = time.perf_counter() - t0
    return {"trivial_task_s": per_task, "move_accumulator_s": wire, "accumulator_bytes": nt * nt * 8}


def baseline(folder: str, n: int, chunk: int, block: int) -> dict:
    """The same sweep with the cranelib of ``folder`` (an earlier commit's tree), in a child process with its own
    cluster of the same shape (``_sweep_baseline.py``): ``{"compute_s", "kl_s", "cranelib", "commit"}``."""
    import json
    import subprocess

    env = dict(os.environ, PYTHONPATH=os.path.abspath(folder))
    here = os.path.dirname(os.path.abspath(__file__))
    proc = subprocess.run([sys.executable, os.path.join(here, "_sweep_baseline.py"), str(n), str(chunk), str(block)],
                          cwd=folder, env=env, capture_output=True, text=True, check=True)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    if not os.path.realpath(out["cranelib"]).startswith(os.path.realpath(folder)):
        raise RuntimeError(f"the baseline imported {out['cranelib']}, not the cranelib of {folder}")
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=folder, capture_output=True, text=True)
    out["commit"] = head.stdout.strip() if head.returncode == 0 else None
    return out


def run(n: int, chunk: int, block: int, client, peer: bool = True, one_max: int = 20_000,
        kernel: str = "lanes") -> tuple[dict, object]:
    """One sweep of ``n`` configurations with ``kernel`` (and, with ``peer``, the in-process peer): its row of
    the record and its result."""
    setup = sw.SweepSetup(chunk=chunk, block=block, kernel=kernel)
    plan = sw._make_plan(n, 2023, setup, cl.InputDistribution())
    t_one = one_batch(plan) if peer and n <= one_max else float("nan")
    t_peer, t_sim, kl = in_process(plan) if peer else (float("nan"), float("nan"), None)
    with PeakRSS() as mem:
        t0 = time.perf_counter()
        r = sw.sweep(n, 2023, setup=setup, client=client)
        t_total = time.perf_counter() - t0
    t_sweep, t_eig = r.timings["compute_s"], r.timings["kl_s"]
    workers = client.run(_worker_peak)
    agree = float("nan") if kl is None else float(np.abs(r.kl.covariance - kl.covariance).max()
                                                  / np.abs(kl.covariance).max())
    out = {"n_samples": n, "kernel": kernel, "chunk": chunk, "block": block, "n_tasks": plan.n_chunks,
           "one_simulate_batch_s": t_one,
           "in_process_s": t_peer, "in_process_simulate_batch_s": t_sim, "sweep_s": t_sweep,
           "sweep_total_s": t_total, "kl_eigenproblem_s": t_eig,
           "in_process_per_s": n / t_peer, "sweep_per_s": n / t_sweep, "ratio_sweep_over_in_process": t_peer / t_sweep,
           "extra_s_per_task": (t_sweep - t_peer) / plan.n_chunks,
           "driver_peak_rss_bytes": mem.peak, "worker_peak_rss_bytes": sorted(workers.values()),
           "covariance_max_rel_diff": agree}
    print(f"N = {n:>8} ({kernel}): one simulate_batch {t_one:7.2f} s; in-process {t_peer:7.2f} s (simulate_batch {t_sim:.2f} s) ({n / t_peer:8.0f}/s), sweep {t_sweep:7.2f} s ({n / t_sweep:8.0f}/s), "
          f"throughput ratio {t_peer / t_sweep:.3f}, {plan.n_chunks} tasks, extra {(t_sweep - t_peer) / plan.n_chunks:+.3f} s/task, "
          f"driver peak {mem.peak / 2**20:.0f} MiB, worker peaks {[round(v / 2**20) for v in sorted(workers.values())]} MiB, "
          f"covariances agree to {agree:.1e}; the sweep call took {t_total:.2f} s of which the KL eigenproblem {t_eig:.2f} s")
    return out, r


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, nargs="+", default=[100_000])
    ap.add_argument("--chunk", type=int, default=10_000)
    ap.add_argument("--block", type=int, default=1000)
    ap.add_argument("--no-json", action="store_true")
    ap.add_argument("--sweep-only", action="store_true", help="no in-process peer (e.g. for memory at large N)")
    ap.add_argument("--kernels", nargs="+", default=["lanes", "lanes_fast"], choices=list(sw.KERNELS),
                    help="the sweep's kernels, each timed on the same configurations (the first is the exact one the "
                         "others are compared with; default: lanes lanes_fast)")
    ap.add_argument("--baseline", metavar="DIR",
                    help="also time the sweep of the cranelib in DIR (e.g. a worktree of the commit an issue was filed "
                         "against), before the kernels, in a child process with its own cluster of the same shape")
    a = ap.parse_args()
    from distributed import Client, LocalCluster

    info = machine()
    cluster = LocalCluster(n_workers=os.cpu_count(), threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    try:
        sw.sweep(2 * a.block, 1, setup=sw.SweepSetup(chunk=a.block, block=a.block), client=client)  # warm-up: workers load compiled code
        cl.simulate_batch(cl.sample_inputs(10, 1))
        costs = dask_costs(client, cl.CraneParams().n_steps + 1)
        print(f"Dask: {costs['trivial_task_s'] * 1e3:.2f} ms per trivial task; moving one accumulator "
              f"({costs['accumulator_bytes'] / 1e6:.1f} MB) between workers {costs['move_accumulator_s'] * 1e3:.0f} ms")
        rows = []
        for n in a.samples:
            if a.baseline:  # first: the host's speed drifts, so the code compared runs next to it
                b = baseline(a.baseline, n, a.chunk, a.block)
                print(f"N = {n:>8} (baseline {b['commit'] or a.baseline}): sweep {b['compute_s']:7.2f} s "
                      f"({n / b['compute_s']:8.0f}/s)")
            first = None
            for i, kernel in enumerate(a.kernels):
                row, r = run(n, a.chunk, a.block, client, peer=not a.sweep_only and i == 0, kernel=kernel)
                if first is None:
                    first = r
                else:  # the same work with another arithmetic: how far its numbers are from the first's
                    scale = np.abs(first.kl.covariance).max()
                    row["covariance_max_rel_diff_to_" + a.kernels[0]] = float(
                        np.abs(r.kl.covariance - first.kl.covariance).max() / scale)
                    row["eigenvalues_max_rel_diff_to_" + a.kernels[0]] = float(
                        np.max(np.abs(r.kl.eigenvalues[:20] - first.kl.eigenvalues[:20]) / first.kl.eigenvalues[:20]))
                    print(f"  {kernel}: covariance within {row['covariance_max_rel_diff_to_' + a.kernels[0]]:.1e}, "
                          f"first 20 eigenvalues within {row['eigenvalues_max_rel_diff_to_' + a.kernels[0]]:.1e} "
                          f"of {a.kernels[0]}'s")
                if a.baseline:
                    row["baseline"] = {**b, "speedup": b["compute_s"] / row["sweep_s"]}
                    print(f"  {kernel}: {b['compute_s'] / row['sweep_s']:.2f}x the baseline's throughput")
                rows.append(row)
    finally:
        client.close()
        cluster.close()
    info["load_average_end"] = list(os.getloadavg())
    now = datetime.datetime.now(datetime.timezone.utc)
    res = {"benchmark": "bench_sweep", "date": now.isoformat(timespec="seconds"), "machine": info, "dask": costs,
           "runs": rows}
    if not a.no_json:
        folder = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
        os.makedirs(folder, exist_ok=True)
        path = write_json_atomic(os.path.join(folder, f"bench_sweep_{now:%Y%m%dT%H%M%SZ}.json"), res)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
