"""Fixtures shared by the rendered-book tests (tests/builder/test_book.py, tests/builder/test_pages.py): the quick book, built
once per session, and a headless Chromium."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# tests/_npz.py and the helpers one test file takes from another (test_bands from test_tails, ...), for the tests in
# the package folders: every folder of tests/ on the path (the test files' names are unique across them)
for _folder in [Path(__file__).resolve().parent, *sorted(p for p in Path(__file__).resolve().parent.rglob("*")
                                                          if p.is_dir() and any(p.glob("test_*.py")))]:
    if str(_folder) not in sys.path:
        sys.path.append(str(_folder))
if str(ROOT / "book") not in sys.path:  # the builder package, book/builder/, imported as ``builder``
    sys.path.insert(0, str(ROOT / "book"))
CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")


def _build_module():
    from builder import sources

    return sources


@pytest.fixture(scope="session")
def quick_book(tmp_path_factory):
    """Build the quick book once; return its ``_build`` folder."""
    given = os.environ.get("CRANELIB_BOOK_DIR")
    if given:  # a build made earlier may stand in only if it was made from exactly the current sources
        info = json.loads((Path(given) / "_build" / "artifacts" / "build.json").read_text())
        if info.get("source_digest") != _build_module().source_digest():
            pytest.fail(f"CRANELIB_BOOK_DIR={given} was built from other sources than the current ones "
                        "(source digest differs); rebuild it or unset the variable")
        return Path(given) / "_build"
    out = tmp_path_factory.mktemp("book")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, str(ROOT / "book" / "build.py"), "--profile", "quick", "--output", str(out),
                        "--jobs", "2"], capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        pytest.fail(f"quick book build failed ({time.perf_counter() - t0:.0f} s):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    return out / "_build"


@pytest.fixture(scope="module")
def browser():
    # the browser checks fail, not skip, when Chromium is missing: skipping needs an explicit request
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    if missing:
        if os.environ.get("CRANELIB_SKIP_BROWSER") == "1":
            pytest.skip(f"CRANELIB_SKIP_BROWSER=1 and {missing} missing")
        pytest.fail(f"{missing} not installed (Debian chromium, chromium-driver; environment/system-deps.sh "
                    "installs them); set CRANELIB_SKIP_BROWSER=1 to skip the browser checks on purpose")
    import selenium  # noqa: F401  (pinned in environment/requirements.txt: its absence is a failure)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="cranelib-chromium-")
    opts = webdriver.ChromeOptions()
    for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
              "--disable-background-networking", "--disable-component-update", "--disable-sync",
              "--disable-dev-shm-usage", f"--user-data-dir={profile}", "--window-size=1280,1600"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})  # the console, for tests that read it
    opts.binary_location = str(CHROMIUM)
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    driver.set_script_timeout(60)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()
    shutil.rmtree(profile, ignore_errors=True)


