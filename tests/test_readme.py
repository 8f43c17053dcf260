"""README.md holds no hand-typed timing: its speed table is rendered from the benchmarks' records."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_speed_table_is_rendered_from_the_benchmark_records():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "readme_table.py"), "--check"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, "README.md's speed section is out of date: run python benchmarks/readme_table.py"
    assert (ROOT / "benchmarks" / "results" / "simulation.json").is_file()


def test_no_timing_typed_outside_the_rendered_table():
    text = (ROOT / "README.md").read_text()
    outside = re.sub(r"<!-- speed:begin -->.*?<!-- speed:end -->", "", text, flags=re.S)
    timings = re.findall(r"\b\d+(?:\.\d+)?\s*(?:s|ms|µs|seconds?|minutes?)\b|\b\d+(?:\.\d+)?x\b", outside)
    assert not timings, f"hand-typed timings or ratios in README.md: {timings}"


def _sweep_run(n, sweep_s, kernel=None, **extra):
    row = {"n_samples": n, "n_tasks": 5, "sweep_s": sweep_s, "sweep_per_s": n / sweep_s, "in_process_s": float("nan"),
           "driver_peak_rss_bytes": 2**20, "worker_peak_rss_bytes": [2**20], **extra}
    if kernel:
        row["kernel"] = kernel
    return row


def test_sweep_rows_take_the_newest_record_at_a_size_and_its_kernels():
    """Two records of the same size: the newer one is rendered (the older one, first in the list, used to win),
    with its other kernels and its baseline."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import readme_table as rt
    finally:
        sys.path.pop(0)
    base = {"compute_s": 300.0, "commit": "0cc0da9" + "0" * 33, "speedup": 3.0}
    old = {"date": "2026-12-14T00:00:00+00:00", "runs": [_sweep_run(10**6, 280.0)]}
    new = {"date": "2026-12-24T00:00:00+00:00",
           "runs": [_sweep_run(10**6, 100.0, "lanes", baseline=base),
                    _sweep_run(10**6, 80.0, "lanes_fast", baseline=dict(base, speedup=3.75),
                               covariance_max_rel_diff_to_lanes=4e-16, eigenvalues_max_rel_diff_to_lanes=0.0)]}
    rows = rt._sweep({"records": [old, new]})
    assert len(rows) == 2 and "100 s (10000/s)" in rows[0] and "280" not in "".join(rows)
    assert "commit 0cc0da9" in rows[0] and "3.00x its throughput" in rows[0]
    assert 'kernel="lanes_fast"' in rows[1] and "80 s" in rows[1] and "covariance within 4e-16" in rows[1]
    assert "3.75x" in rows[1]
