"""The surrogate exported for a web page (cranelib.surrogate.browser): the JSON reproduces Surrogate.predict.

The page itself (book/explorer, its JavaScript in headless Chromium) is checked in tests/test_pages.py.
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
    assert np.array_equal(np.array(m["basis"] + [m["mean"]]), sur.reconstruction_matrix())
    X = np.random.default_rng(0).uniform(sur.domain[0] * 0.9, sur.domain[1] * 1.1, size=(20, 5))
    ref = sur.predict(X, warn=False)
    assert explorer.agreement(ref, browser.evaluate(text, X)) < 1e-13
    assert np.allclose(browser.evaluate(m, X[0]), ref[0], rtol=0, atol=1e-13 * np.abs(ref).max())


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
    assert "within the 1 × 10⁻⁹ asked" in explorer.verdict(3e-16, 20, 376_000, "lm-mlp")
    assert "376 kB" in explorer.verdict(3e-16, 20, 376_000, "lm-mlp")
    assert "more than the 1 × 10⁻⁹ asked" in explorer.verdict(2e-9, 20, 376_000, "lm-mlp")
