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
            "cpu_model": model, "load_average_start": list(os.getloadavg()),
            "note": "timings vary with the machine's load (see the load averages)"}
