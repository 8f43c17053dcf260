"""The reliability and design studies over any simulator (issue 34): a simulator plugs in as the model, a user's own
model in a CallableSimulator gives the same numbers as the same function given directly, and the design study's
meta-model certificates decide with a few dozen runs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.stats import norm

import cranelib as cl
from cranelib.physics import CallableSimulator, CraneSimulator, ModalSimulator, peak_model
from cranelib.studies.design import CHECK_RATIO, DesignSettings, GirderFamily, design
from cranelib.studies.reliability import reliability

MU = cl.CraneParams().inputs()
K = 0.2 * MU[0] / (MU[2] + MU[3])
T = np.linspace(0.0, 1.0, 5)
SHAPE = np.array([0.0, 0.5, 1.0, 0.7, 0.2])  # a curve whose peak is its amplitude


def static_like(X):
    return K * (X[:, 2] + X[:, 3]) / X[:, 0]


def one_curve(x):
    return static_like(x[None])[0] * SHAPE


def test_a_users_model_as_a_simulator_gives_the_numbers_of_the_same_function():
    sim = CallableSimulator(one_curve, cl.INPUT_NAMES, cl.INPUT_UNITS, T)
    a = reliability(0.3, method="active", model=static_like, seed=3)
    b = reliability(0.3, method="active", model=sim, seed=3)
    assert (a.prob, a.lo, a.hi, a.n_direct) == (b.prob, b.lo, b.hi, b.n_direct)
    assert sim.cost_per_run is not None and sim.cost_per_run > 0


class ClosedForm(CraneSimulator):
    """A crane simulator whose peak is ``u_static (1 + 0.1 v / s)``: the design study's exact test case."""

    def curves(self, X):
        s = (self.base.EI / GirderFamily().base.EI) ** 0.25  # the base's mean stiffness gives the scale
        b = self.base
        u = (X[:, 2] + X[:, 3]) * b.g * b.L ** 3 / (48 * X[:, 0]) * (1 + 0.1 * b.v / s)
        return u[:, None] * SHAPE


def test_peak_model_moves_a_crane_simulator_to_each_configuration():
    sim = ClosedForm()
    p = GirderFamily().params(2.0, 1.5)
    X = p.inputs()[None]
    u = peak_model(sim, per_params=True)(X, p)
    b = p
    assert u[0] == pytest.approx((b.m_c + b.m_p) * b.g * b.L ** 3 / (48 * b.EI) * (1 + 0.1 * 1.5 / 2.0), rel=1e-12)
    assert sim.base == cl.CraneParams()  # the simulator itself is not changed: a copy runs on p
    moved = sim.with_base(p)
    assert moved.base is p and moved.cost_per_run is None and type(moved) is ClosedForm


def test_a_simulator_on_another_crane_and_a_fixed_simulator_in_design_are_refused():
    sim = ModalSimulator(cl.CraneParams(v=1.0))
    with pytest.raises(ValueError, match="inputs: its base configuration differs from the simulator's"):
        reliability(0.3, model=sim, inputs=cl.InputDistribution(cl.CraneParams()))
    fixed = CallableSimulator(one_curve, cl.INPUT_NAMES, cl.INPUT_UNITS, T)
    with pytest.raises(TypeError, match="has no with_base"):
        design([1.0], model=fixed)
    other = CallableSimulator(lambda x: np.zeros(5), ("a", "b"), ("m", "m"), T)
    with pytest.raises(ValueError, match="has inputs \\('a', 'b'\\); allowed: the crane's"):
        reliability(0.3, model=other)
    with pytest.raises(ValueError, match="certificate = 'x' is invalid; allowed: 'is', 'meta'"):
        DesignSettings(certificate="x")


def _exact_p(s, v, limit=0.01, sigma=0.1):
    b = GirderFamily().base
    k = b.g * b.L ** 3 / 48 * (1 + 0.1 * v / s)
    EI = b.EI * s ** 4
    return norm.cdf((k * (b.m_c + b.m_p) - limit * EI) / math.hypot(k * sigma * math.hypot(b.m_c, b.m_p),
                                                                     limit * sigma * EI))


@pytest.mark.slow
def test_meta_certificates_decide_with_few_runs_and_hold_the_exact_probability():
    v = 1.5
    s_star = brentq(lambda s: math.log(_exact_p(s, v)) - math.log(1e-3), 1.0, 4.0, xtol=1e-13)
    st = DesignSettings(n_init=20, n_population=5000, certificate="meta", meta_block=25, n_verify=400)
    r = design([v], model=ClosedForm(), seed=3, settings=st)
    d = r.designs[0]
    assert d.certified and d.s_design == pytest.approx(s_star / math.sqrt(CHECK_RATIO), rel=2.5e-3)
    for ver in d.verifications:
        assert ver.n_direct <= 2 * 400
        assert ver.lo <= _exact_p(ver.s_design, v) <= ver.hi and ver.lo_check <= _exact_p(ver.s_check, v) <= ver.hi_check
    assert d.verification.n_direct <= 100  # a few dozen runs per certificate (direct IS takes thousands)


@pytest.mark.slow
def test_the_fe_girder_plugs_into_reliability_and_agrees_with_the_modal_solver():
    pytest.importorskip("openseespy")
    from cranelib.fe import EndSegments, FESimulator

    fam = GirderFamily()
    p = fam.params(2.35, 3.0)
    fe = FESimulator(p, n_elements=6)
    moved = fe.with_base(fam.params(2.3, 3.0))
    assert moved.n_elements == 6 and moved.base.EI == fam.params(2.3, 3.0).EI and fe.base is p
    a = reliability(0.01, inputs=fam.inputs(2.35, 3.0), model=fe, seed=0)
    b = reliability(0.01, inputs=fam.inputs(2.35, 3.0), model=ModalSimulator(p.replace(n_modes=20)), seed=0)
    assert a.n_direct < 200 and abs(a.prob / b.prob - 1) < 0.05  # u_max agree to ~3e-4: the same probability
    ends = FESimulator(p, n_elements=6, section=EndSegments())
    c = reliability(0.01, inputs=fam.inputs(2.35, 3.0), model=ends, seed=0)
    assert c.prob < a.prob  # stiffer ends: a smaller deflection, a rarer exceedance
