"""The surrogate exported for a web page (cranelib.surrogate.browser): the JSON reproduces Surrogate.predict, a
static-target surrogate's and an ensemble's (with its band) too; the explorer chapter's verdict and corner check.

The page itself (its JavaScript in headless Chromium) is checked in tests/book/test_explorer_page.py (a page of its
own) and tests/builder/test_pages.py (the built book).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import cranelib as cl
from cranelib.book.chapters import explorer
from cranelib.surrogate import browser


def _data(n=80, nt=301):
    X = cl.sample_inputs(n, seed=3)
    t = np.linspace(0.0, 15.0, nt)
    w = (X[:, [3]] / X[:, [0]]) * 1e3 * np.sin(np.pi * t / 15)[None] * (1 + 0.1 * np.sin(t[None] * X[:, [4]]))
    return X, w, t


@pytest.fixture(scope="module", params=[("lm-mlp-fast", {"epochs": 5}), ("lm-mlp", {"epochs": 5}),
                                        ("mlp-lbfgs", {"max_iter": 20})], ids=lambda p: p[0])
def sur(request):
    X, w, t = _data()
    name, opts = request.param
    return cl.Surrogate.fit(X, w, t, p=4, regressor=name, regressor_options=opts, input_names=cl.INPUT_NAMES)


def test_the_json_alone_reproduces_predict(sur):
    text = sur.export_json(input_units=cl.INPUT_UNITS, defaults=cl.CraneParams().inputs(), curve_unit="m")
    m = json.loads(text)
    assert m["format"] == browser.FORMAT and m["version"] == browser.VERSION and m["regressor"] == sur.regressor.name
    assert [i["name"] for i in m["inputs"]] == list(cl.INPUT_NAMES)
    assert [i["unit"] for i in m["inputs"]] == list(cl.INPUT_UNITS)
    assert np.array_equal([i["min"] for i in m["inputs"]], sur.domain[0])
    assert np.array_equal([i["max"] for i in m["inputs"]], sur.domain[1])
    assert m["t"] == {"start": 0.0, "step": 0.05, "n": 301}
    # every float round-trips exactly through the text
    assert np.array_equal(np.vstack([browser.unpack(m["basis"]), browser.unpack(m["mean"])]), sur.reconstruction_matrix())
    assert browser.unpack([1.5, 2.0]).tolist() == [1.5, 2.0]
    X = np.random.default_rng(0).uniform(sur.domain[0] * 0.9, sur.domain[1] * 1.1, size=(20, 5))
    ref = sur.predict(X, warn=False)
    assert explorer.agreement(ref, browser.evaluate(text, X)) < 1e-13
    assert np.allclose(browser.evaluate(m, X[0]), ref[0], rtol=0, atol=1e-13 * np.abs(ref).max())


def test_a_static_target_and_an_ensemble_with_its_band_reproduce_predict():
    X, w, t = _data(n=60)
    fast = dict(regressor="mlp-lbfgs", regressor_options={"max_iter": 20}, input_names=cl.INPUT_NAMES)
    static = cl.Surrogate.fit(X, w, t, p=3, kl={"target": "static"}, seed=1, **fast)
    m = browser.browser_model(static)
    assert m["target"] == {"name": "static", "coefficient": static.target.coefficient} and m["band"] is None
    Xn = np.random.default_rng(1).uniform(*static.domain, size=(10, 5))
    assert explorer.agreement(static.predict(Xn), browser.evaluate(m, Xn)) < 1e-13
    ens = cl.surrogate.Ensemble.fit(X, w, t, 3, n_members=3, seed=2, kl={"target": cl.surrogate.StaticTarget()}, **fast)
    m = json.loads(browser.browser_json(ens))
    assert len(m["networks"]) == 3 and m["band"] == {"level": 0.95, "z": ens.z, "scale": ens.scale}
    for ref, got in zip(ens.predict(Xn, return_band=True, warn=False), browser.evaluate(m, Xn, band=True)):
        assert explorer.agreement(ref, got) < 1e-13
    assert np.allclose(browser.evaluate(m, Xn[0]), ens.predict(Xn[0], warn=False), rtol=1e-13, atol=0)
    with pytest.raises(ValueError, match="band = True is invalid for this document: it has no band"):
        browser.evaluate(static.export_json(), Xn, band=True)


def test_written_atomically_and_not_over_a_file(sur, tmp_path):
    path = tmp_path / "m.json"
    text = sur.export_json(path)
    assert path.read_text() == text
    with pytest.raises(FileExistsError):
        sur.export_json(path)
    assert sur.export_json(path, overwrite=True) == text
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]


def test_non_uniform_grid_is_kept_as_a_list():
    X, w, t = _data(nt=101)
    t = t ** 1.1
    s = cl.Surrogate.fit(X, w, t, p=3, regressor="mlp-lbfgs", regressor_options={"max_iter": 5})
    m = browser.browser_model(s)
    assert m["t"] == t.tolist()
    assert [i["default"] for i in m["inputs"]] == ((s.domain[0] + s.domain[1]) / 2).tolist()


def test_refusals():
    X, w, t = _data(n=40)
    rbf = cl.Surrogate.fit(X, w, t, p=3, regressor="rbf")
    with pytest.raises(ValueError, match="regressor = 'rbf' is not a feed-forward network; allowed: 'lm-mlp-fast'"):
        rbf.export_json()
    s = cl.Surrogate.fit(X, w, t, p=3, regressor="mlp-lbfgs", regressor_options={"max_iter": 5})
    with pytest.raises(ValueError, match="input_units has 2 entries, expected one per input column"):
        s.export_json(input_units=["a", "b"])
    with pytest.raises(ValueError, match="defaults must be 5 finite numbers"):
        s.export_json(defaults=[1, 2, 3, 4, np.nan])
    with pytest.raises(ValueError, match="not a cranelib-surrogate-browser document"):
        browser.evaluate({"format": "x"}, X[0])
    with pytest.raises(ValueError, match="X must hold finite rows of 5 inputs"):
        browser.evaluate(s.export_json(), X[:, :4])


def test_widget_html_keeps_the_json_inside_its_script():
    html = explorer.widget_html(json.dumps({"name": "</script><b>"}))
    assert html.count("</script>") == 1 and "\\u003c/script\\u003e" in html
    with pytest.raises(ValueError):
        explorer.widget_html("{not json")


def test_agreement_and_verdict_on_both_sides():
    assert explorer.agreement([[1.0, -2.0]], [[1.0, -2.0 + 2e-9]]) == pytest.approx(1e-9)
    with pytest.raises(ValueError, match="all zero"):
        explorer.agreement([[0.0]], [[0.0]])
    low = {"label": "the network", "worst": -0.172, "u": 0.270, "u_solver": 0.326}
    close = {"label": "the ensemble", "worst": -0.009, "u": 0.323, "u_solver": 0.326}
    high = {"label": "another", "worst": 0.03, "u": 0.336, "u_solver": 0.326}
    text = explorer.verdict([low, close, high], 3e-16, 20)
    assert "the network 17.2 % low, on the unsafe side (u_max 270 mm against the solver's 326 mm)" in text
    assert "the ensemble within 1 % of the solver" in text and "another 3.0 % high, on the safe side" in text
    assert "reproduce predict to" in text
    assert "more than the 1 × 10⁻⁹ asked" in explorer.verdict([low], 2e-9, 20)


def test_corner_check_finds_the_unsafe_corner():
    box = (np.array([1.0, 2, 3, 4, 5]), np.array([2.0, 3, 4, 5, 6]))
    C = explorer.corners(box)
    assert C.shape == (32, 5) and np.array_equal(C[0], box[0]) and np.array_equal(C[31], box[1])
    assert np.array_equal(C[1], [2.0, 2, 3, 4, 5])

    class Low:  # the solver's own curve, 10 % low at the softest corner only
        t = cl.CraneParams().t

        def predict(self, X, warn=False):
            R = cl.simulate_batch(X, base=cl.CraneParams())
            return R.displacement * np.where(X[:, 0] == X[:, 0].min(), 0.9, 1.0)[:, None]

    mu = cl.CraneParams().inputs()
    (got,) = explorer.corner_check([("low", Low())], cl.CraneParams(), (0.9 * mu, 1.1 * mu))
    assert got["worst"] == pytest.approx(-0.1, rel=1e-12) and got["x"][0] == pytest.approx(0.9 * mu[0])
    assert got["largest"] == pytest.approx(0.1, rel=1e-12)
