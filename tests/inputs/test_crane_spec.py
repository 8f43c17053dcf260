"""One crane specification (:class:`cranelib.inputs.CraneSpec`) and the one time-step rule: any speed a user can
name runs, in the library, every command and the book, and agrees with an independent integrator."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cranelib as cl
from cranelib import book as bu
from cranelib.__main__ import main
from cranelib.inputs import CRANE_KEYS, CraneSpec
from cranelib.physics import time_step


# --------------------------------------------------------------------------- the rule
@pytest.mark.parametrize("v, n", [(0.4, 1500), (1.5, 400), (3.0, 200), (0.7, 858), (1.3, 462), (0.3, 2000)])
def test_the_step_is_the_largest_at_most_dt_max_that_divides_the_crossing(v, n):
    t_end = 6.0 / v
    dt, steps = time_step(t_end, 0.01)
    assert steps == n and dt <= 0.01 * (1 + 1e-12)
    assert math.isclose(steps * dt, t_end, rel_tol=1e-14)
    assert t_end / (steps - 1) > 0.01  # one step fewer would exceed dt_max: the largest such step
    spec = CraneSpec(v=v)
    assert (spec.dt, spec.n_steps) == (dt, n) and spec.params.t[-1] == pytest.approx(t_end, rel=1e-14)


def test_where_dt_max_divides_the_crossing_it_is_the_step_itself():
    assert time_step(15.0, 0.01) == (0.01, 1500)
    assert CraneSpec().params == cl.CraneParams()  # the paper's crane: bit for bit the paper's configuration
    assert time_step(2.0, 0.01, min_steps=400) == (0.005, 400)


@pytest.mark.parametrize("t_end, dt_max, message", [(0.0, 0.01, "t_end = 0.0 s is invalid"),
                                                    (15.0, -1.0, "dt_max = -1.0 s is invalid"),
                                                    (15.0, math.nan, "dt_max = nan s is invalid")])
def test_the_rule_refuses_a_bad_crossing_or_step(t_end, dt_max, message):
    with pytest.raises(ValueError, match=message):
        time_step(t_end, dt_max)


def test_craneparams_names_the_step_the_rule_would_take():
    with pytest.raises(ValueError, match=r"dt = 0.01 s is invalid: it must divide .* e.g. dt = 0.00999000999000999 s"):
        cl.CraneParams(v=0.7)


# --------------------------------------------------------------------------- the specification
def test_a_mapping_builds_the_crane_its_inputs_and_its_records():
    spec = CraneSpec.from_mapping({"v": 0.7, "EI": 5e4, "sigma": 0.2}, dt_max=0.01, n_modes=6)
    assert (spec.params.v, spec.params.EI, spec.params.n_modes) == (0.7, 5e4, 6)
    assert spec.inputs.sigma == 0.2 and spec.inputs.base == spec.params
    assert np.array_equal(spec.inputs.mean, spec.params.inputs())
    assert spec.differences() == {"v": (0.7, 0.4), "EI": (5e4, 4.5e4), "sigma": (0.2, 0.1)}
    assert CraneSpec.from_mapping(spec.block(), n_modes=6) == spec
    assert tuple(spec.block()) == CRANE_KEYS and CraneSpec().is_papers and not spec.is_papers
    assert "858 steps over L/v = 8.57143 s" in spec.step_text()
    same = CraneSpec.from_mapping({"v": 0.7}).replace(v=0.4)
    assert same.params == cl.CraneParams()


@pytest.mark.parametrize("crane, message", [
    ({"vv": 1.5}, r"^crane: unknown key 'vv'; allowed: L, v, EI, m_b, m_c, m_p, l, sigma, theta0, dtheta0$"),
    ({"v": -1.5}, r"^crane: v = -1.5 m/s is invalid; allowed range: v > 0$"),
    ({"EI": True}, r"^crane: EI = True is invalid"),
    ({"sigma": 1.5}, r"^crane: sigma = 1.5 is invalid; allowed range: 0 < sigma < 1$"),
    ({"theta0": 2.0}, r"^crane: theta0 = 2.0 rad is invalid; allowed range: \|theta0\| < pi/2$"),
])
def test_a_bad_mapping_is_one_line_naming_key_value_and_range(crane, message):
    with pytest.raises(ValueError, match=message):
        CraneSpec.from_mapping(crane)


# --------------------------------------------------------------------------- any speed runs, and is right
# (each also agrees with DOP853 as the paper's speed does: tests/physics/test_independent_solver.py)
@pytest.mark.parametrize("v, n", [("0.7", 858), ("1.3", 462)])
def test_the_command_line_runs_any_speed_and_states_the_step(tmp_path, capsys, v, n):
    out = tmp_path / "runs.npz"
    assert main(["simulate", "--samples", "3", "--v", v, "--out", str(out), "--quiet"]) == 0
    R = cl.BatchResponse.load(out)
    assert R.t.size == n + 1 and R.t[-1] == pytest.approx(6.0 / float(v), rel=1e-14)
    assert main(["simulate", "--samples", "3", "--v", v, "--out", str(tmp_path / "b.npz")]) == 0
    err = capsys.readouterr().err
    assert f"time step: dt = {6.0 / float(v) / n:.6g} s ({n} steps over L/v" in err


def test_the_command_line_takes_the_whole_crane_and_names_a_bad_option(tmp_path, capsys):
    out = tmp_path / "runs.npz"
    assert main(["simulate", "--samples", "2", "--L", "8", "--m-b", "200", "--sigma", "0.05", "--out", str(out),
                 "--quiet"]) == 0
    X = np.load(out)["X"] if "X" in np.load(out).files else None
    R = cl.BatchResponse.load(out)
    assert R.t[-1] == pytest.approx(8.0 / 0.4)
    if X is not None:
        assert np.all(np.abs(X[:, 1] / 200 - 1) < 0.5)
    assert main(["simulate", "--samples", "2", "--m-b", "-1", "--out", str(tmp_path / "x.npz")]) == 2
    assert capsys.readouterr().err.strip() == "error: --m-b = -1.0 kg/m is invalid; allowed range: m_b > 0"


def test_a_crane_block_at_any_speed_runs_in_the_book():
    bu.check_values({"crane": {"v": 0.7}, "dt": 0.01, "n_modes": 10})  # refused before this rule
    base = bu.check_crane({"v": 0.7}, dt=0.01, n_modes=10)
    assert base.n_steps == 858 and base.dt == time_step(6 / 0.7, 0.01)[0]
    note = bu.crane_note({"v": 0.7}, 0.01)
    assert "v = 0.7 m/s instead of the paper's 0.4 m/s" in note and "time step is 0.00999001 s" in note
    assert "time step" not in bu.crane_note({"v": 1.5}, 0.01)  # 0.01 s divides 4 s: nothing to say
    assert bu.crane_spec({"sigma": 0.2}).inputs.sigma == 0.2
