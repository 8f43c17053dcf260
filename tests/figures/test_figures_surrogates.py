"""Smoke tests of cranelib.figures.surrogates: arrays in, a Figure with the expected axes out."""

import numpy as np
from matplotlib.figure import Figure

from cranelib.figures import surrogates as figs

NAMES = ("lm-mlp", "gp")


def test_learning_curves_and_replicates():
    sizes = [50, 100, 200]
    med = {n: np.array([1e-2, 1e-3, 1e-4]) for n in NAMES}
    f = figs.fig_learning_curves(sizes, med, {n: v / 2 for n, v in med.items()}, {n: v * 2 for n, v in med.items()})
    assert isinstance(f, Figure) and len(f.axes) == 1 and len(f.axes[0].lines) == 2
    r2 = {n: 1 - np.array([1e-4, 2e-4, 5e-5]) for n in NAMES}
    f = figs.fig_replicates(r2, r2, 0.9997)
    assert len(f.axes) == 2 and f.axes[0].get_yscale() == "log"


def test_tails_and_designs():
    rng = np.random.default_rng(0)
    d = {n: rng.uniform(0, 4, 20) for n in NAMES}
    f = figs.fig_tails(d, {n: 1e-4 * (1 + v) for n, v in d.items()}, threshold=0.5)
    assert len(f.axes[0].lines) == 3
    f = figs.fig_designs(["lhs", "random"], {n: np.array([1e-3, 2e-3]) for n in NAMES},
                         {n: np.array([3e-3, np.nan]) for n in NAMES})
    assert len(f.axes) == 2 and [t.get_text() for t in f.axes[0].get_xticklabels()] == ["lhs", "random"]


def test_residuals():
    t = np.linspace(0, 15, 151)
    rng = np.random.default_rng(1)
    ref = 1e-3 * np.sin(np.pi * t / 15)[None, :] * (1 + 0.1 * rng.normal(size=(12, 1)))
    pred = ref + 1e-5 * rng.normal(size=ref.shape)
    f = figs.fig_residuals(t, ref, pred, show=[0, 3])
    a, b = f.axes
    assert len(a.lines) == 3 and a.get_ylabel() == "surrogate − solver (mm)"  # two curves and the zero line
    np.testing.assert_allclose(a.lines[1].get_ydata(), (pred[3] - ref[3]) * 1e3)
    np.testing.assert_allclose(b.lines[1].get_ydata(), np.abs(pred - ref).max(axis=0) * 1e3)
    assert "12 held-out" in b.get_title(loc="left")
