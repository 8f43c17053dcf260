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
