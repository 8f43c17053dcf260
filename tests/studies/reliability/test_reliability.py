"""Reliability estimates against closed forms and against each other (cranelib.studies.reliability)."""

import math
import sys

import numpy as np
import pytest
from scipy.stats import norm

import cranelib as cl
from cranelib.studies.reliability import METHODS, ReliabilityEstimate, reliability

MU = cl.CraneParams().inputs()
SIGMA = 0.1
K = 0.2 * MU[0] / (MU[2] + MU[3])  # u = K (m_c + m_p) / EI: 0.2 m at the mean inputs


def static_like(X):
    """A closed-form limit state: ``u_max > lim`` iff ``K (m_c + m_p) - lim EI > 0``, a normal variable."""
    return K * (X[:, 2] + X[:, 3]) / X[:, 0]


def exact(lim):
    m = K * (MU[2] + MU[3]) - lim * MU[0]
    sd = SIGMA * math.sqrt(K**2 * (MU[2] ** 2 + MU[3] ** 2) + lim**2 * MU[0] ** 2)
    return float(norm.cdf(m / sd))


@pytest.mark.parametrize("lim", [0.30, 0.41])
def test_active_learning_finds_a_closed_form_probability_with_few_runs(lim):
    r = reliability(lim, method="active", model=static_like, seed=3)
    p = exact(lim)
    assert r.lo <= p <= r.hi, (r.prob, r.lo, r.hi, p)
    assert abs(r.prob / p - 1) < 0.10 and r.hi / r.lo < 1.3
    assert r.n_direct < 250 and r.check_agreement >= 0.9 and r.n_check > 0
    assert r.beta == pytest.approx(-norm.ppf(p), abs=0.05)  # a linear limit state: FORM is exact
    # direct runs are counted, training and checks included: at least the start design and the check points
    assert r.n_direct >= 24 + r.n_check and r.history[-1][0] <= r.n_direct


def test_crude_monte_carlo_interval_covers_the_exact_value():
    lim = 0.25
    r = reliability(lim, method="direct", model=static_like, seed=5, max_direct=20_000, rel_halfwidth=0.1)
    p = exact(lim)
    assert r.lo <= p <= r.hi and r.n_direct <= 20_001
    assert (r.hi - r.lo) / 2 <= 0.1 * r.prob * 1.05  # stopped at the asked precision (Clopper-Pearson)


def test_importance_sampling_on_the_closed_form():
    lim = 0.35
    r = reliability(lim, method="is", model=static_like, seed=7, max_direct=6000, rel_halfwidth=0.1)
    # OpenTURNS' 95 % interval misses at this seed (1 of 8 seeds tried); its estimate lies within 3.29
    # standard errors (a 99.9 % band) of the exact value, and it stopped at the asked precision
    assert abs(r.prob - exact(lim)) <= 3.29 * r.cov * r.prob
    assert r.lo < r.prob < r.hi and 1.96 * r.cov <= 0.1 * 1.02 and r.n_direct <= 6000 + 1000


def test_same_seed_same_numbers_and_the_record_is_complete():
    a = reliability(0.3, method="active", model=static_like, seed=11)
    b = reliability(0.3, method="active", model=static_like, seed=11)
    assert (a.prob, a.lo, a.hi, a.n_direct) == (b.prob, b.lo, b.hi, b.n_direct)
    d = a.to_dict()
    assert isinstance(a, ReliabilityEstimate) and d["method"] == "active" and d["limit"] == 0.3
    # crude MC would need far more runs for the same interval than active learning used
    assert d["crude_runs_for_same_interval"] > 10 * a.n_direct


@pytest.mark.parametrize("limit, match", [(-0.1, "limit = -0.1"), (float("nan"), "limit = nan"), (0.0, "limit = 0.0"),
                                          (50.0, "limit = 50.0 m")])
def test_bad_limits_are_one_line_errors(limit, match):
    with pytest.raises(ValueError, match=match) as e:
        reliability(limit, method="active", model=static_like, seed=0)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("method", ["active", "is"])
def test_a_limit_not_above_the_mean_response_is_refused_by_the_design_point_methods(method):
    """Below u_max at the mean inputs the exceedance is not rare; the active method used to call it "beyond what
    the model produces" (the index's size without its side), FORM to fail inside OpenTURNS."""
    with pytest.raises(ValueError, match=rf"limit = 0.05 m is invalid for method = '{method}'; allowed range: "
                                         r"limit > 0.2 m, u_max at the mean inputs .*method='direct'") as e:
        reliability(0.05, method=method, model=static_like, seed=0)
    assert "\n" not in str(e.value)
    direct = reliability(0.05, method="direct", model=static_like, seed=0, max_direct=2000)
    assert direct.lo <= exact(0.05) <= direct.hi


def test_importance_sampling_keeps_to_its_budget_and_says_why_not():
    with pytest.raises(ValueError, match=r"max_direct = 50 is too small for method='is': FORM took \d+ direct runs .*"
                                         r"allowed here: max_direct >= \d+"):
        reliability(0.3, method="is", model=static_like, seed=0, max_direct=50)
    r = reliability(0.3, method="is", model=static_like, seed=0, max_direct=400)
    assert r.n_direct <= 400 + 1  # the budget, besides the run at the mean inputs


def test_form_leaving_the_physical_inputs_is_one_line():
    """Far in the tail FORM's first steps reach a negative stiffness on the solver (OpenTURNS raised its own
    RuntimeError with a traceback in the text)."""
    with pytest.raises(ValueError, match=r"limit = 0.7 m: FORM found no design point after \d+ direct runs \(a step "
                                         r"reached EI = -[0-9.e+]+\)") as e:
        reliability(0.7, method="is", seed=1)
    assert "\n" not in str(e.value) and "Traceback" not in str(e.value)


def test_bad_options_are_one_line_errors():
    with pytest.raises(ValueError, match="method = 'mc' is invalid; allowed: 'direct', 'is', 'active'"):
        reliability(0.3, method="mc", model=static_like)
    with pytest.raises(ValueError, match="sigma = 1.5 is invalid"):
        reliability(0.3, inputs=cl.InputDistribution(sigma=1.5), model=static_like)
    with pytest.raises(ValueError, match="inputs"):
        reliability(0.3, inputs=cl.CraneParams(), model=static_like)
    with pytest.raises(ValueError, match="returned a non-finite value at row 0"):
        reliability(0.3, model=lambda X: np.full(len(X), np.nan))
    assert METHODS == ("direct", "is", "active")


def test_progress_bar_counts_the_direct_runs_and_plain_lines_without_tqdm(capsys, monkeypatch):
    pytest.importorskip("tqdm")
    quiet = reliability(0.3, method="direct", model=static_like, seed=3, max_direct=3000)
    assert capsys.readouterr().err == ""
    r = reliability(0.3, method="direct", model=static_like, seed=3, max_direct=3000, progress=True)
    assert (r.prob, r.lo, r.hi, r.n_direct) == (quiet.prob, quiet.lo, quiet.hi, quiet.n_direct)  # shown, not changed
    frames = [f for f in capsys.readouterr().err.replace("\n", "\r").split("\r") if f.strip()]
    assert frames[0].startswith("P(u_max > 0.3 m), direct:") and "0/3000" in frames[0]
    assert f"{r.n_direct}/{r.n_direct}" in frames[-1] and "100%" in frames[-1]  # ends full at the runs used
    assert "direct: 3000 runs, " in frames[-1]  # each step's state beside the bar
    monkeypatch.setitem(sys.modules, "tqdm", None)  # the [progress] extra missing: one plain line per step
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    reliability(0.3, method="direct", model=static_like, seed=3, max_direct=3000, progress=True)
    assert capsys.readouterr().err.splitlines() == [f"direct: {n} runs, {k} exceedances"
                                                    for n, k in ((1000, 1), (2000, 2), (3000, 2))]


def test_an_interrupt_takes_the_bar_away(capsys):
    pytest.importorskip("tqdm")
    calls = []

    def interrupted(X):
        calls.append(len(X))
        if len(calls) == 3:
            raise KeyboardInterrupt
        return static_like(X)

    with pytest.raises(KeyboardInterrupt):
        reliability(0.3, method="direct", model=interrupted, seed=3, max_direct=5000, progress=True)
    err = capsys.readouterr().err
    assert "P(u_max > 0.3 m), direct:" in err and err.rsplit("\r", 1)[-1].strip() == ""  # cleared, no line left


@pytest.mark.slow
def test_active_learning_on_the_solver_agrees_with_direct_importance_sampling():
    lim = 0.30  # about 1.3e-3 for the paper's crane
    act = reliability(lim, method="active", seed=1)
    ref = reliability(lim, method="is", seed=2, rel_halfwidth=0.05, max_direct=20_000)
    assert act.n_direct <= 1000
    assert abs(act.prob / ref.prob - 1) < 0.10, (act.prob, ref.prob)
    assert act.lo <= ref.hi and ref.lo <= act.hi  # the intervals overlap


# ----------------------------------------------------------------------------------------------- the stated rules
@pytest.mark.parametrize("lim, rel_halfwidth", [(0.30, 0.1), (0.30, 0.05), (0.41, 0.1)])
def test_active_learning_stops_at_the_first_refit_below_a_quarter_of_the_half_width(lim, rel_halfwidth):
    """The documented rule: learning stops at the first refit whose expected misclassified share (of the learning
    population) is at most rel_halfwidth / 4, and the estimate's population grows until z sd / p <= rel_halfwidth / 4;
    the interval is p -+ (z sd + misclassified p). Checked on the history, not through the final number (a looser
    threshold still lands near the truth here)."""
    r = reliability(lim, method="active", model=static_like, seed=3, rel_halfwidth=rel_halfwidth)
    mis = [m for _, _, m in r.history]
    assert mis[-1] <= rel_halfwidth / 4, mis
    assert all(m > rel_halfwidth / 4 for m in mis[:-1]), mis
    assert r.n_direct + 4 + 40 <= 1000 + 1  # not the budget's stop: the rule's
    z = norm.ppf(0.975)
    assert z * r.cov <= rel_halfwidth / 4
    assert r.hi - r.prob == pytest.approx(z * r.cov * r.prob + r.misclassified * r.prob, rel=1e-12)
    assert r.prob - r.lo == pytest.approx(r.hi - r.prob, rel=1e-12)


def test_active_learning_on_a_spent_budget_stops_with_the_last_estimate():
    """Budget spent: the last refit is estimated once more and learning stops there, its share unmet."""
    r = reliability(0.41, method="active", model=static_like, seed=3, rel_halfwidth=0.02, max_direct=80)
    n_last, _, mis_last = r.history[-1]
    assert mis_last > 0.02 / 4 and n_last + 4 + 40 > 80 and r.history[-2][0] == n_last
    assert r.n_direct <= 80 + 1 + 40  # the check runs come on top of the learning budget


def test_crude_monte_carlo_stops_at_the_first_block_narrow_enough():
    """The rule: blocks of 1000 until the Clopper-Pearson half-width is at most rel_halfwidth * p; the block before
    the stop (the same draws: max_direct one block less) was not narrow enough."""
    r = reliability(0.25, method="direct", model=static_like, seed=5, max_direct=20_000, rel_halfwidth=0.1)
    n = r.n_direct - 1  # the run at the mean inputs aside
    assert n % 1000 == 0 and n < 20_000 and (r.hi - r.lo) / 2 <= 0.1 * r.prob
    before = reliability(0.25, method="direct", model=static_like, seed=5, max_direct=n - 1000, rel_halfwidth=0.1)
    assert before.n_direct == n - 1000 + 1 and (before.hi - before.lo) / 2 > 0.1 * before.prob


# ----------------------------------------------------------------------------------------------- the JSON record
@pytest.mark.parametrize("method, args", [
    ("direct", ["--limit", "0.25", "--max-direct", "300"]),  # the solver itself (it wrote no file: ndarray bounds)
    ("is", ["--limit", "0.3", "--max-direct", "3000"]),
    ("active", ["--limit", "0.3"]),
])
def test_cli_json_of_every_method_is_written_and_reads_back_into_the_same_record(method, args, tmp_path, monkeypatch,
                                                                                capsys):
    import json

    import cranelib.studies.reliability as rel
    from cranelib.__main__ import main

    made = []

    def spy(limit, **kw):  # the command's estimate, on the closed form except for "direct" (the solver, quick)
        if method != "direct":
            kw["model"] = static_like
        made.append(reliability(limit, **kw))
        return made[-1]

    monkeypatch.setattr(rel, "reliability", spy)
    out = tmp_path / "p.json"
    assert main(["reliability", "--method", method, *args, "--json", str(out), "--quiet"]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json"]  # atomic: no temporary file left
    d = json.loads(out.read_text())
    back = ReliabilityEstimate.from_dict(d)
    assert back == made[0]
    assert all(type(getattr(rec, k)) is float for rec in (made[0], back) for k in ("prob", "lo", "hi", "cov"))
    assert d["crude_runs_for_same_interval"] == made[0].crude_runs_for_same_interval
    assert ReliabilityEstimate.from_dict(json.loads(json.dumps(back.to_dict()))) == back
    with pytest.raises(ValueError, match="a reliability record has no field 'p'"):
        ReliabilityEstimate.from_dict({**d, "p": 1})
