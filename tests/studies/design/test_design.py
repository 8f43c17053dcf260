"""The girder design study (issue 20): the search on closed forms with exact answers, the verification, the peer,
bad requests and the command line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.stats import norm

from cranelib.__main__ import main
from cranelib.physics.params import CraneParams
from cranelib.studies.design import (CHECK_RATIO, DesignSettings, GirderFamily, NoDesignError, Requirement,
                                     Verification, brute_force, check_speeds, design, static_root, verify_design)
from cranelib.studies.design.search import _secant

FAM = GirderFamily()
B = FAM.base
K = B.g * B.L ** 3 / 48.0
SMALL = DesignSettings(n_init=20, n_population=5000, n_block=1000, n_verify=8000)


def _dyn(s, v):
    """A speed- and stiffness-dependent amplification factor (a moving-load-like rise with v / s)."""
    return 1.0 + 0.1 * v / s + 0.05 * math.sin(2.0 * v)


def closed_model(X, params):
    """``u_max = (m_c + m_p) g L³ / (48 EI) · D(s, v)``: ``u_max > limit`` is a normal linear limit state in z."""
    s = (params.EI / B.EI) ** 0.25
    return K * (X[:, 2] + X[:, 3]) / X[:, 0] * _dyn(s, params.v)


def exact_p(s, v, limit=0.01, sigma=0.1):
    """``P(k D (m_c + m_p) - limit EI > 0)`` with ``m_c, m_p, EI`` independent normals."""
    d, EI = _dyn(s, v), B.EI * s ** 4
    mean = K * d * (B.m_c + B.m_p) - limit * EI
    sd = math.hypot(K * d * sigma * math.hypot(B.m_c, B.m_p), limit * sigma * EI)
    return norm.cdf(mean / sd)


def exact_root(v, pf=1e-3, limit=0.01):
    return brentq(lambda s: math.log(exact_p(s, v, limit)) - math.log(pf), 1.0, 4.0, xtol=1e-13)


# ----------------------------------------------------------------------------------------------- the problem
def test_family_time_grid_covers_the_pass_with_small_steps():
    for s, v in [(1.0, 0.2), (2.3, 0.7), (2.3, 1.3), (4.0, 3.0)]:
        p = FAM.params(s, v)
        assert p.EI == pytest.approx(4.5e4 * s ** 4) and p.m_b == pytest.approx(163.2 * s ** 2)
        assert p.v == v and p.t[-1] == pytest.approx(B.L / v) and p.dt <= 0.01
        assert (p.m_c, p.m_p, p.l) == (B.m_c, B.m_p, B.l)
    assert FAM.mass(1.0) == pytest.approx(163.2) and FAM.f1(2.0) == pytest.approx(2 * FAM.f1(1.0))
    assert FAM.alpha(1.0, 0.4) == pytest.approx(0.4 / (2 * FAM.f1(1.0) * 6.0))


def test_static_root_is_exact_for_the_static_deflection():
    req = Requirement()
    s0 = static_root(FAM, req)
    # the static deflection's limit state is the closed form with D = 1
    d = K * (B.m_c + B.m_p) - req.limit * B.EI * s0 ** 4
    sd = math.hypot(K * 0.1 * math.hypot(B.m_c, B.m_p), req.limit * 0.1 * B.EI * s0 ** 4)
    assert norm.cdf(d / sd) == pytest.approx(1e-3, rel=1e-9)
    assert math.isnan(static_root(FAM, Requirement(limit=1.2, quantity="daf")))


# ----------------------------------------------------------------------------------------------- the search
def test_design_finds_the_exact_root_of_a_closed_form_and_certifies_it():
    speeds = (0.4, 3.0)
    r = design(speeds, model=closed_model, seed=3, settings=DesignSettings(n_init=20, n_verify=8000))
    assert r.accuracy["converged"] and r.certified
    for d in r.designs:
        s_star = exact_root(d.v)
        # to the search's tolerance: the exact P at the found root inside the surrogate's interval, and
        # the root within the 20 000-point population's sampling error (1.3 % on P, about 1.2e-4 on s)
        assert d.p_root_lo <= exact_p(d.s_root, d.v) <= d.p_root_hi
        assert d.s_root == pytest.approx(s_star, rel=3e-4)
        assert d.s_design == pytest.approx(d.verification.s_design)
        assert d.s_design == pytest.approx(d.s_root / math.sqrt(CHECK_RATIO)) or len(d.verifications) > 1
        # the truth agrees with the certificates: feasible at s_design, not at 0.995 s_design
        assert exact_p(d.s_design, d.v) <= 1e-3 < exact_p(CHECK_RATIO * d.s_design, d.v)
        assert d.mass == pytest.approx(163.2 * d.s_design ** 2)
    assert exact_root(3.0) > exact_root(0.4)  # the closed form's amplification grows with v: a heavier girder
    assert r.n_direct == r.n_train + r.n_verify and r.n_train <= SMALL.max_train
    assert r.accuracy["max_rel_error"] < 0.01
    d = r.to_dict()
    json.dumps(d)
    assert d["certified"] is True and "surrogate" not in d and len(d["designs"]) == 2


def test_design_of_the_amplification_factor():
    """``DAF = D(s, v) exp(0.05 z_l)``: ``P(DAF > 1.3) = Phi((log D - log 1.3) / 0.05)``, exact root."""

    def model(X, params):
        s = (params.EI / B.EI) ** 0.25
        z_l = (X[:, 4] / B.l - 1.0) / 0.1
        return K * (X[:, 2] + X[:, 3]) / X[:, 0] * _dyn(s, params.v) * np.exp(0.05 * z_l)

    v, limit = 3.0, 1.3
    target = math.exp(math.log(limit) - 0.05 * norm.isf(1e-3))
    s_star = brentq(lambda s: _dyn(s, v) - target, 0.5, 4.0, xtol=1e-13)
    r = design([v], Requirement(limit=limit, quantity="daf"), model=model, seed=1, settings=SMALL)
    d = r.designs[0]

    def p_exact(s):
        return norm.sf((math.log(limit) - math.log(_dyn(s, v))) / 0.05)

    # P falls slowly with s here (d log P / d log s is about -8), so s is known to a few 0.1 %
    assert d.p_root_lo <= p_exact(d.s_root) <= d.p_root_hi
    assert d.s_root == pytest.approx(s_star, rel=5e-3)
    for ver in d.verifications:  # the direct estimates hold the truth in their intervals
        assert ver.lo <= p_exact(ver.s_design) <= ver.hi and ver.lo_check <= p_exact(ver.s_check) <= ver.hi_check


def test_no_scale_in_the_range_meets_the_requirement():
    with pytest.raises(NoDesignError, match=r"no girder scale s in \[0.5, 4\] meets .*static deflection alone needs"):
        design([0.4], Requirement(limit=1e-4), model=closed_model)
    fam = GirderFamily(s_range=(0.5, exact_root(3.0) * 0.99))  # the static root is inside, the dynamic one is not
    with pytest.raises(NoDesignError, match=r"no girder scale s in \[0.5, .*\] meets the requirement at v = 3 m/s"):
        design([3.0], family=fam, model=closed_model, settings=SMALL)
    fam = GirderFamily(s_range=(exact_root(0.4) * 1.05, 4.0))
    with pytest.raises(NoDesignError, match="every girder scale s in .* meets"):
        design([0.4], family=fam, model=closed_model, settings=SMALL)


# ----------------------------------------------------------------------------------------------- verification
def test_verification_certifies_only_a_design_within_half_a_per_cent_of_the_lightest():
    v = 1.5
    s_star = exact_root(v)
    good = verify_design(s_star / math.sqrt(CHECK_RATIO), v, model=closed_model, seed=2)
    assert good.certified and good.hi <= 1e-3 < good.lo_check
    assert good.n_direct == 2 * good.n_samples and good.s_check == pytest.approx(CHECK_RATIO * good.s_design)
    heavy = verify_design(1.02 * s_star, v, model=closed_model, seed=2)  # feasible, but not the lightest
    assert heavy.feasible and not heavy.lightest and not heavy.certified
    light = verify_design(0.99 * s_star, v, model=closed_model, seed=2)  # infeasible
    assert not light.feasible and not light.certified and light.lo > 1e-3


@pytest.mark.parametrize("s, feasible", [(0.5, False), (0.8, False), (4.0, True), (10.0, True)])
def test_verification_decides_a_design_far_from_the_lightest(s, feasible):
    """A girder far on either side of the answer: FORM's steps used to reach a negative stiffness there (an
    OpenTURNS "model returned nan" RuntimeError); now plain Monte Carlo where the mean already fails, and the
    static design point's ray where FORM fails far in the tail. Checked against the exact probability."""
    v = 1.0
    r = verify_design(s, v, model=closed_model, seed=4, n_max=2000)
    assert r.feasible is feasible and not r.certified and 0.0 <= r.lo <= r.prob <= r.hi
    p = exact_p(s, v)
    assert (p > 1e-3) is not feasible and (r.lo > 1e-3 if not feasible else r.hi <= 1e-3)


def test_verification_with_the_solver_far_in_the_tail():
    r = verify_design(4.0, 1.0, seed=1, n_max=1000)  # the failure reported: a very safe girder, the real model
    assert r.feasible and not r.lightest and r.n_direct >= 2 * r.n_samples


def test_verification_needs_draws_in_the_hundreds():
    with pytest.raises(ValueError, match=r"n_max = 10 is invalid; allowed range: n_max >= 100"):
        verify_design(1.0, 1.0, model=closed_model, n_max=10)


def test_secant_moves_the_root_the_right_way():
    def ver(s, p, pc):
        return Verification(v=1.0, s_design=s, s_check=CHECK_RATIO * s, prob=p, lo=p, hi=p, prob_check=pc,
                            lo_check=pc, hi_check=pc, n_samples=1, n_direct=2, feasible=False, lightest=False)

    # log P linear in log s: the secant is exact
    slope = -100.0
    P = lambda s: 1e-3 * (s / 2.0) ** slope  # noqa: E731
    assert _secant(ver(2.1, P(2.1), P(CHECK_RATIO * 2.1)), 1e-3) == pytest.approx(2.0, rel=1e-12)
    assert _secant(ver(2.0, 0.0, 0.0), 1e-3) < CHECK_RATIO * 2.0  # nothing fails anywhere: lighter
    assert _secant(ver(2.0, 0.5, 0.5), 1e-3) > 2.0  # everything fails: heavier


def test_brute_force_peer_brackets_the_exact_root():
    v = 0.4
    (b,) = brute_force([v], model=closed_model, seed=0, n_samples=2000)
    s_star = exact_root(v)
    assert b.certified and s_star <= b.s_design <= s_star / CHECK_RATIO
    assert b.n_direct == b.n_form + b.steps * b.n_samples and b.steps >= 5
    json.dumps(b.to_dict())


# ----------------------------------------------------------------------------------------------- bad requests
@pytest.mark.parametrize("kw, message", [
    (dict(pf=0.0), "pf = 0.0 is invalid; allowed range: 0.0 < pf < 1.0"),
    (dict(pf=1.0), "pf = 1.0 is invalid"),
    (dict(pf=1e-20), "pf = 1e-20 is invalid; allowed range: 6.2e-16 <= pf < 1"),
    (dict(limit=0.0), "limit = 0.0 is invalid; allowed range: 0.0 < limit"),
    (dict(limit=-0.01), "limit = -0.01 is invalid"),
    (dict(limit=float("nan")), "limit = nan m is invalid"),
    (dict(quantity="peak"), "quantity = 'peak' is invalid; allowed: 'u_max', 'daf'"),
])
def test_bad_requirement(kw, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")) as e:
        Requirement(**kw)
    assert "\n" not in str(e.value)


def test_bad_speeds_and_family():
    with pytest.raises(ValueError, match=r"speed = 3.5 m/s is invalid; allowed range: 0.2 <= speed <= 3 m/s"):
        check_speeds([0.4, 3.5], FAM)
    with pytest.raises(ValueError, match="speed = 0.1 m/s is invalid"):
        design([0.1], model=closed_model)
    with pytest.raises(ValueError, match=r"speeds = \[\] is invalid"):
        check_speeds([], FAM)
    with pytest.raises(ValueError, match=r"s_range = \(0.5, 99.0\) is invalid; allowed: an upper end <= 6.9"):
        GirderFamily(s_range=(0.5, 99.0))
    with pytest.raises(ValueError, match="v_range = .* is invalid"):
        GirderFamily(v_range=(3.0, 0.2))
    with pytest.raises(ValueError, match="n_population = 10 is invalid"):
        DesignSettings(n_population=10)
    with pytest.raises(ValueError, match="v = 5 m/s is invalid"):
        FAM.params(2.0, 5)
    assert isinstance(FAM.base, CraneParams)


# ----------------------------------------------------------------------------------------------- command line
@pytest.mark.parametrize("args, message", [
    (["--speed", "3.5"], "error: speed = 3.5 m/s is invalid; allowed range: 0.2 <= speed <= 3 m/s"),
    (["--speed", "0.4", "--pf", "1.5"], "error: pf = 1.5 is invalid; allowed range: 0.0 < pf < 1.0"),
    (["--speed", "0.4", "--limit", "-1"], "error: limit = -1.0 is invalid; allowed range: 0.0 < limit"),
    (["--speed", "0.4", "--limit", "L/60000"], "error: no girder scale s in [0.5, 4] meets P(u_max > 0.0001 m)"),
    (["--speed", "0.4", "--limit", "abc"], "error: --limit = 'abc' is invalid"),
    (["--speed", "0.4", "--s-max", "99"], "error: s_range = (0.5, 99.0) is invalid"),
])
def test_cli_one_line_errors(capsys, args, message):
    assert main(["design", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1


def test_cli_refuses_to_overwrite_before_any_work(tmp_path, capsys):
    out = tmp_path / "d.json"
    out.write_text("{}")
    assert main(["design", "--speed", "0.4", "--json", str(out)]) == 2
    assert "already exists; refusing to overwrite it (pass --force" in capsys.readouterr().err
    assert out.read_text() == "{}"


@pytest.mark.slow
def test_cli_designs_one_speed_on_the_solver_and_writes_its_record(tmp_path, capsys):
    out = tmp_path / "d.json"
    assert main(["design", "--speed", "0.4", "--limit", "L/600", "--pf", "1e-3", "--json", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "lightest girder s*(v) meeting P(u_max > 0.01 m) <= 0.001" in text and "yes" in text
    rec = json.loads(out.read_text())
    d = rec["designs"][0]
    assert rec["speeds"] == [0.4] and rec["certified"] is True
    assert 2.3 < d["s_design"] < 2.4 and d["verifications"][-1]["hi"] <= 1e-3 < d["verifications"][-1]["lo_check"]


# ----------------------------------------------------------------------------------------------- the stated rules
def _certificates_as_stated(ver, pf=1e-3):
    """``feasible``: the upper end at s_design is <= pf; ``lightest``: the lower end at 0.995 s_design is > pf."""
    assert ver.feasible == (ver.hi <= pf) and ver.lightest == (ver.lo_check > pf), ver
    assert ver.certified == (ver.feasible and ver.lightest)


def test_the_lightest_certificate_is_judged_on_the_lower_end_at_the_check_point():
    """At s_check = s* itself (P = pf exactly) the check point's interval straddles pf: 0.995 s_design is not shown
    to fail, so the design is not certified the lightest (judged on the upper end it was: a certificate of nothing)."""
    v = 1.5
    s_star = exact_root(v)
    ver = verify_design(s_star / CHECK_RATIO, v, model=closed_model, seed=2, n_max=4000)
    assert ver.s_check == pytest.approx(s_star, rel=1e-12)
    assert ver.lo_check <= 1e-3 < ver.hi_check and not ver.lightest and not ver.certified
    _certificates_as_stated(ver)
    for s in (0.99 * s_star, 1.02 * s_star, s_star / math.sqrt(CHECK_RATIO), 4.0):
        _certificates_as_stated(verify_design(s, v, model=closed_model, seed=2, n_max=4000))
    (b,) = brute_force([0.4], model=closed_model, seed=0, n_samples=2000)
    _certificates_as_stated(b.verification)


def _closed_form_gp(v, s_box):
    """A DesignGP trained on the closed form at speed v (its target log(u_max / u_static) = log D(s, v))."""
    from cranelib.studies.design.problem import _limit_state
    from cranelib.studies.design.surrogate import DesignGP

    gp = DesignGP(s_box, (v, v), seed=0)
    rng = np.random.default_rng(0)
    S = np.exp(rng.uniform(*np.log(s_box), 24))
    U = rng.standard_normal((24, 5))
    gp.add(np.vstack([gp.features(s, v, u[None]) for s, u in zip(S, U)]), np.log([_dyn(s, v) for s in S]))
    return gp, _limit_state(FAM, Requirement())


def test_the_root_search_iterates_until_the_root_stops_moving():
    """The fixed-point rule: each step re-centres the population at the design point of the current s and solves
    for the root again, until a step moves it by at most rtol. From a start far from the root the first step must
    move it; the recorded moves account for the root's whole way from the guess (a move measured after the update
    is always zero, and the search stopped after its first bracket)."""
    from cranelib.studies.design.surrogate import MAX_STEPS, surrogate_root

    v, guess, rtol = 1.5, 2.0, 1e-4  # the root is near 2.36
    gp, ls = _closed_form_gp(v, (1.2, 3.0))
    E = np.random.default_rng(1).standard_normal((20_000, 5))
    root = surrogate_root(gp, ls, v, guess, E, FAM.s_range, 1e-3, valid=FAM.valid, rtol=rtol)
    m = root.moves
    assert 2 <= len(m) <= MAX_STEPS and m[-1] <= rtol and all(x > rtol for x in m[:-1]), m
    assert abs(math.log(root.s / guess)) <= sum(-math.log1p(-x) for x in m) + 1e-12, (root.s, m)
    assert root.s == pytest.approx(exact_root(v), rel=2e-3)
    again = surrogate_root(gp, ls, v, root.s, E, FAM.s_range, 1e-3, valid=FAM.valid, start=root.centre, rtol=rtol)
    assert again.moves[0] <= 10 * rtol  # the answer is (nearly) a fixed point of the step


def test_learning_stops_when_every_speed_is_classified_and_its_root_has_settled():
    """The rule of the learning loop, read in its history (runs, roots, misclassified shares per speed): it stops at
    the first step where every speed's share is <= settings.misclassified and its root moved <= settings.s_rtol
    since the step before; every earlier step misses one of the two somewhere."""
    st = DesignSettings(n_init=12, batch=2, n_population=5000, n_verify=2000, max_rounds=1)
    r = design((0.4, 3.0), model=closed_model, seed=1, settings=st)  # five steps (three times s_rtol: four)
    assert r.accuracy["converged"]
    h = r.history

    def settled(i):
        return all(mis <= st.misclassified for mis in h[i][2]) and i > 0 and all(
            abs(a / b - 1) <= st.s_rtol for a, b in zip(h[i][1], h[i - 1][1]))

    assert len(h) >= 2 and settled(len(h) - 1) and not any(settled(i) for i in range(len(h) - 1))
    assert [n for n, _, _ in h] == sorted(n for n, _, _ in h) and h[-1][0] == r.n_train
    for d in r.designs:
        for ver in d.verifications:
            _certificates_as_stated(ver)


def test_cli_design_json_is_written_and_reads_back_into_the_same_record(tmp_path, monkeypatch, capsys):
    import cranelib.studies.design as des
    from cranelib.studies.design import DesignResult

    made = []

    def spy(speeds, requirement, **kw):  # the command's design on the closed form, small settings
        kw.update(model=closed_model, settings=DesignSettings(n_init=20, n_population=5000, n_verify=4000))
        made.append(design(speeds, requirement, **kw))
        return made[-1]

    monkeypatch.setattr(des, "design", spy)
    out = tmp_path / "d.json"
    code = main(["design", "--speed", "0.4", "3.0", "--json", str(out), "--quiet"])
    assert code == (0 if made[0].certified else 1) and f"wrote {out}" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.json"]
    d = json.loads(out.read_text())
    assert d["speeds"] == [0.4, 3.0] and d["n_direct"] == made[0].n_direct and d["certified"] == made[0].certified
    back = DesignResult.from_dict(d)
    assert back == made[0] and back.surrogate is None
    assert DesignResult.from_dict(json.loads(json.dumps(back.to_dict()))) == back


def test_verification_stops_at_the_first_block_that_decides_both_certificates():
    """The rule: blocks of draws until both certificates are decided (or one fails) or n_max; one block less (the
    same draws) leaves them undecided."""
    v, pf = 1.5, 1e-3
    s = exact_root(v) / math.sqrt(CHECK_RATIO)
    good = verify_design(s, v, model=closed_model, seed=2, n_block=500)
    assert good.certified and good.n_samples % 500 == 0 and good.n_samples > 500
    before = verify_design(s, v, model=closed_model, seed=2, n_block=500, n_max=good.n_samples - 500)
    assert before.n_samples == good.n_samples - 500 and (before.prob, before.prob_check) != (good.prob, good.prob_check)
    decided = (before.feasible or before.lo > pf) and (before.lightest or before.hi_check <= pf)
    assert not decided and not before.lo > pf and not before.hi_check <= pf
