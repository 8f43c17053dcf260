"""cranelib.studies.uq.study and cranelib.figures.uq (the chapter's wording: tests/book/test_wording.py)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure

from cranelib.figures import uq as figures_uq
from cranelib.studies.uq import study


def test_sobol_agreement_names_only_the_inputs_that_differ():
    a = SimpleNamespace(S1=np.array([0.7, 0.1]), S1_conf=np.array([0.05, 0.01]), ST=np.array([0.7, 0.1]),
                        ST_conf=np.array([0.05, 0.01]))
    b = SimpleNamespace(S1=np.array([0.75, 0.2]), S1_conf=np.array([0.05, 0.01]), ST=np.array([0.72, 0.1]),
                        ST_conf=np.array([0.05, 0.01]))
    assert study.sobol_agreement(a, b, ["EI", "m_b"]) == ["m_b"]
    assert study.sobol_agreement(a, a, ["EI", "m_b"]) == []


def test_quantile_rows_scale():
    from cranelib.studies.uq import quantiles

    rows = study.quantile_rows(quantiles(np.arange(1000.0), [0.5]), 1e3)
    assert rows[0][0] == 0.5 and rows[0][1] == pytest.approx(499.5e3) and rows[0][2] <= rows[0][1] <= rows[0][3]


def _sobol(d):
    r = np.linspace(0.1, 0.5, d)
    return SimpleNamespace(S1=r, S1_conf=0.1 * r, ST=r + 0.01, ST_conf=0.1 * r)


def test_figures_return_figures_with_their_panels():
    rng = np.random.default_rng(0)
    u, v = rng.normal(0.2, 0.02, 500), rng.normal(0.2, 0.02, 2000)
    names = ["EI", "m_b", "m_c", "m_p", "l"]
    figs = {
        "dist": (figures_uq.fig_uq_distribution(u, v, u / 0.19, v / 0.19), 2),
        "exc": (figures_uq.fig_uq_exceedance([0.2, 0.25], [0.5, 0.0], [0.4, 0.0], [0.6, 0.01], [0.5, 0.0], 2000), 1),
        "sobol": (figures_uq.fig_uq_sobol(names, _sobol(5), _sobol(5)), 2),
        "sobol_pce": (figures_uq.fig_uq_sobol(names, _sobol(5), _sobol(5), _sobol(5)), 2),
        "time": (figures_uq.fig_uq_sobol_time(np.linspace(0, 15, 4), names, rng.random((4, 5)), rng.random((4, 5)),
                                              names, _sobol(5), _sobol(5)), 2),
        "speed": (figures_uq.fig_uq_speed(np.array([0.02, 0.5, 1.5]), np.array([1.0, 1.8, 0.7]), np.ones((3, 3)),
                                          np.array([0.05, 0.5, 0.95]), np.ones(3), np.ones(3), 0.046), 1),
        "ray": (figures_uq.fig_uq_ray(np.linspace(0, 5, 6), np.linspace(0.2, 0.4, 6), np.linspace(0.2, 0.35, 6),
                                      0.4, 3.0), 1),
    }
    for name, (fig, n_axes) in figs.items():
        assert isinstance(fig, Figure) and len(fig.axes) == n_axes, name


def test_first_departure():
    x = np.arange(5.0)
    assert study.first_departure(x, np.ones(5), np.array([1, 1.01, 1.06, 1.2, 1.0])) == 2.0
    assert np.isnan(study.first_departure(x, np.ones(5), np.ones(5)))


def test_max_index_difference():
    a, b = _sobol(3), _sobol(3)
    b.ST = b.ST + np.array([0.0, 0.2, 0.0])
    assert study.max_index_difference(a, b) == pytest.approx(0.2)
    assert study.max_index_difference(a, a) == 0.0


def test_rare_check_of_a_model_against_itself():
    from test_uq import T, linear_model

    rc = study.rare_check(linear_model, linear_model, T, 1e-4, 2, n_direct=1000, n_surrogate=1000)
    assert rc.direct.pf == pytest.approx(rc.surrogate.pf, rel=1e-12) and rc.direct.lo <= 1e-4 <= rc.direct.hi
    assert np.isnan(rc.beta_departure) and np.isnan(rc.beta_edge)
    assert rc.beta_line[0] == 0 and rc.u_direct[-1] > rc.design.u_lim  # the line runs past the design point


def test_same_ranking_both_sides():
    conf = np.array([0.04, 0.001, 0.005, 0.005])
    a = SimpleNamespace(S1=np.array([0.7, 0.001, 0.15, 0.14]), S1_conf=conf)
    b = SimpleNamespace(S1=np.array([0.7, 0.004, 0.15, 0.14]), S1_conf=conf)   # differs only below the floor
    c = SimpleNamespace(S1=np.array([0.7, 0.001, 0.12, 0.14]), S1_conf=conf)   # m_c and m_p swapped, beyond conf
    d = SimpleNamespace(S1=np.array([0.7, 0.001, 0.138, 0.14]), S1_conf=conf)  # swapped, within both intervals
    e = SimpleNamespace(S1=np.array([0.1, 0.001, 0.15, 0.14]), S1_conf=conf)   # EI no longer first
    assert study.same_ranking(a, b) and study.same_ranking(a, d)
    assert not study.same_ranking(a, c) and not study.same_ranking(a, e)

