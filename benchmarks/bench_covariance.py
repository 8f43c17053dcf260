"""The sweep's covariance accumulation against the machine's BLAS and a streaming low-rank sketch (issue 21).

Same process, one BLAS thread and one numba thread (as in a sweep worker), on the sweep's own curves
(``simulate_batch`` of the paper's inputs, nt = 1501). Measured:

* per 1000-curve block: ``xc.T @ xc`` (which NumPy runs as a BLAS ``dsyrk`` and mirrors) and the same product as
  a general ``gemm`` (a copy breaks NumPy's ``A.T @ A`` detection); on blocks of 1000 and of 100 curves the
  library's :meth:`cranelib.kl.covariance.MomentAccumulator.update` (the upper triangle, one compiled pass) against
  the whole-matrix update it replaced (:class:`FullMatrix`), their upper triangles compared bit for bit;
* Frequent Directions (:class:`FrequentDirections`, Liberty 2013; the sketch of the centred, quadrature-weighted
  curves, block means merged by Chan's update, the trace kept exactly) with ``ell`` directions: time per block and
  the largest relative difference of ``Err(p)``, p = 1..20, from the exact accumulation;
* a fixed basis (:class:`FixedBasis`: the first block's ``r`` leading directions, the moments of the projections
  streamed, the trace exact; ``r`` = 100, 200, 400): the same two numbers, and the share of the trace outside the
  basis, which bounds the difference of ``Err(p)``;
* ``--blocks n``: the sweep's block work (simulate, accumulate, QoIs) for ``n`` blocks, today's (all four curves
  kept) against the new one (only the displacement and theta), alternating block by block.

Run: ``python benchmarks/bench_covariance.py [--blocks 20] [--fd-blocks 10]``; the record goes to
``benchmarks/results/bench_covariance_<UTC time>.json`` with the machine and its load.
"""

from __future__ import annotations

import argparse
import datetime
import os
import time

import numpy as np

import cranelib as cl
from _machine import machine  # noqa: E402  (benchmarks/_machine.py)
from cranelib._common.io import write_json_atomic
from cranelib.kl import KLExpansion
from cranelib.kl.covariance import MomentAccumulator, quadrature_weights


class FullMatrix(MomentAccumulator):
    """The update the library had before (the peer): ``xc.T @ xc`` mirrored by NumPy, then
    ``m2_b += outer(delta, delta k)`` and ``m2 += m2_b`` over the whole matrix."""

    def update(self, x):
        nb = x.shape[0]
        mean_b = x.mean(axis=0)
        xc = x - mean_b
        m2_b = xc.T @ xc
        if self.n == 0:
            self.n, self.mean, self.m2 = nb, mean_b, m2_b
            return
        na = self.n
        n = na + nb
        delta = mean_b - self.mean
        m2_b += np.multiply.outer(delta, delta * (na * nb / n))
        self.m2 += m2_b
        self.mean = self.mean + delta * (nb / n)
        self.n = n


class FrequentDirections:
    """Frequent Directions sketch (``ell`` rows kept, shrunk every ``ell`` new rows) of centred weighted curves."""

    def __init__(self, nt, ell, sqrt_w):
        self.ell, self.s = ell, sqrt_w
        self.S, self.n, self.mean, self.trace = np.zeros((0, nt)), 0, np.zeros(nt), 0.0

    def _push(self, rows):
        S = np.vstack([self.S, rows])
        if S.shape[0] <= 2 * self.ell:
            self.S = S
            return
        lam, V = np.linalg.eigh(S @ S.T)
        lam, V = lam[::-1], V[:, ::-1]
        k = self.ell
        scale = np.sqrt(np.maximum(lam[:k] - lam[k], 0.0) / np.maximum(lam[:k], 1e-300))
        self.S = (V[:, :k] * scale).T @ S

    def update(self, x):
        nb = x.shape[0]
        mb = x.mean(axis=0)
        xc = (x - mb) * self.s
        self.trace += float(np.einsum("ij,ij->", xc, xc))
        if self.n:
            na, n = self.n, self.n + nb
            d = np.sqrt(na * nb / n) * (mb - self.mean) * self.s
            self.trace += float(d @ d)
            self._push(d[None, :])
            self.mean, self.n = self.mean + (mb - self.mean) * (nb / n), n
        else:
            self.n, self.mean = nb, mb
        for i in range(0, nb, self.ell):
            self._push(xc[i:i + self.ell])

    def err(self, ps):
        lam = np.linalg.eigvalsh(self.S @ self.S.T)[::-1]
        return np.array([(self.trace - lam[:p].sum()) / self.trace for p in ps])


class FixedBasis:
    """The centred weighted curves projected on ``r`` fixed directions (the leading right singular vectors of the
    first block), their ``r x r`` moments merged by Chan's update, the trace kept exactly. The eigenvalues
    interlace the exact ones (a compression), so ``|Err(p) - exact| <= eps``, the share of the trace outside the
    directions: an a-posteriori bound, printed."""

    def __init__(self, first_block, r, sqrt_w):
        xc = (first_block - first_block.mean(axis=0)) * sqrt_w
        self.Q = np.ascontiguousarray(np.linalg.svd(xc, full_matrices=False)[2][:r].T)
        self.s, self.n, self.mean, self.trace = sqrt_w, 0, np.zeros(first_block.shape[1]), 0.0
        self.m2 = np.zeros((r, r))

    def update(self, x):
        nb = x.shape[0]
        mb = x.mean(axis=0)
        xc = (x - mb) * self.s
        y = xc @ self.Q
        self.trace += float(np.einsum("ij,ij->", xc, xc))
        m2 = y.T @ y
        if self.n:
            na, n = self.n, self.n + nb
            d = (mb - self.mean) * self.s
            dq = d @ self.Q
            m2 += np.multiply.outer(dq, dq * (na * nb / n))
            self.trace += float(d @ d) * (na * nb / n)
            self.mean, self.n = self.mean + (mb - self.mean) * (nb / n), n
        else:
            self.n, self.mean = nb, mb
        self.m2 += m2

    def outside(self):
        return 1.0 - np.trace(self.m2) / self.trace

    def err(self, ps):
        lam = np.linalg.eigvalsh(self.m2)[::-1]
        return np.array([(self.trace - lam[:p].sum()) / self.trace for p in ps])


def _best(f, k=5):
    out = []
    for _ in range(k):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return min(out)


def per_block(x, sizes=(1000, 100)) -> dict:
    """``xc.T @ xc`` (NumPy's ``dsyrk``) and as a general product on a 1000-curve block; the library's update
    (upper triangle) against :class:`FullMatrix` on blocks of each size (chapter 12 uses 100), their upper
    triangles compared bit for bit."""
    nt = x.shape[1]
    xc = x - x.mean(axis=0)
    out = {"numpy_xcT_xc_s": min(_best(lambda: xc.T @ xc, 1) for _ in range(5)),
           "gemm_s": min(_best(lambda: xc.T @ xc.copy(), 1) for _ in range(5))}
    out["gflops_syrk"] = x.shape[0] * nt * nt / out["numpy_xcT_xc_s"] / 1e9
    print(f"per 1000-curve block: xc.T @ xc {out['numpy_xcT_xc_s']:.3f} s ({out['gflops_syrk']:.1f} GFlop/s), "
          f"as gemm {out['gemm_s']:.3f} s", flush=True)
    for size in sizes:
        parts = [x[k:k + size] for k in range(0, x.shape[0], size)]
        a, b = MomentAccumulator(nt), FullMatrix(nt)
        a.update(parts[0])
        b.update(parts[0])
        t = {"library": [], "full_matrix": []}
        for _ in range(3):  # alternating
            for part in parts:
                t["library"].append(_best(lambda: a.update(part), 1))
                t["full_matrix"].append(_best(lambda: b.update(part), 1))
        row = {k: float(np.median(v)) for k, v in t.items()}
        row["upper_identical"] = bool(np.array_equal(np.triu(a.m2), np.triu(b.m2)))
        row["max_rel_diff"] = float(np.abs(a.m2 - b.m2).max() / np.abs(b.m2).max())
        out[f"update_{size}"] = row
        print(f"update of a {size}-curve block: library (upper triangle) {row['library'] * 1e3:.1f} ms, the full "
              f"matrix {row['full_matrix'] * 1e3:.1f} ms ({row['full_matrix'] / row['library']:.2f}x); upper "
              f"triangles identical: {row['upper_identical']} (largest difference {row['max_rel_diff']:.1e} of the largest entry)",
              flush=True)
    return out


def sketches(blocks, t, ells=(32, 64, 128, 200), ranks=(100, 200, 400)) -> list:
    s = np.sqrt(quadrature_weights(t))
    ps = np.arange(1, 21)
    acc = MomentAccumulator(t.size)
    t0 = time.perf_counter()
    for x in blocks:
        acc.update(x)
    t_exact = (time.perf_counter() - t0) / len(blocks)
    exact = KLExpansion.from_moments(acc, t).err(ps)
    rows = [{"method": "exact (MomentAccumulator)", "s_per_block": t_exact, "max_rel_err_diff_p_le_20": 0.0}]
    def measured(name, sketch, **extra):  # time per block of streaming the blocks into it, its Err(p) against the exact
        t0 = time.perf_counter()
        for x in blocks:
            sketch.update(x)
        tf = (time.perf_counter() - t0) / len(blocks)
        rel = np.abs(sketch.err(ps) - exact) / exact
        rows.append({"method": name, "s_per_block": tf, "max_rel_err_diff_p_le_20": float(rel.max()),
                     "at_p": int(ps[rel.argmax()]), **{k: f(sketch) for k, f in extra.items()}})

    for ell in ells:
        measured(f"Frequent Directions, ell = {ell}", FrequentDirections(t.size, ell, s))
    for r_ in ranks:
        measured(f"fixed basis of the first block, r = {r_}", FixedBasis(blocks[0], r_, s),
                 trace_outside=lambda fb: float(fb.outside()))
    for r in rows:
        print(f"{r['method']:32s} {r['s_per_block']:.3f} s per block, exact/this {t_exact / r['s_per_block']:.2f}x, "
              f"max |Err(p) - exact| / exact over p <= 20: {r['max_rel_err_diff_p_le_20']:.1e}"
              + (f" (trace outside the basis {r['trace_outside']:.1e})" if "trace_outside" in r else ""), flush=True)
    return {"err_exact": exact.tolist(), "n_curves": 1000 * len(blocks), "rows": rows}


def block_loop(n_blocks) -> dict:
    base = cl.CraneParams()
    seeds = np.random.SeedSequence(2023).spawn(n_blocks)  # the sweep's block generators (block_seed)
    outs = {"today": ("displacement", "velocity", "acceleration", "theta"), "new": ("displacement", "theta")}
    acc = {k: MomentAccumulator(base.n_steps + 1) for k in outs}
    tim = {k: {"simulate_s": 0.0, "covariance_s": 0.0, "qoi_s": 0.0, "cpu_s": 0.0} for k in outs}
    for b in range(n_blocks):
        X = cl.sample_inputs(1000, np.random.default_rng(seeds[b]))
        for k in (("today", "new") if b % 2 == 0 else ("new", "today")):
            c0, t0 = time.process_time(), time.perf_counter()
            R = cl.simulate_batch(X, base=base, outputs=outs[k])
            t1 = time.perf_counter()
            acc[k].update(R.displacement)
            t2 = time.perf_counter()
            cl.quantities(X, R.displacement, R.t, base=base)
            t3 = time.perf_counter()
            v = tim[k]
            v["simulate_s"] += t1 - t0
            v["covariance_s"] += t2 - t1
            v["qoi_s"] += t3 - t2
            v["cpu_s"] += time.process_time() - c0
    n = 1000 * n_blocks
    for k, v in tim.items():
        v["wall_s"] = v["simulate_s"] + v["covariance_s"] + v["qoi_s"]
        v["per_s"] = n / v["wall_s"]
        print(f"block loop {k:5s} ({', '.join(outs[k])}): {v['per_s']:.0f} configurations/s ({n / v['cpu_s']:.0f}/s of "
              f"CPU); simulate {v['simulate_s']:.1f} s, covariance {v['covariance_s']:.1f} s, QoIs {v['qoi_s']:.1f} s",
              flush=True)
    ratio = tim["today"]["wall_s"] / tim["new"]["wall_s"]
    print(f"throughput new / today: {ratio:.3f} (wall), {tim['today']['cpu_s'] / tim['new']['cpu_s']:.3f} (CPU)")
    return {"n_configurations": n, "outputs": outs, "times": tim, "ratio_new_over_today": ratio,
            "moments_identical": bool(np.array_equal(acc["today"].m2, acc["new"].m2))}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blocks", type=int, default=20, help="blocks of the block-loop comparison (0: skip)")
    ap.add_argument("--fd-blocks", type=int, default=10, help="blocks of curves for the sketch comparison")
    ap.add_argument("--no-json", action="store_true")
    a = ap.parse_args()
    import numba
    from threadpoolctl import threadpool_limits

    numba.set_num_threads(1)
    info = machine()
    t = cl.CraneParams().t
    with threadpool_limits(limits=1):
        blocks = [cl.simulate_batch(cl.sample_inputs(1000, seed=100 + b), outputs=("displacement",)).displacement
                  for b in range(a.fd_blocks)]
        res = {"per_block": per_block(blocks[0]), "sketches": sketches(blocks, t)}
        if a.blocks:
            res["block_loop"] = block_loop(a.blocks)
    info["load_average_end"] = list(os.getloadavg())
    now = datetime.datetime.now(datetime.timezone.utc)
    rec = {"benchmark": "bench_covariance", "date": now.isoformat(timespec="seconds"), "machine": info, **res}
    if not a.no_json:
        folder = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
        os.makedirs(folder, exist_ok=True)
        print("wrote", write_json_atomic(os.path.join(folder, f"bench_covariance_{now:%Y%m%dT%H%M%SZ}.json"), rec))


if __name__ == "__main__":
    main()
