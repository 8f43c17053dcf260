"""Tests of cranelib.inputs (designs) and cranelib.studies.comparison: seeded designs, reproducible studies (the
chapter's wording: tests/book/test_wording.py)."""

import numpy as np
import pytest
from scipy.stats import norm

import cranelib as cl
from cranelib.studies import comparison as cmp
from cranelib.studies.comparison import study as cmp_study
from cranelib.studies.comparison.study import _streams
from cranelib.inputs import DESIGNS, design_inputs

MU = cl.CraneParams().inputs()


# ------------------------------------------------------------------------------ designs
def test_random_design_is_sample_inputs():
    np.testing.assert_array_equal(design_inputs(30, 5, "random"), cl.sample_inputs(30, seed=5))


@pytest.mark.parametrize("design", ["lhs", "sobol", "wide"])
def test_space_filling_designs_are_seeded(design):
    a, b, c = design_inputs(64, 1, design), design_inputs(64, 1, design), design_inputs(64, 2, design)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c) and a.shape == (64, 5) and np.all(a > 0)


def test_lhs_is_stratified_in_probability_and_wide_fills_its_box():
    n = 40
    u = norm.cdf((design_inputs(n, 3, "lhs") / MU - 1) / 0.1)
    for j in range(5):  # one point in each of the n strata of every column
        assert np.array_equal(np.sort(np.floor(u[:, j] * n).astype(int)), np.arange(n))
    g = (design_inputs(n, 3, "wide", width=4.0) / MU - 1) / 0.1
    assert np.all(np.abs(g) <= 4.0) and np.all(np.abs(g).max(axis=0) > 3.5)
    for j in range(5):
        assert np.array_equal(np.sort(np.floor((g[:, j] + 4) / 8 * n).astype(int)), np.arange(n))


def test_design_validation():
    with pytest.raises(ValueError, match="design = 'grid' is invalid; allowed: 'random', 'lhs'"):
        design_inputs(10, 0, "grid")
    with pytest.raises(ValueError, match="width"):
        design_inputs(10, 0, "wide", width=12.0)
    with pytest.raises(ValueError, match="n_samples"):
        design_inputs(True, 0, "lhs")
    assert DESIGNS == ("random", "lhs", "sobol", "wide")


# ------------------------------------------------------------------------------ studies
FAST = ("rbf", "pce")


def test_replicate_study_is_seeded_and_replicates_differ():
    kw = dict(setup=cmp.ComparisonSetup(regressors=FAST, p=2, profile="quick"), n_replicates=2, n_samples=40,
              n_heldout=10)
    a, b = cmp.replicate_study(seed=3, **kw), cmp.replicate_study(seed=3, **kw)
    assert [r["r2_fluctuation"] for r in a] == [r["r2_fluctuation"] for r in b]
    assert [(r["regressor"], r["replicate"]) for r in a] == [(n, k) for k in range(2) for n in FAST]
    assert a[0]["r2"] != a[2]["r2"]  # another Monte Carlo sample and hold-out
    c = cmp.replicate_study(seed=4, **kw)
    assert a[0]["r2"] != c[0]["r2"]
    s = cmp.summarize(a)
    assert set(s) == set(FAST) and s["rbf"]["n"] == 2 and s["rbf"]["worst"] <= s["rbf"]["median"] <= s["rbf"]["best"]


def test_learning_curves_and_design_comparison_share_their_held_out_sets():
    setup = cmp.ComparisonSetup(regressors=("rbf",), p=2, profile="quick")
    lc = cmp.learning_curves(setup=setup, sizes=(20, 40), n_replicates=1, n_heldout=10, seed=1)
    assert [r["n_train"] for r in lc] == [20, 40]
    np.testing.assert_array_equal(lc[0]["distance"], lc[1]["distance"])
    levels, med, lo, hi = cmp.bands(lc)
    assert levels == [20, 40] and med["rbf"].shape == (2,) and np.all(lo["rbf"] <= hi["rbf"])
    dc = cmp.design_comparison(setup=setup, designs=("random", "wide"), n_train=30, n_heldout=12,
                               n_replicates=1, seed=1)
    assert [r["design"] for r in dc] == ["random", "wide"]
    np.testing.assert_array_equal(dc[0]["distance"], dc[1]["distance"])


def test_failing_configurations_name_the_extreme_input():
    X = np.tile(MU, (6, 1))
    X[4, 2] *= 1.35  # m_c at +3.5 sigma
    err = np.array([1.0, 1.1, 0.9, 1.0, 20.0, 1.2]) * 1e-5
    bad = cmp.failing_configurations(X, err, factor=5.0)
    assert [b["row"] for b in bad] == [4] and bad[0]["extreme_input"] == "m_c"
    assert bad[0]["distance"] == pytest.approx(3.5) and bad[0]["z"]["m_c"] == pytest.approx(3.5)
    assert cl.InputDistribution().distance(X)[4] == pytest.approx(3.5)
    assert bad[0]["outside"] == []
    lo, hi = MU * 0.9, MU * 1.1
    assert cmp.failing_configurations(X, err, domain=(lo, hi))[0]["outside"] == ["m_c"]


def test_percentile_of():
    assert cmp.percentile_of(0.5, [0.1, 0.2, 0.9, 1.0]) == 0.5


def test_study_size_validation():
    with pytest.raises(ValueError, match="n_heldout = 30 is invalid; allowed range: 2 <= n_heldout <= n_samples - 20 = 20"):
        cmp.replicate_study(n_samples=40, n_heldout=30)
    with pytest.raises(ValueError, match="p = 30 is invalid; allowed range: p < n_samples - n_heldout = 30"):
        cmp.replicate_study(setup=cmp.ComparisonSetup(p=30), n_samples=40, n_heldout=10)
    with pytest.raises(ValueError, match="n_train = 5 is invalid; allowed range: n_train > p = 10"):
        cmp.design_comparison(n_train=5)


def test_regressor_options_validation():
    paper = cmp.regressor_options("lm-mlp", "paper")
    assert paper == {"regressor": "lm-mlp", "regressor_options": {"restarts": 3, "epochs": 1000}}
    with pytest.raises(ValueError, match="profile = 'fast' is invalid"):
        cmp.regressor_options("gp", "fast")
    with pytest.raises(ValueError, match="regressor = 'svm' is invalid"):
        cmp.regressor_options("svm")


def test_size_to_reach_on_both_sides():
    assert cmp.size_to_reach([50, 100, 200], [1e-2, 1e-3, 1e-4], 1e-3) == 100
    assert cmp.size_to_reach([50, 100, 200], [1e-2, 1e-3, 1e-4], 1e-5) is None


def test_sample_inputs_design_keyword():
    X = cl.sample_inputs(25, seed=11, design="random")
    ref = MU * (1.0 + np.random.default_rng(11).normal(0.0, 0.1, size=(25, 5)))
    np.testing.assert_array_equal(X, ref)                      # "random" is today's draw, bit for bit
    np.testing.assert_array_equal(X, cl.sample_inputs(25, seed=11))
    np.testing.assert_array_equal(cl.sample_inputs(25, seed=11, design="sobol"), design_inputs(25, 11, "sobol"))
    with pytest.raises(ValueError, match="design = True is invalid"):
        cl.sample_inputs(5, seed=1, design=True)


@pytest.mark.slow
def test_velocity_study_chooses_p_by_the_error_tolerance():
    from cranelib.kl.expansion import KLExpansion

    setup = cmp.ComparisonSetup(regressors=("rbf",), p=2, profile="quick")
    rec, p = cmp.velocity_study(setup=setup, n_samples=40, n_heldout=10, seed=5, tol=1e-2)
    rep = cmp.replicate_study(setup=setup, n_replicates=1, n_samples=40, n_heldout=10, seed=5)
    np.testing.assert_array_equal(rec[0]["heldout_X"], rep[0]["heldout_X"])   # replicate 0's sample and hold-out
    assert rec[0]["output"] == "velocity" and rec[0]["p"] == p and rec[0]["surrogate"].p == p
    s_sample, s_hold, _ = _streams(5, 0)
    X = cl.sample_inputs(40, seed=s_sample)
    R = cl.simulate_batch(X)
    train = np.setdiff1d(np.arange(40), np.random.default_rng(s_hold).permutation(40)[:10])
    kl = KLExpansion.fit(R.velocity[train], R.t)
    assert kl.err(p) < 1e-2 <= kl.err(p - 1)



# ------------------------------------------------------------------------------ issue 23: names first, disjoint rows
@pytest.mark.parametrize("study, setup, kw, match", [
    (cmp.replicate_study, dict(regressors=("rbf", "rfb")), {}, "regressor = 'rfb' is invalid"),
    (cmp.velocity_study, dict(regressors=("gp", "svm")), {}, "regressor = 'svm' is invalid"),
    (cmp.learning_curves, dict(regressors=("pce",), profile="fast"), {}, "profile = 'fast' is invalid"),
    (cmp.design_comparison, dict(regressors=("rbf",)), dict(designs=("random", "grid")), "design = 'grid' is invalid"),
    (cmp.design_comparison, dict(regressors="rbf"), {}, "regressors = 'rbf' is invalid"),
])
def test_studies_check_every_name_before_simulating(monkeypatch, study, setup, kw, match):
    def no_simulation(*a, **k):
        raise AssertionError("simulated before the names were checked")

    monkeypatch.setattr(cmp_study, "_simulate", no_simulation)
    with pytest.raises(ValueError, match=match):
        study(setup=cmp.ComparisonSetup(**setup), **kw)


def test_replicate_study_trains_on_disjoint_rows_of_its_own_sample(monkeypatch):
    from cranelib.surrogate.surrogate import Surrogate

    seen = []
    real_fit = Surrogate.fit.__func__

    def spy(cls, X, curves, t, *a, **k):
        seen.append(np.array(X, copy=True))
        return real_fit(cls, X, curves, t, *a, **k)

    monkeypatch.setattr(Surrogate, "fit", classmethod(spy))
    n, held = 37, 9  # neither divides the other
    recs = cmp.replicate_study(setup=cmp.ComparisonSetup(regressors=("rbf",), p=2, profile="quick"), n_replicates=2,
                               n_samples=n, n_heldout=held, seed=5)
    assert len(seen) == len(recs) == 2
    for r, (rec, Xtr) in enumerate(zip(recs, seen)):
        Xh = rec["heldout_X"]
        assert Xtr.shape == (n - held, 5) and Xh.shape == (held, 5) and rec["n_train"] == n - held
        rows = {tuple(x) for x in Xtr}
        assert len(rows) == n - held and rows.isdisjoint({tuple(x) for x in Xh})  # no held-out row trains
        s_sample = _streams(5, r)[0]
        whole = {tuple(x) for x in cl.InputDistribution().sample(n, s_sample)}
        assert rows | {tuple(x) for x in Xh} == whole  # together: exactly the replicate's Monte Carlo sample


# ------------------------------------------------------------------------------ the learning curve reuses the replicate study
def _same_records(a, b):
    """Bit for bit the same records (the wall time aside; the surrogates by their predictions)."""
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert sorted(ra) == sorted(rb)
        for k in ra:
            if k in ("fit_s", "surrogate"):
                continue
            np.testing.assert_array_equal(np.asarray(ra[k]), np.asarray(rb[k]), err_msg=k)
        X = ra["heldout_X"]
        np.testing.assert_array_equal(ra["surrogate"].predict(X, warn=False), rb["surrogate"].predict(X, warn=False))


def test_learning_curve_takes_the_replicate_study_records_at_its_size_and_keeps_the_others():
    setup = cmp.ComparisonSetup(regressors=FAST, p=2, profile="quick")
    rep = cmp.replicate_study(setup=setup, n_replicates=3, n_samples=40, n_heldout=10, seed=5)
    sizes = (12, 20, 30)
    kw = dict(setup=setup, sizes=sizes, n_replicates=2, n_heldout=10, seed=6)
    full = cmp.learning_curves(**kw)
    skip = cmp.reusable_sizes(sizes, rep)
    assert skip == [30]
    own = cmp.learning_curves(skip=skip, **kw)
    # the other sizes: the same pool, hold-out and seeds, so the same records bit for bit
    _same_records(own, [r for r in full if r["n_train"] != 30])
    lc = cmp.with_reused(own, rep, sizes)
    at = [r for r in lc if r["n_train"] == 30]
    assert len(at) == len(rep) and all(x is y for x, y in zip(at, rep))   # the same records, not refitted
    levels, med, _, _ = cmp.bands(lc, regressors=FAST)
    assert levels == [12, 20, 30]
    for n in FAST:   # one number at 30 simulations in both studies
        v = np.array([r["r2_fluctuation"] for r in rep if r["regressor"] == n])
        assert med[n][-1] == np.median(1.0 - v)
        assert 1.0 - med[n][-1] == pytest.approx(cmp.summarize(rep)[n]["median"], rel=0, abs=1e-15)
        assert med[n][-1] != cmp.bands(full, regressors=FAST)[1][n][-1]   # the learning curve's own were other fits
    # a skipped size inside the range leaves the sizes after it as they were
    _same_records(cmp.learning_curves(skip=[20], **kw), [r for r in full if r["n_train"] != 20])


def test_reuse_is_refused_where_it_would_mix_studies():
    setup = cmp.ComparisonSetup(regressors=FAST, p=2, profile="quick")
    rep = cmp.replicate_study(setup=setup, n_replicates=1, n_samples=40, n_heldout=10, seed=5)
    with pytest.raises(ValueError, match=r"skip = \[25\] is invalid; allowed: sizes among sizes = \[12, 30\]"):
        cmp.learning_curves(setup=setup, sizes=(12, 30), skip=[25])
    assert cmp.reusable_sizes((12, 20), rep) == []
    own = cmp.learning_curves(setup=setup, sizes=(12, 30), n_replicates=1, n_heldout=10, seed=6)
    with pytest.raises(ValueError, match="records hold n_train = \\[30\\]"):
        cmp.with_reused(own, rep, (12, 30))
    own = [r for r in own if r["n_train"] == 12]
    assert [r["n_train"] for r in cmp.with_reused(own, rep, (12, 30))] == [12, 12, 30, 30]
    with pytest.raises(ValueError, match="lack regressor"):
        cmp.with_reused(own, [r for r in rep if r["regressor"] == "rbf"], (12, 30))
    short = [dict(r, heldout_X=r["heldout_X"][:5]) for r in rep]
    with pytest.raises(ValueError, match="hold out \\[5\\] configurations"):
        cmp.with_reused(own, short, (12, 30))
    assert cmp.with_reused(own, rep, (12,)) == own   # the replicate study's size not among the sizes
