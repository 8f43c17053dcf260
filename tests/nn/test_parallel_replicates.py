"""The comparison studies' replicates in worker processes give the same records, bit for bit, as in order."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cranelib.studies import comparison as cmp

#: A tiny case: every regressor, quick settings, a few curves.
TINY = cmp.ComparisonSetup(p=3, profile="quick")
SKIP = ("fit_s", "surrogate")  # the wall time differs; the surrogate is compared by its predictions


def _same(seq, par):
    assert len(seq) == len(par)
    for a, b in zip(seq, par):
        assert sorted(a) == sorted(b)
        for k in a:
            if k in SKIP:
                continue
            va, vb = a[k], b[k]
            if isinstance(va, np.ndarray) or isinstance(va, (float, np.floating)):
                np.testing.assert_array_equal(np.asarray(va), np.asarray(vb), err_msg=f"{a['regressor']}: {k}")
            else:
                assert va == vb, k
        X = a["heldout_X"]
        np.testing.assert_array_equal(a["surrogate"].predict(X, warn=False), b["surrogate"].predict(X, warn=False))


def test_parallel_replicates_equal_sequential_ones_bit_for_bit():
    import torch

    # a process that has set torch's thread count (as a restart run on one thread does) rounds some kernels
    # differently from a fresh one: the replicates must not depend on that history
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    torch.set_num_threads(old)
    kw = dict(n_replicates=3, n_samples=40, n_heldout=10, seed=7)
    seq = cmp.replicate_study(setup=TINY, **kw)
    seen = []
    par = cmp.replicate_study(setup=dataclasses.replace(TINY, jobs=2), progress=seen.append, **kw)
    _same(seq, par)
    assert [r["replicate"] for r in seq] == [r for r in range(3) for _ in cmp.REGRESSOR_IDS]
    assert len(seen) == len(par)  # progress called for every record, in the order the replicates finished


@pytest.mark.slow
def test_parallel_learning_curves_and_designs_equal_sequential_ones():
    setup = dataclasses.replace(TINY, regressors=("rbf", "pce"))
    lc = dict(sizes=(12, 20), n_replicates=2, n_heldout=8, seed=3)
    _same(cmp.learning_curves(setup=setup, **lc), cmp.learning_curves(setup=dataclasses.replace(setup, jobs=2), **lc))
    dc = dict(designs=("random", "lhs"), n_train=15, n_heldout=8, n_replicates=2, seed=3)
    _same(cmp.design_comparison(setup=setup, **dc),
          cmp.design_comparison(setup=dataclasses.replace(setup, jobs="auto"), **dc))


@pytest.mark.parametrize("jobs", [0, -1, 1.5, "many"])
def test_bad_jobs_is_refused(jobs):
    with pytest.raises(ValueError, match="jobs"):
        cmp.ComparisonSetup(jobs=jobs)


def test_jobs_never_exceed_the_replicates():
    assert cmp.ComparisonSetup(jobs=8).n_jobs(3) == 3 and cmp.ComparisonSetup(jobs=2).n_jobs(1) == 1
    assert 1 <= cmp.ComparisonSetup(jobs="auto").n_jobs(100) <= 100


def test_an_unguarded_script_gets_a_clear_message(tmp_path):
    import subprocess
    import sys

    script = tmp_path / "unguarded.py"
    script.write_text("from cranelib.studies import comparison as cmp\n"
                      "cmp.replicate_study(setup=cmp.ComparisonSetup(p=3, profile='quick', regressors=('rbf',), jobs=2),"
                      " n_replicates=2, n_samples=40, n_heldout=10)\n")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600)
    assert r.returncode != 0
    assert "guard its code with `if __name__ == \"__main__\":`, or use jobs=1" in r.stderr.splitlines()[-1]
