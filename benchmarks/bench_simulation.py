"""Speed of the Monte Carlo simulation: cranelib's jitted O(N) Newmark vs a batched NumPy Newmark.

Same process, same inputs (1000 sampled configurations of the paper's setup, 10 modes, 1501 samples).
The peer is a straightforward NumPy implementation of the *same* scheme (the paper's Eq. 7) batched over
configurations: dense M, C, K, P assembled for all configurations at once and ``np.linalg.solve`` on the
stacked (ns, N+1, N+1) systems, one call per time step. Both results are compared, so the benchmark
also checks that the two implementations agree.

What the ratio measures: cranelib's compiled O(N)-per-step structured solve (numba, all cores) against a
dense O(N³) batched solve of the same scheme in NumPy. Both sides get the same warm-up (one small call)
and the same number of timed repeats, best kept; cranelib's compilation is not in its timing (its
compiled code is cached on disk) and is reported separately as the cold start of a new process.

Run: ``python benchmarks/bench_simulation.py [--samples 1000] [--repeat 3] [--out FILE]``; the results
go to ``benchmarks/results/simulation.json`` (replaced on every run: it is this benchmark's own record,
which README.md quotes through ``benchmarks/readme_table.py``).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import cranelib as cl
from cranelib.physics.model import mode_tables, modal_stiffness
from cranelib.physics.newmark import newmark_constants


def numpy_paper_scheme(X, p: cl.CraneParams):
    """Batched NumPy Newmark of Eq. (7) (matrices frozen at t, load at t + dt); midspan displacement."""
    ns, N = X.shape[0], p.n_modes
    EI, mb, mc, mp, l = (X[:, j] for j in range(5))
    t = p.t
    xc = p.v * t
    PH, DPH, DDPH = mode_tables(xc, p.L, N)
    ph_mid = mode_tables([p.L / 2], p.L, N)[0][0]
    a0, a1, a2, a3, a4, a5, a6, a7 = newmark_constants(p.dt)
    k = EI[:, None] * modal_stiffness(1.0, p.L, N)[None, :]
    mcp = (mc + mp)[:, None, None]
    I = np.eye(N)[None]
    u = np.zeros((ns, N + 1))
    u[:, 0] = p.theta0
    du = np.zeros_like(u)
    du[:, 0] = p.dtheta0
    dd = np.zeros_like(u)
    dd[:, 0] = -p.g * np.sin(p.theta0) / l  # trolley at the support: phi(0) = 0
    out = np.empty((ns, t.size))
    out[:, 0] = u[:, 1:] @ ph_mid
    xd, xdd = p.v, 0.0

    def matrices(n, th, dth):
        ph, dph, ddph = PH[n], DPH[n], DDPH[n]
        s, c = np.sin(th)[:, None], np.cos(th)[:, None]
        M = np.zeros((ns, N + 1, N + 1))
        C = np.zeros_like(M)
        K = np.zeros_like(M)
        M[:, 0, 0] = mp * l**2
        M[:, 0, 1:] = -(mp * l)[:, None] * s * ph
        M[:, 1:, 0] = M[:, 0, 1:]
        M[:, 1:, 1:] = 0.5 * (mb * p.L)[:, None, None] * I + mcp * np.outer(ph, ph)[None]
        C[:, 0, 1:] = -2.0 * (mp * l)[:, None] * s * xd * dph
        C[:, 1:, 0] = -(mp * l)[:, None] * c * dth[:, None] * ph
        C[:, 1:, 1:] = 2.0 * mcp * xd * np.outer(ph, dph)[None]
        sinc = np.where(np.abs(th) < 1e-4, 1 - th**2 / 6, np.sin(th) / np.where(th == 0, 1, th))
        K[:, 0, 0] = mp * p.g * l * sinc
        K[:, 0, 1:] = -(mp * l)[:, None] * s * (xd**2 * ddph + xdd * dph)
        K[:, 1:, 1:] = k[:, :, None] * I + mcp * np.outer(ph, xd**2 * ddph + xdd * dph)[None]
        return M, C, K

    for n in range(1, t.size):
        th, dth = u[:, 0], du[:, 0]
        M, C, K = matrices(n - 1, th, dth)
        P = np.zeros((ns, N + 1))
        P[:, 0] = -mp * l * xdd * np.cos(th)
        P[:, 1:] = (mc + mp)[:, None] * p.g * PH[n]
        Kt = K + a0 * M + a1 * C
        Pt = P + np.einsum("nij,nj->ni", M, a0 * u + a2 * du + a3 * dd) + np.einsum(
            "nij,nj->ni", C, a1 * u + a4 * du + a5 * dd)
        un = np.linalg.solve(Kt, Pt[..., None])[..., 0]
        ddn = a0 * (un - u) - a2 * du - a3 * dd
        du = du + a6 * dd + a7 * ddn
        u, dd = un, ddn
        out[:, n] = u[:, 1:] @ ph_mid
    return out


RESULTS = Path(__file__).resolve().parent / "results"


def write_results(path, name: str, numbers: dict) -> None:
    """This benchmark's record: the numbers, the machine and the date (what README.md quotes)."""
    import datetime

    from _machine import machine  # benchmarks/_machine.py, shared by the benchmarks

    from cranelib._io import write_json_atomic

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path, {"benchmark": name, "date": datetime.datetime.now(datetime.timezone.utc).isoformat(
        timespec="seconds"), "machine": machine(), "results": numbers}, overwrite=True)
    print(f"results written to {path}")


def best_of(fn, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), res


def cold_start_seconds():
    code = "import time; t0=time.perf_counter(); import cranelib as cl; cl.simulate(); print(time.perf_counter()-t0)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=2023)
    ap.add_argument("--out", default=str(RESULTS / "simulation.json"), help="results JSON (replaced)")
    a = ap.parse_args(argv)
    import numba

    p = cl.CraneParams()
    X = cl.sample_inputs(a.samples, seed=a.seed)
    steps = a.samples * p.n_steps
    print(f"{a.samples} configurations x {p.n_steps + 1} samples, N = {p.n_modes} modes, "
          f"{numba.get_num_threads()} numba threads, {os.cpu_count()} cores")
    t_cold = cold_start_seconds()
    print(f"cold start (new process, import + first simulate, compiled code cached): {t_cold:.3f} s")
    cl.simulate_batch(X[:4], base=p, scheme="paper")  # the same warm-up for every side
    cl.simulate_batch(X[:4], base=p, scheme="implicit")
    numpy_paper_scheme(X[:4], p)
    t_one, _ = best_of(lambda: cl.simulate(p.with_inputs(X[0])), a.repeat)
    t_paper, Rp = best_of(lambda: cl.simulate_batch(X, base=p, scheme="paper"), a.repeat)
    t_impl, Ri = best_of(lambda: cl.simulate_batch(X, base=p, scheme="implicit"), a.repeat)
    t_np, W_np = best_of(lambda: numpy_paper_scheme(X, p), a.repeat)
    diff = np.abs(W_np - Rp.displacement).max() / np.abs(Rp.displacement).max()
    print(f"one configuration (simulate, implicit, full state kept): {t_one * 1e3:8.3f} ms")
    print(f"cranelib, paper scheme     : {t_paper:8.4f} s  ({t_paper / steps * 1e9:6.1f} ns per configuration-step)")
    print(f"cranelib, implicit scheme  : {t_impl:8.4f} s  ({t_impl / steps * 1e9:6.1f} ns per configuration-step)"
          f"  = {t_impl / t_paper:.2f} x the paper scheme")
    print(f"NumPy batched peer (paper scheme, np.linalg.solve on stacked matrices): {t_np:8.3f} s")
    print(f"speed-up over the NumPy peer (paper scheme): {t_np / t_paper:7.1f} x")
    print(f"max |cranelib - NumPy| / max|w| (same scheme): {diff:.2e}")
    print(f"paper reports ~800 s for 1000 simulations: ratio {800.0 / (t_paper * 1000 / a.samples):.0f} x")
    res = dict(samples=a.samples, repeat=a.repeat, t_paper=t_paper, t_implicit=t_impl, t_numpy=t_np, t_one=t_one,
               t_cold=t_cold, diff=diff, ns_per_config_step=t_paper / steps * 1e9)
    write_results(a.out, "simulation", res)
    return res


if __name__ == "__main__":
    main()
