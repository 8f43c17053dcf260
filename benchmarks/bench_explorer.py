"""How long one update of the book's explorer takes in the reader's browser: both surrogates, the solver in the page
and the drawing, with the CPU throttled 4x (a phone-class budget: Chromium's DevTools ``Emulation.setCPUThrottlingRate``).

The page is the explorer on a page of its own (:func:`cranelib.book.chapters.explorer.standalone_html`) with the
book's shapes: a network of four hidden layers of 10 on p = 10 KL coordinates and a static-target ensemble of
5 such networks (their weights from a few training epochs: the time of an update does not depend on them), on the
paper's crane (1501 time steps, 10 modes). In headless Chromium, at each throttling rate, ``--updates`` updates
with new inputs each (every field changed, then the page's ``update``, then a forced layout), timed with
``performance.now()`` inside the page; the record holds the median and the maximum, and the median of each part
(the solver, the surrogates, drawing, the layout and the rest). The peer in the same run is the same update
unthrottled. The budget: the throttled median under 50 ms. On a machine shared with other work the wall clock
inside the page counts the time the browser waits for a core: the record holds the load averages, and the
minimum beside the median, and the renderer processes' CPU time per update (``psutil``; it does not count waiting
for a core): four times the unthrottled one is what the update costs on a CPU four times slower, whatever the load.

Measured (2026-12-25, AMD EPYC, 2 cores shared with other work, load average 6.5, headless Chromium 61 updates;
``benchmarks/results/bench_explorer_20261225T143113Z.json``): throttled 4x, one update took 18.6 ms (median; at
most 37.9 ms), unthrottled 2.6 ms; of the throttled median the solver 4.2 ms, the surrogates 1.1 ms, the drawing
5.1 ms, the layout 6.8 ms; the renderer's CPU time 4.4 ms per unthrottled update (17.7 ms at a quarter of the
speed). At a load average of 12 to 15 the same run gave throttled medians of 74 to 132 ms: the waiting for a core,
not the page's work (the CPU time per update stayed at 4 to 7 ms).

Run: ``python benchmarks/bench_explorer.py [--updates 41]``; the record goes to
``benchmarks/results/bench_explorer_<UTC time>.json``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
from _machine import machine, save_record  # noqa: E402  (benchmarks/_machine.py)

import cranelib as cl
from cranelib.book.chapters import explorer

ROOT = Path(__file__).resolve().parent.parent
BUDGET_MS = 50.0
TIME = """
const api = CraneExplorer.instances[0], X = arguments[0];
const out = {update: [], solver: [], surrogates: [], draw: [], other: [], layout: []};
for (const x of X) {
  api.fields.forEach((f, j) => { f.number.value = x[j]; });
  const t0 = performance.now();
  api.update();
  const t1 = performance.now();
  api.root.getBoundingClientRect();  // the layout of the redrawn page is part of the update
  const t2 = performance.now();
  out.update.push(t2 - t0);
  out.layout.push(t2 - t1);
  for (const k in api.lastParts) out[k].push(api.lastParts[k]);
}
return out;
"""


def page_html() -> str:
    base = cl.CraneParams()
    X = cl.sample_inputs(80, seed=1, mean=base)
    R = cl.simulate_batch(X, base=base)
    opts = dict(regressor="lm-mlp-fast", regressor_options={"hidden": (10, 10, 10, 10), "epochs": 3},
                input_names=cl.INPUT_NAMES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sur = cl.Surrogate.fit(X, R.displacement, R.t, p=10, seed=1, **opts)
        ens = cl.surrogate.Ensemble.fit(X, R.displacement, R.t, 10, n_members=5, seed=1,
                                        kl={"target": cl.surrogate.StaticTarget(base)}, **opts)
    doc = explorer.page_json([("chapter 5's network", sur), ("static ensemble", ens)], base,
                             input_units=cl.INPUT_UNITS, defaults=base.inputs(), curve_unit="m")
    return explorer.standalone_html(doc), sur.domain, len(doc.encode())


def renderer_cpu_s(driver) -> float:
    """CPU seconds (user + system) used so far by the browser's renderer processes (the page's script and layout)."""
    import psutil

    root = psutil.Process(driver.service.process.pid)
    total = 0.0
    for p in root.children(recursive=True):
        try:
            if any(a == "--type=renderer" for a in p.cmdline()):
                t = p.cpu_times()
                total += t.user + t.system
        except psutil.Error:
            pass
    return total


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=41)
    ap.add_argument("--no-json", action="store_true")
    a = ap.parse_args()
    info = machine()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    html, domain, size = page_html()
    tmp = Path(tempfile.mkdtemp(prefix="bench-explorer-"))
    (tmp / "page.html").write_text(html)
    opts = webdriver.ChromeOptions()
    for arg in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
                f"--user-data-dir={tmp / 'profile'}"):
        opts.add_argument(arg)
    opts.binary_location = "/usr/bin/chromium"
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    rec = {"benchmark": "explorer", "machine": info, "updates": a.updates, "json_bytes": size, "budget_ms": BUDGET_MS,
           "browser": None, "rates": {}}
    try:
        driver.set_window_size(1400, 1600)
        driver.get((tmp / "page.html").as_uri())
        rec["browser"] = driver.capabilities.get("browserVersion")
        X = np.random.default_rng(7).uniform(*domain, size=(a.updates, 5))
        driver.execute_script(TIME, X[:5].tolist())  # warm the page's compiled code
        for rate in (1, 4):
            driver.execute_cdp_cmd("Emulation.setCPUThrottlingRate", {"rate": rate})
            c0 = renderer_cpu_s(driver)
            out = driver.execute_script(TIME, X.tolist())
            cpu_ms = 1e3 * (renderer_cpu_s(driver) - c0) / len(X)
            rec.setdefault("renderer_cpu_ms_per_update", {})[str(rate)] = cpu_ms
            rec["rates"][str(rate)] = {k: {"median_ms": float(np.median(v)), "min_ms": float(np.min(v)),
                                           "max_ms": float(np.max(v))} for k, v in out.items()}
        driver.execute_cdp_cmd("Emulation.setCPUThrottlingRate", {"rate": 1})
    finally:
        driver.quit()
        shutil.rmtree(tmp, ignore_errors=True)
    rec["machine"]["load_average_end"] = list(os.getloadavg())
    slow, fast = rec["rates"]["4"]["update"]["median_ms"], rec["rates"]["1"]["update"]["median_ms"]
    rec["throttled_over_unthrottled"] = slow / fast
    rec["within_budget"] = slow < BUDGET_MS
    cpu = rec["renderer_cpu_ms_per_update"]["1"]
    rec["phone_estimate_ms"] = 4 * cpu
    print(f"renderer CPU per update (unthrottled): {cpu:.2f} ms, so {4 * cpu:.1f} ms on a CPU 4x slower")
    for rate, parts in rec["rates"].items():
        print(f"CPU throttled {rate}x: " + ", ".join(f"{k} {v['median_ms']:.2f} ms (min {v['min_ms']:.1f}, max "
                                                     f"{v['max_ms']:.1f})" for k, v in parts.items()))
    print(f"one update, throttled 4x: median {slow:.1f} ms (min {rec['rates']['4']['update']['min_ms']:.1f}; "
          f"{'within' if slow < BUDGET_MS else 'over'} the {BUDGET_MS:g} ms budget); {slow / fast:.2f} x the "
          f"unthrottled {fast:.1f} ms; load average {rec['machine']['load_average_start'][0]:.1f} at the start")
    if not a.no_json:
        save_record("bench_explorer", rec)
    return 0 if slow < BUDGET_MS else 1


if __name__ == "__main__":
    sys.exit(main())
