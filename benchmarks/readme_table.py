"""Write README.md's speed section from the benchmarks' own records (benchmarks/results/*.json).

No timing in README.md is typed by hand: this script renders the section between the markers
``<!-- speed:begin -->`` and ``<!-- speed:end -->`` from the JSON files the benchmarks write, with the
machine and the date of each run. ``tests/test_readme.py`` checks that the section is what this script
renders from the committed records.

Run: ``python benchmarks/readme_table.py`` (rewrites README.md) or ``--check`` (exit 1 if out of date).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
BEGIN, END = "<!-- speed:begin -->", "<!-- speed:end -->"


def _g(x: float) -> str:
    """A small relative difference: ``0`` or two significant digits."""
    return "0" if x == 0 else f"{x:.1e}"


def _t(seconds: float) -> str:
    return f"{seconds * 1e3:.3g} ms" if seconds < 1 else f"{seconds:.3g} s"


def _machine(rec: dict) -> str:
    m = rec["machine"]
    load = f", load {m['load_1min']:.1f}" if m.get("load_1min") is not None else ""
    return f"{rec['date'][:10]}, {m['cpu']}, {m['cores']} cores{load}"


def _uq(rec: dict) -> list[str]:
    mc, sb = rec["monte_carlo"], rec["sobol"]
    scaled = " (direct scaled from {:,} runs)".format(mc["direct_runs"]) if mc.get("direct_scaled") else ""
    return [
        f"| {mc['surrogate_runs']:,} evaluations for UQ | surrogate {_t(mc['surrogate_s'])} | direct solver "
        f"{_t(mc['direct_s_scaled_to_surrogate_runs'])}{scaled}: {mc['ratio_direct_over_surrogate_per_run']:.1f}x "
        "the surrogate per run | |",
        f"| Sobol study ({sb['direct']['n_runs']:,} runs each, SALib) | surrogate {_t(sb['surrogate']['total_s'])} "
        f"| direct {_t(sb['direct']['total_s'])} ({sb['ratio_direct_over_surrogate_total']:.1f}x) | |",
    ]


def _surrogates(rec: dict) -> list[str]:
    runs = [r for r in rec["runs"] if r["n_train"] == max(x["n_train"] for x in rec["runs"])]
    by = {r["method"]: r for r in runs}
    paper = by["cranelib lm-mlp"]
    fast = by.get("cranelib lm-mlp-fast")
    best = max(runs, key=lambda r: r["r2_fluctuation"])
    peers = [r for r in runs if not r["method"].startswith("cranelib")]
    peer = ", ".join(f"{r['method']} fluctuation R² {r['r2_fluctuation']:.5f} in {_t(r['fit_s'])}" for r in peers)
    n = paper["n_train"]
    rows = []
    if fast is not None:
        sk = next((r for r in peers if r["method"].startswith("sklearn PCA+MLP")), None)
        alone = ""
        if sk is not None and "train_s" in fast:
            alone = (f" (the network's training alone {_t(fast['train_s'])}, scikit-learn MLP's "
                     f"{_t(sk['train_s'])})")
        rows.append(f"| surrogate training on {n} curves, the default (`lm-mlp-fast`: the paper's network, our LM) | "
                    f"{_t(fast['fit_s'])}{alone}, R² {fast['r2']:.5f}, fluctuation R² {fast['r2_fluctuation']:.5f} "
                    f"| {peer} | |")
    rows += [
        f"| surrogate training on {n} curves, the paper's training (`lm-mlp`, trainlm rules, 3 restarts) | "
        f"{_t(paper['fit_s'])}, R² {paper['r2']:.5f}, fluctuation R² {paper['r2_fluctuation']:.5f} | "
        f"{'' if fast is not None else peer} | ~160 s, R² 0.9997 |",
        f"| best fluctuation R² at {n} curves | {best['method']} {best['r2_fluctuation']:.5f} | | |",
        f"| 1000 surrogate predictions | {_t((fast or paper)['predict_1000_s'])} | "
        f"{_t(paper['predict_1000_s'] / paper['predict_ratio_to_sklearn_mlp'])} (scikit-learn MLP) | < 0.3 s |",
    ]
    return rows


def _sweep(rec: dict) -> list[str]:
    """Rows from every sweep record (``rec["records"]``), the newest record winning at equal size: the throughput
    against one process at the largest size run with the in-process peer; the time and peak memory at the
    largest size run at all, with each kernel run there (and, where the record has one, against the code of an
    earlier commit swept in the same run)."""
    runs = sorted(((r, x) for x in rec["records"] for r in x["runs"]),
                  key=lambda rx: (rx[0]["n_samples"], rx[1].get("date", "")))  # newest last at each size
    exact = [(r, x) for r, x in runs if r.get("kernel", "lanes") in ("lanes", "reference")]
    rows = []
    peered = [(r, x) for r, x in exact if r.get("in_process_s") == r.get("in_process_s") and r.get("in_process_s")]
    if peered:  # (NaN != NaN: runs without the in-process peer are skipped here)
        r, _ = peered[-1]
        rows.append(f"| {r['n_samples']:,} configurations as a Dask sweep ({r['n_tasks']} tasks, LocalCluster) | "
                    f"{_t(r['sweep_s'])} ({r['sweep_per_s']:.0f}/s) | one process {_t(r['in_process_s'])} "
                    f"({r['in_process_per_s']:.0f}/s): sweep at {r['ratio_sweep_over_in_process']:.0%} of its "
                    "throughput | |")
    big, brec = exact[-1]
    same = [r for r in brec["runs"] if r["n_samples"] == big["n_samples"]]  # the kernels of that very run

    def against(r):
        b = r.get("baseline")
        if not b:
            return ""
        code = f"commit {b['commit'][:7]}" if b.get("commit") else "an earlier tree"
        return (f"the same sweep with the code of {code}, {_t(b['compute_s'])} "
                f"({big['n_samples'] / b['compute_s']:.0f}/s): {b['speedup']:.2f}x its throughput")

    rows.append(f"| {big['n_samples']:,} configurations as a Dask sweep ({big['n_tasks']} tasks) | "
                f"{_t(big['sweep_s'])} ({big['sweep_per_s']:.0f}/s); peak memory driver "
                f"{big['driver_peak_rss_bytes'] / 2**20:.0f} MiB, workers "
                f"{max(big['worker_peak_rss_bytes']) / 2**20:.0f} MiB | {against(big)} | |")
    for r in same:
        k = r.get("kernel", "lanes")
        if k in ("lanes", "reference"):
            continue
        d = r.get("covariance_max_rel_diff_to_lanes", float("nan"))
        e = r.get("eigenvalues_max_rel_diff_to_lanes", float("nan"))
        agree = ("covariance and first 20 eigenvalues identical to the exact kernel's in this run" if d == 0 and e == 0
                 else f"covariance within {d:.1g}, first 20 eigenvalues within {e:.1g} of the exact kernel's")
        rows.append(f"| the same sweep with `kernel=\"{k}\"` (inline sin/cos, not bit for bit in general) | "
                    f"{_t(r['sweep_s'])} ({r['sweep_per_s']:.0f}/s); {agree} | {against(r)} | |")
    return rows


def _machine_uq(rec: dict) -> dict:  # the record of benchmarks/_machine.py
    m = rec["machine"]
    return {"date": rec["date"], "machine": {"cpu": m.get("cpu_model", "?"), "cores": m.get("cpus", "?"),
                                             "load_1min": (m.get("load_average_start") or [None])[0]}}


def _simulation(rec: dict) -> list[str]:
    r = rec["results"]
    n = r["samples"]
    per1000 = r["t_paper"] * 1000 / n
    rows = [
        f"| {n} simulations, paper scheme (Eq. 7) | {_t(r['t_paper'])} ({r['ns_per_config_step']:.0f} ns per "
        f"configuration-step) | batched NumPy Newmark of the same scheme {_t(r['t_numpy'])} "
        f"({r['t_numpy'] / r['t_paper']:.0f}x slower; agreement {r['diff']:.0e}) | ~800 s "
        f"({800 / per1000:.0f}x ours) |",
        f"| {n} simulations, implicit scheme (default) | {_t(r['t_implicit'])} "
        f"({r['t_implicit'] / r['t_paper']:.2f}x the paper scheme) | | |",
    ]
    if "speedup_lanes_over_reference" in r:
        sp = r["speedup_lanes_over_reference"]
        rows += [
            f"| SIMD-block kernels (`kernel=\"lanes\"`, default) over the reference kernels, {n} simulations | "
            f"paper {sp['paper']['wall']:.2f}x wall, {sp['paper']['cpu_one_thread']:.2f}x CPU on one thread; "
            f"implicit {sp['implicit']['wall']:.2f}x wall, {sp['implicit']['cpu_one_thread']:.2f}x CPU on one "
            f"thread; deflection alone {sp['paper']['wall_displacement_only']:.2f}x / "
            f"{sp['implicit']['wall_displacement_only']:.2f}x | reference kernels {_t(r['t_paper_reference'])} "
            f"(paper), {_t(r['t_implicit_reference'])} (implicit); identical numbers | |",
            f"| the same with the inline sin/cos (`kernel=\"lanes_fast\"`, not bit for bit) | "
            f"paper {sp['paper']['wall_fast_sincos']:.2f}x wall, implicit {sp['implicit']['wall_fast_sincos']:.2f}x "
            f"wall | largest difference from the reference {_g(r['lanes_vs_reference_max_rel_diff']['paper/lanes_fast'])}"
            f" (paper), {_g(r['lanes_vs_reference_max_rel_diff']['implicit/lanes_fast'])} (implicit), of the "
            "largest value of each of the four curves over the batch | |",
        ]
    if "baseline" in r:
        b = r["baseline"]
        same = "identical numbers" if b["same_numbers_paper"] and b["same_numbers_implicit"] else "numbers differ"
        rows.append(f"| `simulate_batch`, {n} simulations, against the code of commit {(b['commit'] or '?')[:7]} "
                    f"(child processes in turns) | paper {b['speedup_paper']:.2f}x, implicit "
                    f"{b['speedup_implicit']:.2f}x | {_t(b['baseline_paper_s'])} (paper), "
                    f"{_t(b['baseline_implicit_s'])} (implicit); {same} | |")
    rows += [
        f"| one `simulate` (implicit, full state kept) | {_t(r['t_one'])} | | |",
        f"| first `simulate` in a new process (compiled code cached) | {_t(r['t_cold'])} | | |",
    ]
    return rows


def _reliability(rec: dict) -> list[str]:
    rows = []
    for r in rec["rows"]:
        ref, dis, act, peer = r["reference"], r["direct_is_10pc"], r["active"], r["uqpy_akmcs"]
        p = (f"UQpy AK-MCS, same {peer['n_direct']} runs: {peer['error_vs_reference']:+.1%}, {_t(peer['seconds'])}"
             if "prob" in peer else f"UQpy: {peer.get('skipped', 'not run')}")
        rows.append(f"| P(u_max > {r['limit']:g} m) = {ref['prob']:.3g} (reference: direct IS, {ref['n_direct']:,} runs) "
                    f"| active learning {act['error_vs_reference']:+.1%} with {act['n_direct']} direct runs, "
                    f"{_t(act['seconds'])} | direct IS to 10 %: {dis['n_direct']:,} runs, {_t(dis['seconds'])} "
                    f"({r['direct_runs_ratio_is_over_active']:.0f}x the runs); {p} | |")
    return rows


def _tails(rec: dict) -> list[str]:
    """One row per variant of every tail-study record (a later record replaces a variant's earlier rows)."""
    by = {}
    for r in rec["records"]:
        for name, row in (r.get("summary") or {}).items():
            if not name.startswith("_"):
                by[name] = (row, r["settings"])
    rows = []
    for name, (row, st) in by.items():
        ks, tg = row["ks_daf"], row["targets"]
        alone = row.get("ks_daf_truncation")
        alone = f", KL order alone {alone['median']:.3g}" if alone else ""
        band = row.get("band_coverage")
        band = f"; stated 95 % band covers {100 * band:.1f} % of held-out curve points" if band is not None else ""
        rows.append(f"| tails: `{name}` on {row['n_replicates']} replicates of {st['n_train']} curves | DAF KS median "
                    f"{ks['median']:.3g}, worst {ks['worst']:.3g}{alone}; below 0.01 in {100 * tg['ks_daf']:.0f} %, all 8 "
                    f"limits inside in {100 * tg['exceedance']:.0f} %, 99.9 % quantile inside in {100 * tg['q999']:.0f} % "
                    f"of replicates{band} | the direct solver, {st['n_direct']:,} runs (seed 11) | |")
    return rows


def _minutes(seconds: float) -> str:
    m, s = divmod(round(seconds), 60)
    return f"{m} min {s:02d} s" if m else f"{s} s"


def _book(rec: dict) -> list[str]:
    """The README's main command: the book from an empty cache against a rebuild with nothing changed."""
    c, w = rec["cold"], rec["rebuild"]
    longest = max(c["chapters_s"], key=c["chapters_s"].get)
    cpu = c["chapters_cpu_s"].get(longest)
    own = f", CPU {cpu['user'] + cpu['system']:.0f} s" if cpu else ""
    return [f"| `make book` ({rec['profile']} profile, {rec['jobs']} jobs) from an empty cache | "
            f"{_minutes(c['wall_s'])} (CPU {c['cpu_user_s'] + c['cpu_system_s']:.0f} s; the longest chapter "
            f"{longest.split('/')[-1]} {_minutes(c['chapters_s'][longest])}{own}) | rebuild with nothing changed "
            f"{_minutes(w['wall_s'])} ({w['n_reused']} of {w['n_chapters']} chapters reused) | |"]


def _first_minute(rec: dict) -> list[str]:
    """A fresh environment's first minute: import, first simulate and simulate_batch, against the code before."""
    m, rows, n = rec["summary"], [], rec["rows"]
    before = f"the code of commit {rec['before']}" if rec.get("before") else "no peer"

    def runs(who, sc):
        key = f"{who}.{sc}."
        if key + "simulate_s" not in m:
            return ""
        cpu = f", the process's CPU {_t(m[key + 'process_cpu_s'])}" if key + "process_cpu_s" in m else ""
        return (f"import {_t(m[key + 'import_s'])}, simulate {_t(m[key + 'simulate_s'])}, batch "
                f"{_t(m[key + 'batch_s'])} (load {m[key + 'load_1min']:.1f}{cpu})")

    imp = rec["importtime"]
    peer = f"{before}: {_t(imp['peer']['cranelib_s'])}" if "peer" in imp else ""
    rows.append(f"| `import cranelib` (`python -X importtime`, median of {imp['after']['runs']}; load "
                f"{imp['after']['load_1min']:.1f}) | {_t(imp['after']['cranelib_s'])} | {peer} | |")
    what = (f"a new process: `import cranelib`, first `simulate` (it imports numba now, the import did before), first "
            f"`simulate_batch` ({n} rows)")
    rows.append(f"| {what}, after the install's warm-up (`cranelib.warmup()`, {_t(m['after.install.warmup_s'])}) | "
                f"{runs('after', 'after_install')}; a later process {runs('after', 'cached')} | {before}, no warm-up: "
                f"cached {runs('peer', 'cached')} | |")
    rows.append(f"| {what}, nothing compiled (an empty numba cache); after an upgrade of the kernels' sources | "
                f"{runs('after', 'cold')}; upgrade {runs('after', 'upgrade')} | {before}: {runs('peer', 'cold')} | |")
    if "fast_loop" in rec:
        f = rec["fast_loop"]
        rows.append(f"| `pytest -m \"not slow\"` (the fast loop; {f['passed']} passed, load {f['load_1min']:.1f}) | "
                    f"{_minutes(f['wall_s'])} | | |")
    return rows


def _fe(rec: dict) -> list[str]:
    """One FE run (the OpenSees girder) against one modal run, and FE runs as tasks on the sweep's cluster."""
    c = rec["cost"]
    fe, r = c["fe_s"], c["ratio_fe_over_modal20"]
    others = " / ".join(f"{n}: {_t(fe[n])}" for n in fe if n != "40")
    rows = [f"| one run on the OpenSees girder (`cranelib.fe`, 40 elements; {others}) | {_t(fe['40'])} | one modal run "
            f"(N = 20) {_t(c['modal_s']['20'])}: the FE run costs {r['40']:.0f}x | |"]
    d = rec.get("dask")
    if d:
        rows.append(f"| {d['configurations']} FE runs as {d['tasks']} tasks on the sweep's LocalCluster ({d['workers']} "
                    f"workers) | {_t(d['dask_s'])} (CPU per run {_t(d['cpu_per_run_workers_s'])}) | in one process "
                    f"{_t(d['serial_s'])} ({d['speedup']:.2f}x; CPU per run {_t(d['cpu_per_run_serial_s'])}) | |")
    return rows


def _date_of(path: Path) -> str:
    """``YYYY-MM-DD`` of a record named ``<prefix>_<YYYYMMDDTHHMMSSZ>.json`` (records without a date field)."""
    stamp = path.stem.rsplit("_", 1)[-1]
    return f"{stamp[:4]}-{stamp[4:6]}-{stamp[6:8]}"


#: record file (or the newest ``<prefix>_*.json``) -> (script, rows, machine normaliser)
RENDERERS = {"simulation.json": ("`benchmarks/bench_simulation.py`", _simulation, _machine_uq),
             "bench_surrogates_*.json": ("`benchmarks/bench_surrogates.py`", _surrogates, _machine_uq),
             "bench_uq_*.json": ("`benchmarks/bench_uq.py`", _uq, _machine_uq),
             "bench_sweep_*.json": ("`benchmarks/bench_sweep.py`", _sweep, _machine_uq),
             "bench_reliability_*.json": ("`benchmarks/bench_reliability.py`", _reliability, _machine_uq),
             "bench_tails_*.json": ("`benchmarks/bench_tails.py`", _tails, _machine_uq),
             "bench_book_*.json": ("`benchmarks/bench_book.py`", _book, _machine_uq),
             "bench_first_minute_*.json": ("`benchmarks/bench_first_minute.py`", _first_minute, _machine_uq),
             "bench_fe_2*.json": ("`benchmarks/bench_fe.py`", _fe, _machine_uq)}


def _record(pattern: str) -> Path | None:
    files = sorted(RESULTS.glob(pattern))  # timestamped names sort by time
    return files[-1] if files else None


def render() -> str:
    lines = [BEGIN, "", "| what | cranelib | peer in the same run | paper |", "|---|---|---|---|"]
    sources = []
    for pattern, (script, fn, norm) in RENDERERS.items():
        path = _record(pattern)
        if path is None:
            continue
        rec = json.loads(path.read_text())
        rec.setdefault("date", _date_of(path))
        names = [path.name]
        if fn in (_sweep, _tails):  # every sweep / tail record: sizes are run separately (the largest without a peer)
            paths = sorted(RESULTS.glob(pattern))
            rec = dict(rec, records=[json.loads(p.read_text()) for p in paths])
            names = [p.name for p in paths]
        lines += fn(rec)
        where = ", ".join(f"`benchmarks/results/{n}`" for n in names)
        sources.append(f"{script} ({_machine(norm(rec) if norm else rec)}; {where})")
    lines += ["", "Measured by " + "; ".join(sources) + ". Timings vary with the machine's load; rerun the "
              "benchmarks and `python benchmarks/readme_table.py` to refresh this table.", "", END]
    return "\n".join(lines)


def updated(readme: str) -> str:
    i, j = readme.index(BEGIN), readme.index(END) + len(END)
    return readme[:i] + render() + readme[j:]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if README.md is out of date")
    a = ap.parse_args(argv)
    path = ROOT / "README.md"
    text = path.read_text()
    new = updated(text)
    if a.check:
        return 0 if new == text else 1
    path.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
