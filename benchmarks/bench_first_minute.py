"""The first minute of a fresh environment: ``import cranelib``, the first ``simulate`` and ``simulate_batch`` (issue 33).

Every measurement runs in a child process on a copy of the package (no ``__pycache__``, as a fresh clone) with its
own ``NUMBA_CACHE_DIR``, empty at the start:

* ``cold``: nothing compiled (what a first run found before the install warmed the cache);
* ``install``: :func:`cranelib.warmup` (what ``make venv`` runs), its time;
* ``after_install``: the first process after it, and ``cached``: a later one;
* ``upgrade``: the kernels' sources changed (their timestamps bumped: numba's cache no longer matches), the first
  process after it, without a new warm-up: it compiles again, and says so on stderr.

Each process times ``import cranelib``, the first ``simulate()`` (the paper's mean configuration, implicit
scheme) and the first ``simulate_batch`` (``--rows`` sampled inputs, implicit scheme, the default lanes kernel)
and keeps its stderr lines (the compile notice); its CPU time (user + system) is recorded too, the fairer measure of
the compile work on a loaded machine. The peer, measured in turns with it (round after round,
alternating), is the package as it was before this change (``--before``, a git revision: both schemes in one
compiled kernel, numba and scipy imported with cranelib, no warm-up): its ``cold`` and ``cached``. Finally
``python -X importtime -c "import cranelib"`` of both, the cumulative time of ``cranelib`` and of its heaviest
imports (median of ``--imports`` runs).

The machine is shared: every child records the 1-minute load average before it starts; the medians are over the
rounds. Run: ``python benchmarks/bench_first_minute.py [--rounds 2] [--rows 100] [--before cea11c4]``; the record goes
to ``benchmarks/results/bench_first_minute_<UTC time>.json``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _machine import machine  # noqa: E402  (benchmarks/_machine.py)

ROOT = Path(__file__).resolve().parent.parent
BEFORE = "cea11c4"  # the commit before issue 33's first-minute work

CHILD = """
import json, sys, time
t0 = time.perf_counter()
import cranelib as cl
t1 = time.perf_counter()
numba_at_import = "numba" in sys.modules
cl.simulate()
t2 = time.perf_counter()
cl.simulate_batch(cl.sample_inputs({rows}, seed=1))
t3 = time.perf_counter()
print(json.dumps({{"import_s": t1 - t0, "simulate_s": t2 - t1, "batch_s": t3 - t2,
                   "numba_at_import": numba_at_import}}))
"""
WARMUP = "import time, cranelib as cl; t = time.perf_counter(); cl.warmup(); print(time.perf_counter() - t)"


def _copy(rev: str | None, dest: Path) -> Path:
    """The package (this tree's, or git revision ``rev``'s) copied to ``dest``/cranelib, without caches."""
    if rev is None:
        shutil.copytree(ROOT / "cranelib", dest / "cranelib", ignore=shutil.ignore_patterns("__pycache__", "*.nb[ic]"))
    else:
        dest.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "cranelib"], capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", str(dest)], input=archive.stdout, check=True)
    return dest


def _env(src: Path, cache: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR", "PYTHONDONTWRITEBYTECODE")}
    return dict(env, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache))


_CPU = []  # the last child's CPU time (user + system, s): less sensitive to the machine's load than its wall time


def _run(code: str, env: dict, cwd: Path) -> tuple[str, str, float, float]:
    load = os.getloadavg()[0]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=cwd, timeout=1800)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    _CPU[:] = [(r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)]
    if r.returncode != 0:
        raise RuntimeError(f"child failed ({r.returncode}):\n{r.stderr[-3000:]}")
    return r.stdout, r.stderr, wall, load


def _first(env, cwd, rows) -> dict:
    out, err, wall, load = _run(CHILD.format(rows=rows), env, cwd)
    rec = json.loads(out.strip().splitlines()[-1])
    rec.update(process_s=wall, process_cpu_s=_CPU[0], load_1min=load,
               stderr=[ln for ln in err.splitlines() if ln.strip()])
    return rec


def _bump_kernel_sources(src: Path) -> None:
    """An upgrade as numba sees it: the kernels' sources are newer than its cache (their stamps no longer match)."""
    later = time.time() + 10.0
    for name in ("physics/newmark.py", "physics/lanes.py", "physics/model.py", "kl/covariance.py"):
        path = src / "cranelib" / name
        if path.exists():
            os.utime(path, (later, later))


def round_after(work: Path, rows: int) -> dict:
    """One round of the package of this tree: cold, install, after the install, cached, upgrade."""
    src, cache = _copy(None, work / "after"), work / "after-cache"
    env = _env(src, cache)
    res = {"cold": _first(env, work, rows)}
    shutil.rmtree(cache)
    out, err, wall, load = _run(WARMUP, env, work)
    res["install"] = {"warmup_s": float(out.strip().splitlines()[-1]), "process_s": wall, "load_1min": load,
                      "stderr": [ln for ln in err.splitlines() if ln.strip()]}
    res["after_install"] = _first(env, work, rows)
    res["cached"] = _first(env, work, rows)
    _bump_kernel_sources(src)
    res["upgrade"] = _first(env, work, rows)
    return res


def round_before(work: Path, rev: str, rows: int) -> dict:
    """One round of the peer: cold, then cached (no warm-up existed)."""
    src, cache = _copy(rev, work / "before"), work / "before-cache"
    env = _env(src, cache)
    return {"cold": _first(env, work, rows), "cached": _first(env, work, rows)}


def importtime(src: Path, cache: Path, cwd: Path, runs: int) -> dict:
    """``python -X importtime -c "import cranelib"``: cranelib's cumulative time and the heaviest imports (median)."""
    env = _env(src, cache)
    totals, parts = [], {}
    for _ in range(runs):
        r = subprocess.run([sys.executable, "-X", "importtime", "-c", "import cranelib"], capture_output=True,
                           text=True, env=env, cwd=cwd, timeout=300)
        rows = []
        for ln in r.stderr.splitlines():
            if ln.startswith("import time:") and "|" in ln and "cumulative" not in ln:
                _, cum, name = ln.split("|")
                rows.append((name.rstrip(), int(cum)))
        totals.append(next(c for n, c in reversed(rows) if n.strip() == "cranelib") / 1e6)
        for n, c in rows:
            if n.strip() in ("numpy", "scipy", "scipy.linalg", "numba", "cranelib.kl", "cranelib.physics",
                             "cranelib.inputs"):
                parts.setdefault(n.strip(), []).append(c / 1e6)
    return {"cranelib_s": statistics.median(totals), "runs": runs, "load_1min": os.getloadavg()[0],
            "parts_s": {k: statistics.median(v) for k, v in parts.items()}}


def fast_loop(cache: Path) -> dict:
    """``pytest -m "not slow" -q`` of this tree, on a fresh numba cache warmed first (as ``make test`` does)."""
    env = dict({k: v for k, v in os.environ.items() if k != "PYTHONPATH"}, NUMBA_CACHE_DIR=str(cache),
               PYTHONPATH=str(ROOT))
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import cranelib; cranelib.warmup(kernels=('simulate', 'lanes', "
                    "'reference'))"], env=env, cwd=ROOT, check=True, capture_output=True)
    warm = time.perf_counter() - t0
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-m", "not slow", "-p", "no:cacheprovider"], env=env,
                       cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    tail = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""
    passed = int(tail.split(" passed")[0].split()[-1]) if " passed" in tail else 0
    return {"wall_s": wall, "warmup_s": warm, "returncode": r.returncode, "summary": tail, "passed": passed,
            "load_1min": load, "load_1min_end": os.getloadavg()[0]}


def _median(rounds, scenario, key):
    vals = [r[scenario][key] for r in rounds if scenario in r]
    return statistics.median(vals) if vals else None


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--rows", type=int, default=100, help="rows of the first simulate_batch (default 100)")
    ap.add_argument("--before", default=BEFORE, help="the peer's git revision ('' for none)")
    ap.add_argument("--imports", type=int, default=5, help="runs of python -X importtime per package")
    ap.add_argument("--fast-loop", action="store_true",
                    help="also time `pytest -m 'not slow'` (fresh numba cache, warmed as make test does)")
    ap.add_argument("--no-json", action="store_true")
    a = ap.parse_args(argv)
    res = {"benchmark": "first_minute", "machine": machine(), "rows": a.rows, "before": a.before or None,
           "after": [], "peer": []}
    with tempfile.TemporaryDirectory(prefix="cranelib-first-minute-") as tmp:
        for k in range(a.rounds):
            for who in (("after", "peer") if k % 2 == 0 else ("peer", "after")):  # in turns
                work = Path(tmp) / f"{who}-{k}"
                work.mkdir()
                if who == "after":
                    res["after"].append(round_after(work, a.rows))
                elif a.before:
                    res["peer"].append(round_before(work, a.before, a.rows))
                print(f"round {k + 1}/{a.rounds} {who} done (load {os.getloadavg()[0]:.1f})", flush=True)
        imp = Path(tmp) / "imports"
        res["importtime"] = {"after": importtime(_copy(None, imp / "after"), imp / "c1", imp, a.imports)}
        if a.before:
            res["importtime"]["peer"] = importtime(_copy(a.before, imp / "before"), imp / "c2", imp, a.imports)
        if a.fast_loop:
            res["fast_loop"] = fast_loop(Path(tmp) / "fast-loop-cache")
    res["machine"]["load_average_end"] = list(os.getloadavg())
    summary = {}
    for who, scenarios in (("after", ("cold", "after_install", "cached", "upgrade")), ("peer", ("cold", "cached"))):
        for sc in scenarios:
            for key in ("import_s", "simulate_s", "batch_s", "process_cpu_s", "load_1min"):
                v = _median(res[who], sc, key)
                if v is not None:
                    summary[f"{who}.{sc}.{key}"] = v
    summary["after.install.warmup_s"] = _median(res["after"], "install", "warmup_s")
    res["summary"] = summary
    for k, v in summary.items():
        print(f"{k:34s} {v:8.3f}")
    for who, rec in res["importtime"].items():
        print(f"import cranelib ({who}): {rec['cranelib_s']:.3f} s  parts {json.dumps(rec['parts_s'])}")
    notices = res["after"][0]["cold"]["stderr"] if res["after"] else []
    print("cold run's stderr:", *notices, sep="\n  ")
    if not a.no_json:
        from cranelib._common.io import write_json_atomic

        now = datetime.datetime.now(datetime.timezone.utc)
        path = write_json_atomic(ROOT / "benchmarks" / "results" / f"bench_first_minute_{now:%Y%m%dT%H%M%SZ}.json", res)
        print(f"wrote {path}")
    return res


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
