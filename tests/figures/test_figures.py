"""Each figure function returns a Figure with the expected axes, on small synthetic data."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from cranelib import book as bu
from cranelib.figures import paper as F

rng = np.random.default_rng(0)
t = np.linspace(0, 15, 151)
curves = 1e-3 * (np.sin(np.pi * t / 15)[None, :] * (1 + 0.1 * rng.normal(size=(8, 1))) + 1e-2 * rng.normal(size=(8, 151)))


def _axes(fig, n):
    assert isinstance(fig, Figure)
    visible = [a for a in fig.axes if a.get_visible() and a.axison]
    assert len(visible) == n, f"{len(visible)} visible axes, expected {n}"
    png = bu.figure_png(fig, dpi=40)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    return visible


def test_fig1_crane():
    fig = F.fig1_crane()
    assert isinstance(fig, Figure) and len(fig.axes) == 1 and not fig.axes[0].axison
    texts = {t.get_text() for t in fig.axes[0].texts}
    assert {"$m_c$", "$m_p$", "$L$"} <= texts


def test_fig2_network():
    fig = F.fig2_network((5, 10, 10, 10))
    ax = fig.axes[0]
    assert sum(len(c.get_offsets()) for c in ax.collections) == 35


def test_fig3_response():
    axes = _axes(F.fig3_response(t, curves, curves * 10, curves * 100), 3)
    assert axes[0].get_ylabel().startswith("displacement") and axes[2].get_xlabel().startswith("time")
    assert [a.get_title(loc="left")[:3] for a in axes] == ["(a)", "(b)", "(c)"]


def test_fig4_kl_convergence():
    axes = _axes(F.fig4_kl_convergence([10, 20, 30], [1.0, 1.1, 1.05], np.arange(1, 6), 10.0 ** -np.arange(1, 6),
                                       (1e-3,), [3]), 2)
    assert axes[1].get_yscale() == "log" and "Err" in axes[1].get_ylabel()


def test_fig5_fig6():
    axes = _axes(F.fig5_eigenfunctions(t, rng.normal(size=(151, 5))), 1)
    assert len(axes[0].get_lines()) == 5
    axes = _axes(F.fig6_kl_reconstruction(t, curves[:5], curves[:5] * 1.01, p=10), 1)
    assert len(axes[0].get_lines()) == 10


def test_fig7_training():
    hist = {k: np.geomspace(1, 1e-2, 20) * s for k, s in (("train", 1), ("val", 1.2), ("test", 1.1))}
    y = rng.normal(size=(30, 4))
    reg = {k: (y, y + 0.05 * rng.normal(size=y.shape)) for k in ("train", "val", "test")}
    axes = _axes(F.fig7_training(hist, 12, reg), 4)
    assert axes[0].get_yscale() == "log"
    assert "R = " in axes[1].get_title(loc="left") and "validation" in axes[2].get_title(loc="left")


def test_fig8_fig9():
    axes = _axes(F.fig8_predictions(t, curves[:5], curves[:5], curves[:5] * 0.99), 1)
    assert len(axes[0].get_lines()) == 15
    axes = _axes(F.fig9_prediction_scatter(curves, curves * 1.001, r2=0.9999), 1)
    assert "R² = 0.99990" in axes[0].get_title(loc="left")


def test_verification_figures():
    x = np.linspace(0, 6, 50)
    _axes(F.fig_static_limit(x, np.zeros(50), 6.0, 4.5e4, 1900.0), 2)
    # a dense oscillation: drawn as an envelope band, its local mean and an inset of every sample
    xs = np.linspace(0, 6, 20001)
    a = np.minimum(xs, 6 - xs)
    w = 1900.0 * a * (3 * 36 - 4 * a ** 2) / (48 * 4.5e4) + 5e-5 * np.sin(2000 * xs)
    fig = F.fig_static_limit(xs, w, 6.0, 4.5e4, 1900.0, n_bins=100, zoom=(2.9, 3.1))
    ax = _axes(fig, 2)[1]
    assert len(ax.collections) >= 1 and len(ax.lines[0].get_xdata()) == 100
    (ins,) = ax.child_axes
    assert 0 < len(ins.lines[0].get_xdata()) < 1000 and "2.9" in ins.get_title()
    _axes(F.fig_moving_force(t, curves[0], curves[0]), 2)
    ax = _axes(F.fig_dt_convergence([0.04, 0.02, 0.01], {"a": [1e-2, 2.5e-3, 6e-4]}), 1)[0]
    assert ax.get_xscale() == "log" and len(ax.get_lines()) == 3
    _axes(F.fig_mode_convergence([1, 2, 3], {"displacement": [1e-2, 1e-3, 1e-4]}), 1)
    _axes(F.fig_energy(t, 1 + 1e-9 * t, exchanged=600.0), 1)
    _axes(F.fig_pendulum(t, 0.01 * np.cos(t), 2.837, 2.837), 1)
    _axes(F.fig_schemes(t, {"a": (curves[0], curves[1]), "b": (curves[0], curves[1])}), 2)


def test_beyond_figures():
    _axes(F.fig_model_comparison(t, {"a": curves[0], "b": curves[1]}), 1)
    ax = _axes(F.fig_err_by_quantity({"displacement": (np.arange(1, 4), [1e-2, 1e-3, 1e-4])}, tol=1e-3), 1)[0]
    assert ax.get_yscale() == "log"


@pytest.mark.parametrize("name", F.__all__)
def test_every_figure_function_is_tested(name):
    assert callable(getattr(F, name))
    # called by a test of this module (not only listed): its source holds "F.<name>("
    assert f"F.{name}(" in Path(__file__).read_text().replace(f"F.{{name}}(", ""), f"no test calls figures.{name}"
