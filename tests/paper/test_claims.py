"""The claims table: one source of thresholds and statements (cranelib.paper.numbers), judged on synthetic values."""

import math

import pytest

from cranelib.paper.numbers import CLAIMS, PAPER, claim_spec, judge
from cranelib.studies.reproduce import claims_table

CONTEXT = dict(t_half=7.5, n_samples=1000, n_last=1000, n_step=24, epochs=1000, n_heldout=50, n_points=75050, p=10)
JUDGED = [c for c in CLAIMS if c.op is not None]


def _values(**override):
    base = {c.id: (c.threshold if c.threshold is not None else 1.0) for c in CLAIMS}
    base.update(override)
    return base


def test_every_claim_has_a_source_and_unique_id():
    ids = [c.id for c in CLAIMS]
    assert len(ids) == len(set(ids))
    assert all(c.where.startswith("Sec. ") for c in CLAIMS)
    assert {"kl_err_p10", "kl_err_p12", "kl_err_p15", "r2_heldout", "nn_mse_test", "sim_time_1000_s"} <= set(ids)


@pytest.mark.parametrize("spec", JUDGED, ids=lambda c: c.id)
def test_verdict_flips_exactly_at_the_threshold(spec):
    th = spec.threshold
    eps = abs(th) * 1e-6 if th else 1e-12
    inside, outside = {"<": (th - eps, th), "<=": (th, th + eps), ">=": (th, th - eps), ">": (th + eps, th),
                       "==": (th, th + 1)}[spec.op]
    assert judge(spec, inside) is True
    assert judge(spec, outside) is False
    assert judge(spec, math.nan) is False
    rows = {r["id"]: r for r in claims_table(_values(**{spec.id: outside}), CONTEXT)}
    assert rows[spec.id]["holds"] is False and rows[spec.id]["value"] == outside
    rows = {r["id"]: r for r in claims_table(_values(**{spec.id: inside}), CONTEXT)}
    assert rows[spec.id]["holds"] is True


def test_the_statement_is_written_from_the_threshold_that_judges_it():
    rows = {r["id"]: r for r in claims_table(_values(), CONTEXT)}
    for spec in JUDGED:
        if spec.op != "==":
            assert f"{spec.threshold:g}" in rows[spec.id]["statement"], spec.id
        assert rows[spec.id]["criterion"] == f"ours {spec.op} {spec.threshold:g}"
    assert "0.9997" in rows["r2_heldout"]["statement"] and "50 held-out" in rows["r2_heldout"]["statement"]


def test_the_paper_numbers_behind_the_thresholds():
    assert claim_spec("r2_heldout").threshold == PAPER["r2"] == 0.9997
    assert claim_spec("r2_heldout").op == ">="
    assert {claim_spec(f"kl_err_p{p}").threshold for p in (10, 12, 15)} == {1e-3, 1e-4, 1e-5}
    assert claim_spec("kl_err_p12").threshold == 1e-4 and claim_spec("kl_err_p15").threshold == 1e-5
    assert all(claim_spec(f"nn_mse_{s}").threshold == 1e-4 for s in ("train", "val", "test"))


def test_the_paper_times_are_measurements_not_bounds():
    """The paper's times were measured on its machine: context (no verdict, never counted), not thresholds."""
    times = {c.id: c for c in CLAIMS if c.measurement}
    assert set(times) == {"sim_time_1000_s", "nn_train_time_s", "nn_predict_time_1000_s"}
    assert [times[i].paper for i in ("sim_time_1000_s", "nn_train_time_s", "nn_predict_time_1000_s")] == [800.0, 160.0, 0.3]
    rows = {r["id"]: r for r in claims_table(_values(sim_time_1000_s=1e6, nn_train_time_s=0.1), CONTEXT)}
    for cid, spec in times.items():
        assert spec.op is None and spec.threshold is None and judge(spec, 1.0) is None
        assert rows[cid]["holds"] is None and rows[cid]["criterion"] == "measured on another machine (no verdict)"
    assert "the paper: about 800 s" in rows["sim_time_1000_s"]["statement"]
    assert "less than 0.3 s" in rows["nn_predict_time_1000_s"]["statement"]
    assert len(JUDGED) == 11  # the paper's claims with a criterion: 3 Err(p), the last step of Cov(Ns), 6 MSE, R²


def test_the_covariance_row_says_it_tests_the_last_step_only():
    rows = {r["id"]: r for r in claims_table(_values(), CONTEXT)}
    s = rows["kl_cov_last_step"]["statement"]
    assert s.startswith("relative change of Cov(Ns) over its last 24 curves, to Ns = 1000, below 0.01")
    assert "not of convergence in Ns" in s and "converged" not in s


def test_context_rows_have_no_verdict():
    rows = {r["id"]: r for r in claims_table(_values(), CONTEXT)}
    for cid in ("nn_best_epoch", "r2_heldout_kl_projection", "kl_order_0.001"):
        assert rows[cid]["holds"] is None


def test_a_missing_value_is_refused():
    v = _values()
    del v["r2_heldout"]
    with pytest.raises(ValueError, match="claims without a measured value: \\['r2_heldout'\\]"):
        claims_table(v, CONTEXT)
