"""Time of the README's main command: the book built from an empty cache, and rebuilt with nothing changed.

Runs ``book/build.py --profile P --output DIR`` (default: the paper profile, 2 jobs) into a fresh temporary folder,
then once more into the same folder (the peer: the executed-notebook cache reuses every chapter). Each build is a
child process timed on the wall clock, its CPU (user and system, with the kernels and workers it waited for) read
from ``os.wait4``; each chapter's wall and CPU time come from the build's own ``logs/timings.json``. The machine
must be otherwise idle for the numbers to mean anything (its load averages are recorded).

Run: ``python benchmarks/bench_book.py [--profile paper] [--jobs 2]``; the record goes to
``benchmarks/results/bench_book_<UTC time>.json``. It takes as long as the build (about ten minutes for the paper
profile on 2 cores).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _machine import machine  # noqa: E402  (benchmarks/_machine.py)
from cranelib._common.io import write_json_atomic

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "book"))
from builder.chapter import wait_with_cpu  # noqa: E402  (book/builder/: the build's own CPU accounting)


def build(profile: str, jobs: int, output: Path) -> dict:
    """One build into ``output``: wall and CPU seconds, and the build's own per-chapter record."""
    cmd = [sys.executable, str(ROOT / "book" / "build.py"), "--profile", profile, "--jobs", str(jobs),
           "--output", str(output)]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = proc.stdout.read()
    rc, cpu = wait_with_cpu(proc)
    wall = time.perf_counter() - t0
    if rc != 0:
        sys.exit(f"bench_book: the build failed (exit {rc}):\n{out[-3000:]}")
    rec = json.loads((output / "_build" / "logs" / "timings.json").read_text())
    reused = sum(1 for v in rec["chapters"].values() if v == 0.0)
    return {"wall_s": wall, "cpu_user_s": cpu["user"], "cpu_system_s": cpu["system"], "html_s": rec["html"],
            "chapters_s": rec["chapters"], "chapters_cpu_s": rec.get("cpu", {}), "n_reused": reused,
            "n_chapters": len(rec["chapters"])}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="paper")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--keep", default=None, help="build into this new folder and keep it (default: a temporary one)")
    ap.add_argument("--no-json", action="store_true")
    a = ap.parse_args()
    info = machine()
    if a.keep:
        folder = Path(a.keep)
        if folder.exists():
            sys.exit(f"bench_book: --keep {a.keep!r} exists; allowed: a folder that does not exist yet")
        folder.mkdir(parents=True)
    else:
        folder = Path(tempfile.mkdtemp(prefix="bench-book-"))
    try:
        cold = build(a.profile, a.jobs, folder)
        print(f"empty cache: {cold['wall_s']:.1f} s wall, CPU {cold['cpu_user_s']:.0f} s user + "
              f"{cold['cpu_system_s']:.0f} s system; HTML {cold['html_s']:.1f} s", flush=True)
        for c, s in sorted(cold["chapters_s"].items(), key=lambda kv: -kv[1]):
            cpu = cold["chapters_cpu_s"].get(c, {})
            print(f"  {c:24s} {s:7.1f} s wall, CPU {cpu.get('user', float('nan')) + cpu.get('system', 0.0):7.1f} s")
        warm = build(a.profile, a.jobs, folder)
        print(f"rebuild with nothing changed: {warm['wall_s']:.1f} s wall ({warm['n_reused']} of "
              f"{warm['n_chapters']} chapters reused), {cold['wall_s'] / warm['wall_s']:.0f}x faster", flush=True)
    finally:
        if not a.keep:
            shutil.rmtree(folder, ignore_errors=True)
    info["load_average_end"] = list(os.getloadavg())
    now = datetime.datetime.now(datetime.timezone.utc)
    res = {"benchmark": "bench_book", "date": now.isoformat(timespec="seconds"), "machine": info,
           "profile": a.profile, "jobs": a.jobs, "cold": cold, "rebuild": warm}
    if not a.no_json:
        path = write_json_atomic(ROOT / "benchmarks" / "results" / f"bench_book_{now:%Y%m%dT%H%M%SZ}.json", res)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
