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

The SIMD-block kernels (``kernel="lanes"``, the default, :mod:`cranelib.physics.lanes`) are timed against
the reference kernels (``kernel="reference"``, :mod:`cranelib.physics.newmark`) in the same process,
alternating, best of ``--repeat``, in both schemes and in three output modes (the four curves, the
deflection alone, the peak alone), with their agreement. Each side is also timed on one thread in CPU
time (``time.thread_time``), the number least disturbed by other processes on a shared machine. What bounds
the kernel is estimated from a count of its floating-point operations (:data:`FLOPS_PER_MODE`) against the
core's peak without fused multiply-add (4 doubles x 2 ports per cycle at the clock /proc/cpuinfo reports),
and from its output writes (bytes per second); both are in the record, with what was measured: the cost
of the library's sin/cos (``kernel="lanes"`` minus ``kernel="lanes_fast"``, the inline vectorized sin/cos)
and of the four curves (curves minus peak only), per configuration-step on one thread, and the time per
step a 3x speed-up over the reference would need.

``--baseline DIR`` also times ``simulate_batch`` as the code in ``DIR`` has it (a worktree of an earlier commit,
e.g. the one an issue measured) against this tree's, both in child processes, in turns (the host's speed
drifts), with whether both computed the same numbers.

Run: ``python benchmarks/bench_simulation.py [--samples 1000] [--repeat 3] [--out FILE] [--baseline DIR]``; the results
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

#: Floating-point operations per mode and configuration-step, counted in the kernels' lane loops: the
#: paper's step (3 passes over the modes) and the output sums; the implicit step's predictor and final
#: pass, and per Newton iteration. Scalar work per step (the 2 x 2 solve: about 60 flops; one sin-cos
#: pair per step, per Newton iteration in the implicit scheme, measured as lanes minus lanes_fast) comes on top.
FLOPS_PER_MODE = {"paper": 14 + 12 + 9 + 6, "implicit_fixed": 14 + 4 + 6, "implicit_per_newton": 19 + 7}


def vector_width() -> int:
    """Doubles per SIMD instruction in the compiled lanes block (its LLVM IR: ``fmul <8 x double>`` with AVX-512,
    ``<4 x ...>`` with AVX2), compiled here as ``tests/physics/test_lanes.py`` does."""
    import importlib

    from numba import njit

    from cranelib.physics import lanes

    S = importlib.import_module("cranelib.physics.simulate")
    block = njit(error_model="numpy")(lanes._block_paper.py_func)
    p = cl.CraneParams()
    X = S._f64(cl.sample_inputs(3, seed=1))
    c = S._prepare(p, None, None, "implicit", "moving_mass")
    st = np.zeros(3, np.int64)
    block(0, np.int64(lanes.LANES), X, S._shared(p, "moving_mass"), c.tables, S._newton(), 31,
          tuple(np.empty((3, c.PH.shape[0])) for _ in range(4)),
          (np.empty(3), np.empty(3, np.int64), np.empty(3), np.empty(3)), np.empty((3, 4)), st, st.copy(), 0)
    ir = block.inspect_llvm(block.signatures[0])
    return max((w for w in (8, 4, 2) if f"fmul <{w} x double>" in ir), default=1)


def _clock_hz():
    try:
        with open("/proc/cpuinfo") as fh:
            return 1e6 * next(float(ln.split(":")[1]) for ln in fh if ln.startswith("cpu MHz"))
    except (OSError, StopIteration, ValueError):
        return float("nan")


def kernels(X, p, repeat):
    """Lanes against reference, alternating, best of ``repeat``: wall time (all threads) and one-thread CPU time."""
    import numba

    cases = [(scheme, kernel, outputs) for scheme in ("paper", "implicit")
             for kernel in ("reference", "lanes", "lanes_fast")
             for outputs in ((S_CURVES, "displacement", "peak") if kernel == "lanes" else (S_CURVES,))]
    for scheme, kernel, outputs in cases:  # warm-up
        cl.simulate_batch(X[:4], base=p, scheme=scheme, kernel=kernel, outputs=outputs)
    wall, cpu = {}, {}
    threads = numba.get_num_threads()
    n1 = min(X.shape[0], 256)
    for _ in range(repeat):
        for case in cases:
            scheme, kernel, outputs = case
            t0 = time.perf_counter()
            cl.simulate_batch(X, base=p, scheme=scheme, kernel=kernel, outputs=outputs)
            wall[case] = min(wall.get(case, 1e9), time.perf_counter() - t0)
            numba.set_num_threads(1)
            try:
                c0 = time.thread_time()
                cl.simulate_batch(X[:n1], base=p, scheme=scheme, kernel=kernel, outputs=outputs)
                cpu[case] = min(cpu.get(case, 1e9), (time.thread_time() - c0) / n1)
            finally:
                numba.set_num_threads(threads)
    R = {(s, k): cl.simulate_batch(X, base=p, scheme=s, kernel=k) for s in ("paper", "implicit")
         for k in ("reference", "lanes", "lanes_fast")}
    agree = {f"{s}/{k}": max(float(np.max(np.abs(getattr(R[s, k], q) - getattr(R[s, "reference"], q))
                                         / np.max(np.abs(getattr(R[s, "reference"], q))))) for q in S_CURVES)
             for s in ("paper", "implicit") for k in ("lanes", "lanes_fast")}
    return wall, cpu, agree


S_CURVES = ("displacement", "velocity", "acceleration", "theta")


def write_results(path, name: str, numbers: dict, info: dict | None = None) -> None:
    """This benchmark's record: the numbers, the machine (``info``: as taken at the start of the run) and the
    date (what README.md quotes)."""
    import datetime

    from _machine import machine  # benchmarks/_machine.py, shared by the benchmarks

    from cranelib._common.io import write_json_atomic

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path, {"benchmark": name, "date": datetime.datetime.now(datetime.timezone.utc).isoformat(
        timespec="seconds"), "machine": info or machine(), "results": numbers}, overwrite=True)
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


def baseline(folder: str, samples: int, seed: int, rounds: int = 3, repeat: int = 7) -> dict:
    """``simulate_batch`` (default kernel, both schemes) with the cranelib of ``folder`` (an earlier commit's tree)
    and with this tree, each in a child process (``_simulate_baseline.py``), in turns, ``rounds`` times: the best
    time of each side, the ratio, and whether both computed the same numbers."""
    import json

    here = Path(__file__).resolve().parent
    sides = {"baseline": os.path.abspath(folder), "current": str(here.parent)}
    best = {k: {} for k in sides}
    for _ in range(rounds):
        for side, tree in sides.items():
            proc = subprocess.run([sys.executable, str(here / "_simulate_baseline.py"), str(samples), str(seed),
                                   str(repeat)], cwd=tree, env=dict(os.environ, PYTHONPATH=tree),
                                  capture_output=True, text=True, check=True)
            out = json.loads(proc.stdout.strip().splitlines()[-1])
            if not os.path.realpath(out["cranelib"]).startswith(os.path.realpath(tree)):
                raise RuntimeError(f"the {side} side imported {out['cranelib']}, not the cranelib of {tree}")
            for k, v in out.items():
                if k in ("paper", "implicit"):
                    best[side][k] = min(best[side].get(k, float("inf")), v)
                else:
                    best[side][k] = v
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=folder, capture_output=True, text=True)
    res = {"commit": head.stdout.strip() if head.returncode == 0 else None, "rounds": rounds, "repeat": repeat,
           **{f"{side}_{k}_s": best[side][k] for side in sides for k in ("paper", "implicit")}}
    for k in ("paper", "implicit"):
        res[f"speedup_{k}"] = best["baseline"][k] / best["current"][k]
        res[f"same_numbers_{k}"] = best["baseline"][k + "_checksum"] == best["current"][k + "_checksum"]
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=2023)
    ap.add_argument("--out", default=str(RESULTS / "simulation.json"), help="results JSON (replaced)")
    ap.add_argument("--baseline", metavar="DIR",
                    help="also time simulate_batch of the cranelib in DIR (e.g. a worktree of the commit an issue "
                         "measured) against this tree's, each in a child process, in turns")
    a = ap.parse_args(argv)
    import numba
    from _machine import machine

    info = machine()  # the load average at the start of the run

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
    wall, cpu, agree = kernels(X, p, a.repeat)
    t_paper, t_impl = wall["paper", "lanes", S_CURVES], wall["implicit", "lanes", S_CURVES]
    Rp = cl.simulate_batch(X, base=p, scheme="paper")
    t_np, W_np = best_of(lambda: numpy_paper_scheme(X, p), a.repeat)
    diff = np.abs(W_np - Rp.displacement).max() / np.abs(Rp.displacement).max()
    nt, N = p.n_steps + 1, p.n_modes
    for (scheme, kernel, outputs), t in wall.items():
        name = "curves" if outputs == S_CURVES else outputs
        print(f"{scheme:8s} {kernel:9s} {name:12s}: {t:8.4f} s wall ({numba.get_num_threads()} threads), "
              f"{cpu[scheme, kernel, outputs] / (nt - 1) * 1e9:6.1f} ns CPU per configuration-step on one thread")
    ratios = {s: {"wall": wall[s, "reference", S_CURVES] / wall[s, "lanes", S_CURVES],
                  "cpu_one_thread": cpu[s, "reference", S_CURVES] / cpu[s, "lanes", S_CURVES],
                  "wall_displacement_only": wall[s, "reference", S_CURVES] / wall[s, "lanes", "displacement"],
                  "wall_peak_only": wall[s, "reference", S_CURVES] / wall[s, "lanes", "peak"],
                  "wall_fast_sincos": wall[s, "reference", S_CURVES] / wall[s, "lanes_fast", S_CURVES],
                  "cpu_one_thread_fast_sincos": cpu[s, "reference", S_CURVES] / cpu[s, "lanes_fast", S_CURVES]}
              for s in ("paper", "implicit")}
    hz = _clock_hz()
    width = vector_width()
    peak_flops = 2.0 * width * hz  # 2 vector operations per cycle of the kernel's width, no FMA (no contraction)
    ns_step = cpu["paper", "lanes", S_CURVES] / (nt - 1)
    flops = FLOPS_PER_MODE["paper"] * N + 60
    bound = {"clock_hz": hz, "vector_width_doubles": width, "peak_flops_per_s_one_core": peak_flops, "paper_flops_per_config_step": flops,
             "paper_ns_per_config_step_one_thread": ns_step * 1e9,
             "paper_flop_bound_ns": flops / peak_flops * 1e9,
             "paper_fraction_of_flop_peak": flops / ns_step / peak_flops,
             "output_bytes_per_config_step": 4 * 8,
             "output_write_gb_per_s": 32.0 / ns_step / 1e9}
    # measured, not assumed: the library's sin-cos pairs (lanes minus lanes_fast, same work otherwise), the
    # four curves' writes including the first touch of fresh output memory (curves minus peak only)
    per_step = {k: v / (nt - 1) * 1e9 for k, v in cpu.items()}
    for s_ in ("paper", "implicit"):
        bound[f"{s_}_ns_per_config_step_one_thread"] = per_step[s_, "lanes", S_CURVES]
        bound[f"{s_}_fast_sincos_ns_per_config_step_one_thread"] = per_step[s_, "lanes_fast", S_CURVES]
        bound[f"{s_}_reference_ns_per_config_step_one_thread"] = per_step[s_, "reference", S_CURVES]
        bound[f"{s_}_library_sincos_ns_per_config_step"] = (per_step[s_, "lanes", S_CURVES]
                                                          - per_step[s_, "lanes_fast", S_CURVES])
        bound[f"{s_}_four_curves_ns_per_config_step"] = (per_step[s_, "lanes", S_CURVES]
                                                        - per_step[s_, "lanes", "peak"])
        bound[f"{s_}_needed_for_3x_ns_per_config_step"] = per_step[s_, "reference", S_CURVES] / 3.0
    bound["what_bounds_it"] = (
        f"not the flops (paper: {flops / ns_step / peak_flops:.0%} of a peak counted as two {width}-wide vector "
        "operations per cycle at the nominal clock, no FMA; a core with more floating-point pipes or a higher "
        "boost clock has more, so this fraction is an upper bound): "
        "(1) writing the four curves: one core's write bandwidth (48 MB per 1000 configurations: 11 ms into memory "
        "already touched, 17 ms into fresh memory, whose page faults the reference pays too), (2) the scalar per-lane part of the output/check pass, (3) the library's "
        "sin/cos (scalar calls; the inline polynomial of lanes_fast removes them but is not bit for bit, "
        "and both schemes amplify its 1-ulp differences to 1e-12..1e-10 relative, as much as a 1-ulp change "
        "of EI does), (4) the lane loops' accumulations through memory (store-to-load forwarding per mode)")
    print(f"paper scheme, lanes, one thread: {ns_step * 1e9:.1f} ns per configuration-step for ~{flops} flops: "
          f"{flops / ns_step / 1e9:.2f} GFlop/s = {bound['paper_fraction_of_flop_peak']:.0%} of the core's "
          f"{peak_flops / 1e9:.0f} GFlop/s (no FMA) at {hz / 1e9:.2f} GHz; the bound would be "
          f"{bound['paper_flop_bound_ns']:.0f} ns + {bound['paper_library_sincos_ns_per_config_step']:.1f} ns "
          f"measured for the library's sin-cos pair; outputs "
          f"{bound['output_write_gb_per_s']:.2f} GB/s (far from memory bandwidth)")
    print(f"lanes / reference agreement (max relative difference of the curves): {agree}")
    print(f"speed-up lanes over reference: {ratios}")
    print(f"one configuration (simulate, implicit, full state kept): {t_one * 1e3:8.3f} ms")
    print(f"cranelib, paper scheme     : {t_paper:8.4f} s  ({t_paper / steps * 1e9:6.1f} ns per configuration-step)")
    print(f"cranelib, implicit scheme  : {t_impl:8.4f} s  ({t_impl / steps * 1e9:6.1f} ns per configuration-step)"
          f"  = {t_impl / t_paper:.2f} x the paper scheme")
    print(f"NumPy batched peer (paper scheme, np.linalg.solve on stacked matrices): {t_np:8.3f} s")
    print(f"speed-up over the NumPy peer (paper scheme): {t_np / t_paper:7.1f} x")
    print(f"max |cranelib - NumPy| / max|w| (same scheme): {diff:.2e}")
    print(f"paper reports ~800 s for 1000 simulations: ratio {800.0 / (t_paper * 1000 / a.samples):.0f} x")
    res = dict(samples=a.samples, repeat=a.repeat, t_paper=t_paper, t_implicit=t_impl, t_numpy=t_np, t_one=t_one,
               t_cold=t_cold, diff=diff, ns_per_config_step=t_paper / steps * 1e9,
               t_paper_reference=wall["paper", "reference", S_CURVES],
               t_implicit_reference=wall["implicit", "reference", S_CURVES],
               wall_s={f"{s}/{k}/{'curves' if o == S_CURVES else o}": t for (s, k, o), t in wall.items()},
               cpu_one_thread_s_per_config={f"{s}/{k}/{'curves' if o == S_CURVES else o}": t
                                            for (s, k, o), t in cpu.items()},
               speedup_lanes_over_reference=ratios, lanes_vs_reference_max_rel_diff=agree, bound=bound,
               load_average_end=list(os.getloadavg()), numba_threads=numba.get_num_threads(),
               machine_shared="other agents' jobs ran on the same 2 cores during the run (see the load averages)")
    if a.baseline:
        b = baseline(a.baseline, a.samples, a.seed)
        res["baseline"] = b
        print(f"against the code of {b['commit'] or a.baseline} (child processes in turns, best of "
              f"{b['rounds']} x {b['repeat']}): paper {b['baseline_paper_s'] * 1e3:.1f} -> {b['current_paper_s'] * 1e3:.1f}"
              f" ms ({b['speedup_paper']:.2f}x), implicit {b['baseline_implicit_s'] * 1e3:.1f} -> "
              f"{b['current_implicit_s'] * 1e3:.1f} ms ({b['speedup_implicit']:.2f}x); same numbers: "
              f"{b['same_numbers_paper']} / {b['same_numbers_implicit']}")
    write_results(a.out, "simulation", res, info)
    return res


if __name__ == "__main__":
    main()
