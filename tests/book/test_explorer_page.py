"""The explorer's page in headless Chromium (fixture ``browser`` of tests/conftest.py), on a page of its own
(:func:`cranelib.book.chapters.explorer.standalone_html`, no book build): the solver in the page equals
``cranelib.simulate(..., scheme="implicit")`` at 20 random inputs and at the 32 corners of the training box (the
whole curve and u_max, to 1e-9 relative; measured: bit for bit, 0.0), the surrogates equal ``predict`` (the
ensemble's band too), and the verdict comes from their difference in u_max.

How long one update takes (surrogates + solver + drawing + layout, CPU throttled 4x in Chromium's DevTools
protocol) is measured by ``benchmarks/bench_explorer.py``, not asserted here (speed is measured in benchmarks):
18.6 ms median of 61 updates, at most 37.9 ms, against the 50 ms budget (2026-12-25, 2 shared cores, load 6.5).
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import cranelib as cl
from cranelib.book.chapters import explorer
from cranelib.surrogate import browser as sbrowser

BASE = cl.CraneParams()
SET = """
const api = CraneExplorer.instances[0], x = arguments[0];
api.fields.forEach((f, j) => { f.number.value = x[j]; });
api.fields[0].number.dispatchEvent(new Event('input'));
return {curves: api.curves ? api.curves.map(c => Array.from(c)) : null,
        bands: api.bands ? api.bands.map(b => b && b.map(c => Array.from(c))) : null,
        solver: api.solver ? Array.from(api.solver.w) : null, u: api.u, outside: api.outside,
        status: api.root.querySelector('.ce-status').textContent,
        cls: api.root.querySelector('.ce-status').className,
        d: Array.from(api.root.querySelectorAll('.ce-curve, .ce-band, .ce-solver')).map(p => p.getAttribute('d').length)};
"""
SIMULATE = """
const api = CraneExplorer.instances[0];
return arguments[0].map(x => { const r = api.simulate(x); return {w: r.w && Array.from(r.w), status: r.status}; });
"""


@pytest.fixture(scope="module")
def models():
    X = cl.sample_inputs(60, seed=5, mean=BASE)
    R = cl.simulate_batch(X, base=BASE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        fast = dict(regressor="mlp-lbfgs", regressor_options={"max_iter": 30}, input_names=cl.INPUT_NAMES)
        sur = cl.Surrogate.fit(X, R.displacement, R.t, p=4, seed=1, **fast)
        ens = cl.surrogate.Ensemble.fit(X, R.displacement, R.t, 4, n_members=3, seed=1,
                                        kl={"target": cl.surrogate.StaticTarget(BASE)}, **fast)
    return [("network", sur), ("static ensemble", ens)]


@pytest.fixture(scope="module")
def page(models, tmp_path_factory, browser):
    doc = explorer.page_json(models, BASE, input_units=cl.INPUT_UNITS, defaults=BASE.inputs(), curve_unit="m")
    path = tmp_path_factory.mktemp("explorer") / "explorer.html"
    path.write_text(explorer.standalone_html(doc))
    browser.set_window_size(1400, 1600)
    browser.get(path.as_uri())
    assert browser.execute_script("return CraneExplorer.instances.length;") == 1
    logs = [e for e in browser.get_log("browser") if e.get("level") == "SEVERE"]
    assert not logs, logs
    return browser


def _rel(ref, got):
    return float(np.max(np.abs(np.asarray(got) - ref)) / np.max(np.abs(ref)))


def test_the_solver_in_the_page_equals_simulate(page, models):
    sur = models[0][1]
    X = np.vstack([np.random.default_rng(2023).uniform(*sur.domain, size=(20, 5)), explorer.corners(sur.domain)])
    assert X.shape == (52, 5)
    got = page.execute_script(SIMULATE, X.tolist())
    worst_curve = worst_u = 0.0
    for x, g in zip(X, got):
        ref = cl.simulate(BASE.with_inputs(x), scheme="implicit").displacement
        assert g["status"] == 0 and len(g["w"]) == ref.size
        worst_curve = max(worst_curve, _rel(ref, g["w"]))
        worst_u = max(worst_u, abs(max(g["w"]) - ref.max()) / ref.max())
    print(f"solver in the page against simulate, 52 inputs: curve {worst_curve:.1e}, u_max {worst_u:.1e} (relative)")
    assert worst_curve <= 1e-9 and worst_u <= 1e-9


def test_the_page_draws_and_judges_each_surrogate_against_the_solver(page, models):
    (_, sur), (_, ens) = models
    X = np.vstack([explorer.corners(sur.domain)[[0, 31, 5]], BASE.inputs(), sur.domain[0] * 0.9])
    seen = set()
    for x in X:
        got = page.execute_script(SET, [repr(float(v)) for v in x])
        ref = cl.simulate(BASE.with_inputs(x)).displacement
        assert _rel(ref, got["solver"]) <= 1e-9
        assert _rel(sur.predict(x, warn=False), got["curves"][0]) <= 1e-9
        mean, lo, hi = ens.predict(x, return_band=True, warn=False)
        assert _rel(mean, got["curves"][1]) <= 1e-9 and got["bands"][0] is None
        assert _rel(lo, got["bands"][1][0]) <= 1e-9 and _rel(hi, got["bands"][1][1]) <= 1e-9
        assert all(n > 100 for n in got["d"]), got["d"]  # both curves, the band and the solver are drawn
        u0 = ref.max()
        for i, (label, m) in enumerate(models):
            u = m.predict(x, warn=False).max()
            d = (u - u0) / u0
            assert got["u"]["diff"][i] == pytest.approx(d, rel=1e-9, abs=1e-12)
            pct = f"{float(f'{abs(d) * 100:.2g}'):g}"  # the page's two significant digits
            words = ("within 1 % of the solver" if abs(d) <= explorer.AGREE else
                     f"{pct} % low: unsafe side" if d < 0 else f"{pct} % high: safe side")
            assert f"{label}: u_max {m.predict(x, warn=False).max() * 1e3:.3g}"[:len(label) + 9] in got["status"]
            assert words in got["status"], (words, got["status"])
            seen.add(words.split(" ")[-1])
            one = m.members[0] if hasattr(m, "members") else m
            assert got["outside"][i] == [n for n, o in zip(one.input_names, one.outside_domain(x)) if o]
        inside = lo.max() <= u0 <= hi.max()
        assert ("the solver's peak is inside its band" if inside else "the solver's peak is outside its band") in got["status"]
        assert got["status"].startswith("Solver: u_max ")
        assert ("ce-warning" in got["cls"]) == (any(d < -explorer.AGREE for d in got["u"]["diff"]) or
                                                any(got["outside"]))
    assert "side" in seen  # an input where a surrogate misses by more than 1 % (a corner)


def test_the_page_refuses_what_simulate_refuses(page):
    got = page.execute_script(SET, ["-1", "163.2", "", "97.9", "2"])
    assert got["curves"] is None and got["solver"] is None and "EI, m_c must be positive numbers" in got["status"]
    assert got["d"] == [0, 0, 0, 0]
    stiff = [1e9, 163.2, 97.9, 97.9, 2.0]
    with pytest.raises(ValueError, match="time step must resolve it"):
        cl.simulate(BASE.with_inputs(stiff))
    got = page.execute_script(SET, [repr(v) for v in stiff])
    assert got["solver"] is None and "simulate refuses these inputs" in got["status"] and "ce-error" in got["cls"]
    assert "no verdict" in got["status"] and "unchecked" in got["status"]


def test_page_json_checks_the_grid_and_carries_the_crane(models):
    doc = json.loads(explorer.page_json(models, BASE, curve_unit="m"))
    sol = doc["solver"]
    assert (sol["L"], sol["v"], sol["dt"], sol["n_modes"], sol["g"], sol["theta0"]) == (6.0, 0.4, 0.01, 10, 9.81, -0.01)
    assert sol["n_steps"] == 1500 and sol["x"] == 3.0 and sol["scheme"] == "implicit"
    assert [s["label"] for s in doc["surrogates"]] == ["network", "static ensemble"]
    assert doc["surrogates"][1]["model"]["band"]["level"] == 0.95
    assert len(doc["surrogates"][1]["model"]["networks"]) == 3
    with pytest.raises(ValueError, match="not on the solver's grid"):
        explorer.page_json(models, BASE.replace(dt=0.02), curve_unit="m")
    with pytest.raises(ValueError, match="scheme = 'paper' is invalid for the page's solver"):
        sbrowser.solver_model(BASE, scheme="paper")
    with pytest.raises(ValueError, match="models is empty"):
        explorer.page_json([], BASE)


@pytest.mark.parametrize("crane", [dict(L=8.0, v=0.5, theta0=0.05, dtheta0=0.02, n_modes=6, dt=0.02),
                                   dict(L=4.0, v=1.0, g=9.5, theta0=-0.3, n_modes=14, dt=0.005)],
                         ids=["longer-swinging", "short-fast-large-swing"])
def test_the_page_solver_on_other_cranes(page, crane):
    base = BASE.replace(**crane)
    sol = sbrowser.solver_model(base)
    X = cl.sample_inputs(4, seed=11, mean=base)
    got = page.execute_script("const tab = CraneExplorer.solverSetup(arguments[0]);"
                              "return arguments[1].map(x => Array.from(CraneExplorer.simulate(tab, x).w));", sol, X.tolist())
    for x, g in zip(X, got):
        ref = cl.simulate(base.with_inputs(x), scheme="implicit").displacement
        assert _rel(ref, g) <= 1e-9
