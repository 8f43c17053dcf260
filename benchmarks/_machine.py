"""The machine a benchmark ran on, recorded beside its numbers (shared by the benchmarks)."""

from __future__ import annotations

import os
import platform


def machine() -> dict:
    """Platform, Python, CPU count and model, and the load average at the start of the run."""
    model = ""
    try:
        with open("/proc/cpuinfo") as fh:
            model = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), "")
    except OSError:
        pass
    return {"platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count(),
            "cpu_model": model, "load_average_start": list(os.getloadavg()), "blas": blas(),
            "note": "timings vary with the machine's load (see the load averages)"}


def blas() -> dict:
    """The BLAS kernels this process runs (threadpoolctl: OpenBLAS's ``architecture``) and the environment
    variables that choose them. Some machines set ``OPENBLAS_CORETYPE`` (here: ``Haswell``, AVX2 kernels, on a
    CPU with AVX-512) for older OpenBLAS builds' sake; the benchmarks run with what they find and say so."""
    import numpy  # noqa: F401  (loads numpy's and scipy's OpenBLAS, so that threadpoolctl sees them)
    import scipy.linalg  # noqa: F401

    try:
        from threadpoolctl import threadpool_info
        libs = [{k: d.get(k) for k in ("internal_api", "version", "architecture", "num_threads")}
                for d in threadpool_info() if d.get("user_api") == "blas"]
    except Exception as exc:  # threadpoolctl missing or failing: say so instead
        libs = [{"error": repr(exc)}]
    return {"libraries": libs, "env": {k: os.environ[k] for k in sorted(os.environ) if k.startswith("OPENBLAS_")}}


def save_record(prefix: str, rec: dict) -> str:
    """Write ``rec`` atomically to ``benchmarks/results/<prefix>_<UTC stamp>.json``, say where, return the path."""
    import datetime

    from cranelib._common.io import write_json_atomic

    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", f"{prefix}_{stamp}.json")
    write_json_atomic(path, rec)
    print(f"\nrecord: {os.path.relpath(path)}")
    return path
