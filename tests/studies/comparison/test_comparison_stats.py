"""Paired comparisons of study records (cranelib.studies.comparison.stats)."""

import numpy as np
import pytest
from scipy import stats

from cranelib.studies import comparison as cs


def _records(a, b, key="r2_fluctuation"):
    return ([{"regressor": "a", "replicate": r, key: v} for r, v in enumerate(a)]
            + [{"regressor": "b", "replicate": r, key: v} for r, v in enumerate(b)])


def test_paired_difference_is_the_t_interval_of_the_per_replicate_differences():
    a = np.array([0.90, 0.95, 0.80, 0.99, 0.85])
    b = a - np.array([0.01, 0.02, 0.015, 0.012, 0.018])   # b always behind, by a little
    iv = cs.paired_difference(_records(a, b), "r2_fluctuation", {"regressor": "a"}, {"regressor": "b"})
    d = a - b
    half = stats.t.ppf(0.975, 4) * d.std(ddof=1) / np.sqrt(5)
    assert iv.mean == pytest.approx(d.mean()) and (iv.lo, iv.hi) == pytest.approx((d.mean() - half, d.mean() + half))
    assert iv.n == 5 and not iv.covers(0.0)
    # unpaired, the scatter of a (0.8 to 0.99) would swamp the 0.015 difference: pairing is what separates them
    assert stats.ttest_ind(a, b).pvalue > 0.5


def test_paired_difference_covers_zero_when_the_sign_flips():
    a = np.array([0.9, 0.8, 0.95])
    iv = cs.paired_difference(_records(a, a + np.array([0.01, -0.01, 0.005])), "r2_fluctuation",
                              {"regressor": "a"}, {"regressor": "b"})
    assert iv.covers(0.0)


def test_one_replicate_has_no_interval_and_pairs_match_on_the_replicate():
    iv = cs.paired_difference(_records([0.9], [0.8]), "r2_fluctuation", {"regressor": "a"}, {"regressor": "b"})
    assert iv.mean == pytest.approx(0.1) and not iv.has_interval and not iv.covers(0.1)
    recs = _records([0.9, 0.8], [0.7, 0.6])
    recs[2]["replicate"], recs[3]["replicate"] = 1, 0   # b's records out of order: paired by replicate
    va, vb = cs.paired_values(recs, "r2_fluctuation", {"regressor": "a"}, {"regressor": "b"})
    np.testing.assert_allclose(va - vb, [0.3, 0.1])


def test_paired_ratio_and_errors():
    key = "tail_max_error"
    recs = _records([2.0, 4.0, float("nan")], [1.0, 1.0, 1.0], key)
    iv = cs.paired_ratio(recs, key, {"regressor": "a"}, {"regressor": "b"})
    assert iv.n == 2 and iv.mean == pytest.approx(np.sqrt(8.0)) and iv.lo < iv.mean < iv.hi
    with pytest.raises(ValueError, match="positive"):
        cs.paired_ratio(_records([0.0], [1.0], key), key, {"regressor": "a"}, {"regressor": "b"})
    with pytest.raises(ValueError, match="no replicate"):
        cs.paired_difference(_records([float("nan")], [1.0]), "r2_fluctuation", {"regressor": "a"}, {"regressor": "b"})
    with pytest.raises(ValueError, match="appears twice"):
        cs.paired_values(_records([1, 2], [1, 2]) + [{"regressor": "a", "replicate": 0, "r2_fluctuation": 1}],
                         "r2_fluctuation", {"regressor": "a"}, {"regressor": "b"})
    with pytest.raises(ValueError, match="level"):
        cs.paired_interval([1.0, 2.0], level=1.0)


def test_replicates_needed_is_the_smallest_count_whose_interval_would_exclude_zero():
    from scipy import stats

    from cranelib.studies.comparison import paired_interval

    rng = np.random.default_rng(4)
    d = 0.3 + rng.standard_normal(12)          # mean about 0.3, sd about 1: some tens of replicates
    iv = paired_interval(d)
    n = int(iv.replicates_needed())
    half = lambda k: stats.t.ppf(0.975, k - 1) * iv.sd / np.sqrt(k)   # noqa: E731
    assert half(n) < abs(iv.mean) <= half(n - 1) and n > iv.n       # undecided here, decided at n
    assert iv.covers(0.0)
    big = paired_interval(5.0 + 0.1 * rng.standard_normal(6))       # decided at once
    assert big.replicates_needed() == 2.0 and not big.covers(0.0)
    assert np.isnan(paired_interval([0.4]).replicates_needed())     # one replicate: no interval, no estimate
    assert paired_interval([1.0, -1.0]).replicates_needed() == float("inf")


def test_replicates_needed_of_a_ratio_is_judged_on_its_logarithms():
    from cranelib.studies.comparison import paired_interval, paired_ratio

    recs = [{"regressor": r, "replicate": k, "e": v} for k, (a, b) in enumerate([(2.0, 1.0), (2.2, 1.0), (1.9, 1.0)])
            for r, v in (("a", a), ("b", b))]
    iv = paired_ratio(recs, "e", {"regressor": "a"}, {"regressor": "b"})
    logs = paired_interval(np.log([2.0, 2.2, 1.9]))
    assert iv.ratio and iv.sd == pytest.approx(logs.sd) and iv.replicates_needed() == logs.replicates_needed()
