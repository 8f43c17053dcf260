"""A ``gp`` surrogate saved before the shared-kernel GP (issue 21; tests/data/make_surrogate_gp_v2.py, commit
f3109d8) still loads and predicts bit-identically, and keeps its predictions when saved again."""

import os

import numpy as np
import pytest

from cranelib.surrogate import Surrogate

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
OLD = os.path.join(DATA, "surrogate_v2_gp.npz")


@pytest.fixture(scope="module")
def expected():
    with np.load(os.path.join(DATA, "surrogate_v2_gp_expected.npz"), allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def test_old_gp_file_loads_and_predicts_bit_identically(expected):
    with np.load(OLD, allow_pickle=False) as f:
        assert "reg_start_code" not in f.files  # written before the start key existed
    s = Surrogate.load(OLD)
    assert s.regressor.name == "gp" and s.p == 2 and s.n_in == 5
    np.testing.assert_array_equal(s.predict(expected["X"], warn=False), expected["predict"])
    np.testing.assert_array_equal(s.predict_eta(expected["X"], warn=False), expected["predict_eta"])


def test_old_gp_file_resaved_keeps_its_predictions(expected, tmp_path):
    s = Surrogate.load(OLD)
    s.save(tmp_path / "again.npz")
    s2 = Surrogate.load(tmp_path / "again.npz")
    np.testing.assert_array_equal(s2.predict(expected["X"], warn=False), expected["predict"])
    assert s2.regressor.start == s.regressor.start == "default"
