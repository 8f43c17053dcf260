"""The comparison studies' records kept on disk (cranelib/studies/comparison/records.py) and reused by the book
(``cached_study``) only when their inputs match."""

from __future__ import annotations

import dataclasses

import numpy as np

from cranelib import book as bu
from cranelib.studies import comparison as cmp
from cranelib.studies import comparison as rs

SETUP = cmp.ComparisonSetup(p=3, profile="quick", regressors=("lm-mlp-fast", "pce", "rbf"))
KW = dict(setup=SETUP, n_replicates=2, n_samples=40, n_heldout=10, seed=5)


def test_records_round_trip_with_their_surrogates(tmp_path):
    recs = cmp.replicate_study(**KW)
    key = rs.study_key("replicate_study", **KW)
    rs.save_records(tmp_path / "r.npz", recs, key)
    back, extra = rs.load_records(tmp_path / "r.npz", key)
    assert extra is None and len(back) == len(recs)
    for a, b in zip(recs, back):
        assert sorted(a) == sorted(b)
        for k in ("regressor", "replicate", "n_train", "design", "r2", "r2_fluctuation", "max_error", "fit_s"):
            assert a[k] == b[k], k
        for k in ("curve_max_error", "distance", "heldout_X", "mode_error_share"):
            np.testing.assert_array_equal(np.asarray(a[k]), b[k])
        assert np.isnan(a["tail_max_error"]) == np.isnan(b["tail_max_error"])
        X = a["heldout_X"]
        np.testing.assert_array_equal(a["surrogate"].predict(X, warn=False), b["surrogate"].predict(X, warn=False))
    other = rs.study_key("replicate_study", **{**KW, "seed": 6})
    assert rs.load_records(tmp_path / "r.npz", other) is None
    assert rs.load_records(tmp_path / "absent.npz", key) is None


def test_the_study_key_ignores_jobs_only():
    k = rs.study_key("replicate_study", **KW)
    assert k == rs.study_key("replicate_study", **{**KW, "setup": dataclasses.replace(SETUP, jobs=4)})
    for change in ({"n_replicates": 3}, {"setup": dataclasses.replace(SETUP, p=4)}, {"n_heldout": 11}):
        assert k != rs.study_key("replicate_study", **{**KW, **change})
    assert k != rs.study_key("learning_curves", **KW)


def test_cached_study_runs_once_then_reads_the_records(tmp_path):
    calls = []

    def replicate_study(**kw):
        calls.append(kw)
        return cmp.replicate_study(**kw)

    kw = {**KW, "setup": dataclasses.replace(SETUP, regressors=("rbf",)), "n_replicates": 1}
    first = bu.cached_study(replicate_study, str(tmp_path), **kw)
    again = bu.cached_study(replicate_study, str(tmp_path), **kw)
    assert len(calls) == 1 and [r["r2"] for r in first] == [r["r2"] for r in again]
    assert len(list(tmp_path.glob("study-replicate_study-*.npz"))) == 1
    bu.cached_study(replicate_study, str(tmp_path), **{**kw, "seed": 9})
    assert len(calls) == 2
    bu.cached_study(replicate_study, "", **kw)  # no folder: it simply runs
    assert len(calls) == 3


def test_cached_velocity_study_keeps_its_order(tmp_path):
    kw = dict(setup=dataclasses.replace(SETUP, regressors=("rbf",)), n_samples=40, n_heldout=10, seed=5)
    recs, p = bu.cached_study(cmp.velocity_study, str(tmp_path), **kw)
    recs2, p2 = bu.cached_study(cmp.velocity_study, str(tmp_path), **kw)
    assert p == p2 and [r["r2"] for r in recs] == [r["r2"] for r in recs2]
