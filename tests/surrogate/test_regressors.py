"""Tests of cranelib.surrogate.regressors and of Surrogate.fit(regressor=...): accuracy on a known smooth function,
bit-exact save/load through the safe npz format, rejection of bad files, and the extrapolation warning."""

import warnings

import numpy as np
from _npz import rewrite_npz
import pytest

from cranelib.surrogate.regressors import REGRESSORS, GPRegressor, LMMLPRegressor, PCERegressor, make_regressor
from cranelib.surrogate import ExtrapolationWarning, Surrogate
from cranelib.surrogate.fileformat import FORMAT_VERSION

MEANS = np.array([4.5e4, 163.2, 97.9, 97.9, 2.0])
STD = 0.1 * MEANS
FAST = {"gp": dict(n_restarts_optimizer=0, max_iter=100), "pce": dict(dist_mean=MEANS, dist_std=STD),
        "rbf": {}, "mlp-lbfgs": dict(hidden=(10, 10), max_iter=300),
        "lm-mlp-fast": dict(hidden=(10, 10), epochs=60)}
#: Stated accuracy: relative RMSE (RMSE / std of the target) on 300 new inputs within 2 sigma, after
#: training on 150 normal draws (measured values about half of these bounds).
REL_RMSE = {"gp": 0.01, "pce": 0.04, "rbf": 0.12, "mlp-lbfgs": 0.16, "lm-mlp-fast": 0.015}


def fn(X):
    """A smooth function of the 5 inputs with two outputs (interaction, square, sine)."""
    z = (X - MEANS) / STD
    return np.column_stack([z[:, 0] + 0.3 * z[:, 1] * z[:, 2] + 0.3 * np.sin(z[:, 4]),
                            0.5 * z[:, 3] - 0.2 * z[:, 0] ** 2 + 0.1 * z[:, 4]])


def inputs(n, seed, clip=None):
    g = np.random.default_rng(seed).standard_normal((n, 5))
    return MEANS + STD * (g if clip is None else np.clip(g, -clip, clip))


@pytest.fixture(scope="module")
def fitted():
    X = inputs(150, 0)
    return {name: REGRESSORS[name](**kw).fit(X, fn(X), seed=0) for name, kw in FAST.items()}


@pytest.mark.parametrize("name", sorted(FAST))
def test_regressor_recovers_a_smooth_function(fitted, name):
    Xt = inputs(300, 1, clip=2.0)
    Y = fn(Xt)
    pred = fitted[name].predict(Xt)
    assert pred.shape == Y.shape
    rel = np.sqrt(np.mean((pred - Y) ** 2, axis=0)) / Y.std(axis=0)
    assert np.all(rel < REL_RMSE[name]), rel


def test_pce_sobol_indices_of_an_additive_function():
    """y = 2 z0 + z1²: Var = 4 + 2, so S0 = 4/6, S1 = 2/6, the others 0, and total = first."""
    X = inputs(200, 3)
    z = (X - MEANS) / STD
    y = (2 * z[:, 0] + z[:, 1] ** 2)[:, None]
    r = PCERegressor(MEANS, STD, max_degree=3).fit(X, y)
    first, total = r.sobol_indices()
    np.testing.assert_allclose(first[0], [4 / 6, 2 / 6, 0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(total[0], first[0], atol=1e-9)


def test_gp_is_seeded_and_reports_length_scales(fitted):
    X = inputs(60, 5)
    a = GPRegressor(n_restarts_optimizer=1, max_iter=30).fit(X, fn(X), seed=4)
    b = GPRegressor(n_restarts_optimizer=1, max_iter=30).fit(X, fn(X), seed=4)
    np.testing.assert_array_equal(a.thetas, b.thetas)
    assert a.length_scales.shape == (2, 5) and a.at_bound.dtype == bool


def test_make_regressor_validation():
    with pytest.raises(ValueError, match="regressor = 'svm' is invalid; allowed: 'lm-mlp-fast', 'lm-mlp'"):
        make_regressor("svm")
    with pytest.raises(ValueError, match="nu = 3.0 is invalid"):
        GPRegressor(nu=3.0)
    with pytest.raises(ValueError, match="max_degree"):
        PCERegressor(max_degree=0)
    with pytest.raises(ValueError, match="kernel = 'foo' is invalid"):
        make_regressor("rbf", {"kernel": "foo"})
    with pytest.raises(ValueError, match="regressor_options key 'degre' is invalid for regressor 'pce'; allowed: "
                                         "dist_mean, dist_std, max_degree"):
        make_regressor("pce", {"degre": 3})


# ------------------------------------------------------------------------ through Surrogate
T = np.linspace(0.0, 1.0, 41)


def curves_of(X):
    Y = fn(X)
    return 1.0 + np.outer(Y[:, 0], np.sin(np.pi * T)) + np.outer(Y[:, 1], np.sin(2 * np.pi * T))


@pytest.fixture(scope="module")
def surrogates():
    X = inputs(120, 7)
    return {name: Surrogate.fit(X, curves_of(X), T, p=2, regressor=name, regressor_options=kw, seed=3,
                                input_names=["EI", "m_b", "m_c", "m_p", "l"])
            for name, kw in FAST.items()}


@pytest.mark.parametrize("name", sorted(FAST))
def test_surrogate_save_load_is_bit_exact(surrogates, name, tmp_path):
    s = surrogates[name]
    assert s.regressor.name == name and not hasattr(s, "net") and name in repr(s)
    path = tmp_path / "s.npz"
    s.save(path)
    s2 = Surrogate.load(path)
    Xt = inputs(50, 8, clip=2.0)
    np.testing.assert_array_equal(s2.predict(Xt, warn=False), s.predict(Xt, warn=False))
    assert s2.input_names == s.input_names and s2.regressor.name == name
    np.testing.assert_array_equal(s2.domain[0], s.domain[0])
    ev = s.evaluate(Xt, curves_of(Xt))
    assert ev["r2"] > 0.95 and set(ev) >= {"r2", "r2_fluctuation", "max_abs_error", "mode_error_share"}
    with np.load(path, allow_pickle=False) as f:
        assert str(f["regressor"]) == name and "hidden" not in f.files


_rewrite = rewrite_npz


@pytest.mark.parametrize("name", sorted(FAST))
def test_load_rejects_bad_regressor_arrays(surrogates, name, tmp_path):
    good = tmp_path / "good.npz"
    surrogates[name].save(good)
    with np.load(good, allow_pickle=False) as f:
        reg_keys = sorted(k for k in f.files if k.startswith("reg_"))
        floats = [k for k in reg_keys if f[k].dtype == np.float64 and f[k].ndim >= 1]
    cases = {"id": (dict(regressor=np.array("svm")), (), "regressor 'svm'"),
             "missing": ({}, (reg_keys[0],), f"missing key '{reg_keys[0]}'"),
             "nan": ({floats[0]: np.full_like(np.load(good)[floats[0]], np.nan)}, (), "NaN or inf"),
             "domain": ({}, ("domain_min",), "missing key 'domain_min'"),
             "version": (dict(format_version=np.array(FORMAT_VERSION + 1)), (), f"format_version {FORMAT_VERSION + 1}")}
    for case, (changes, drop, msg) in cases.items():
        bad = _rewrite(good, tmp_path / f"{case}.npz", drop=drop, **changes)
        with pytest.raises(ValueError, match="not a cranelib surrogate file: .*" + msg):
            Surrogate.load(bad)
    raw = good.read_bytes()
    (tmp_path / "trunc.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ValueError, match="not a cranelib surrogate file"):
        Surrogate.load(tmp_path / "trunc.npz")


def test_fit_rejects_options_of_another_regressor():
    X = inputs(40, 2)
    with pytest.raises(ValueError, match="regressor_options key 'epochs' is invalid for regressor 'rbf'; allowed: "):
        Surrogate.fit(X, curves_of(X), T, p=2, regressor="rbf", regressor_options={"epochs": 3})
    with pytest.raises(ValueError, match="trainer option 'kernel' is invalid for trainer 'lm'; allowed: theta0, "):
        Surrogate.fit(X, curves_of(X), T, p=2, regressor="lm-mlp", regressor_options={"kernel": "cubic"})
    with pytest.raises(ValueError, match="trainer option 'seed' is set by the regressor's fit"):
        Surrogate.fit(X, curves_of(X), T, p=2, regressor="lm-mlp", regressor_options={"seed": 3})
    with pytest.raises(ValueError, match="regressor = 'svm' is invalid"):
        Surrogate.fit(X, curves_of(X), T, p=2, regressor="svm")
    with pytest.raises(ValueError, match="regressor_options key 'restarts' is invalid for regressor 'gp'"):
        Surrogate.fit(X, curves_of(X), T, p=2, regressor="gp", regressor_options={"restarts": 3})
    with pytest.raises(ValueError, match="regressor options cannot be given with a regressor object"):
        Surrogate.fit(X, curves_of(X), T, p=2, regressor=LMMLPRegressor(), regressor_options={"epochs": 3})


def test_make_regressor_accepts_every_registered_id():
    for name, cls in REGRESSORS.items():
        reg = make_regressor(name)
        assert type(reg) is cls and reg.name == name and not reg.fitted_


def test_split_with_another_regressor_trains_on_its_training_rows():
    X = inputs(60, 4)
    s = Surrogate.fit(X, curves_of(X), T, p=2, regressor="rbf", split=(0.7, 0.15, 0.15), seed=1)
    rows = s.split_indices["train"]
    assert len(rows) == 42 and s.regressor.Z_train.shape == (42, 5)
    np.testing.assert_array_equal(s.domain[1], X[rows].max(axis=0))


# ------------------------------------------------------------------------ extrapolation
@pytest.mark.parametrize("name", ["lm-mlp", "rbf"])
def test_extrapolation_warning_fires_exactly_outside_the_domain(surrogates, name):
    if name == "lm-mlp":
        X = inputs(60, 9)
        s = Surrogate.fit(X, curves_of(X), T, p=2, regressor=LMMLPRegressor(hidden=(4,), epochs=3), seed=1,
                          input_names=["EI", "m_b", "m_c", "m_p", "l"])
    else:
        s = surrogates[name]
    lo, hi = s.domain
    inside = np.vstack([lo, hi, 0.5 * (lo + hi)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s.predict(inside)
        s.predict_eta(inside)
    assert not s.outside_domain(inside).any()
    below = lo.copy()
    below[4] = np.nextafter(lo[4], -np.inf)
    above = 0.5 * (lo + hi)
    above[1] = np.nextafter(hi[1], np.inf)
    with pytest.warns(ExtrapolationWarning, match=r"2 of 3 input rows .* columns m_b \(1 rows\), l \(1 rows\)"):
        s.predict(np.vstack([below, above, inside[2]]))
    flags = s.outside_domain(np.vstack([below, above]))
    assert flags.tolist() == [[False] * 4 + [True], [False, True, False, False, False]]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s.predict(below, warn=False)


def test_gp_hyper_parameters_on_a_subset_condition_on_every_row():
    X = inputs(80, 6)
    g = GPRegressor(n_restarts_optimizer=0, max_iter=40, hyper_rows=30).fit(X, fn(X), seed=2)
    assert g.alpha.shape == (80, 2) and g.Z_train.shape == (80, 5)
    # conditioned on all 80 rows: (K + noise I) alpha = standardized targets of every row
    from cranelib.surrogate.regressors.gp import _kernel
    Y = (fn(X) - g.y_mean) / g.y_std
    for j in range(2):
        K = _kernel(5, g.nu, g.length_scale_bounds, g.noise_bounds).clone_with_theta(g.thetas[j])(g.Z_train)
        np.testing.assert_allclose(K @ g.alpha[:, j], Y[:, j], atol=1e-8)
    with pytest.raises(ValueError, match="hyper_rows"):
        GPRegressor(hyper_rows=3)


def test_surrogate_sobol_indices_of_the_curves(surrogates):
    first, total = surrogates["pce"].sobol_indices()
    assert first.shape == total.shape == (T.size, 5)
    ok = np.isfinite(first[:, 0])
    assert ok.sum() > 30 and np.all(first[ok] <= total[ok] + 1e-12) and np.all(first[ok] >= -1e-12)
    assert np.all(total[ok].max(axis=1) <= 1 + 1e-9)
    with pytest.raises(ValueError, match="regressor = 'rbf' has no Sobol indices; allowed: 'pce'"):
        surrogates["rbf"].sobol_indices()


def test_regressor_given_as_an_object_and_a_custom_one(tmp_path):
    from cranelib.surrogate.regressors import RBFRegressor, Regressor

    X = inputs(60, 12)
    s = Surrogate.fit(X, curves_of(X), T, p=2, regressor=RBFRegressor(kernel="cubic"))
    assert s.regressor.kernel == "cubic"
    s.save(tmp_path / "cubic.npz")
    assert Surrogate.load(tmp_path / "cubic.npz").regressor.kernel == "cubic"

    class Mean(Regressor):   # a user's regressor: usable, not savable
        name = "mean"

        def fit(self, X, eta, *, seed=None):
            self.m = eta.mean(axis=0)
            return self

        def predict(self, X):
            return np.tile(self.m, (len(X), 1))

        def to_arrays(self):
            return {"m": self.m}

    u = Surrogate.fit(X, curves_of(X), T, p=2, regressor=Mean())
    np.testing.assert_allclose(u.predict(X[:3], warn=False), np.tile(u.kl.mean, (3, 1)), atol=1e-12)
    with pytest.raises(ValueError, match="regressor 'mean' \\(Mean\\) cannot be saved; allowed: the regressors"):
        u.save(tmp_path / "mean.npz")
    assert not (tmp_path / "mean.npz").exists()


# ------------------------------------------------------------------------ issue 23: one check before every fit
def _bad_training_sets():
    X = inputs(40, 21)
    Y = fn(X)
    dup = X.copy()
    dup[31] = dup[4]
    const = X.copy()
    const[:, 2] = 97.9 * (1 + 1e-16 * np.arange(40) % 3)  # rounding-level spread only
    const[:, 2] = (const[:, 2] * 1.1) / 1.1
    return {"few": (X[:5], Y[:5], r"^X has 5 training rows for 5 inputs; allowed: at least n_in \+ 1 = 6 rows$"),
            "dup": (dup, Y, r"^X rows 4 and 31 are identical \(1 duplicated row\(s\) in all\); allowed: distinct"),
            "const": (const, Y, r"^column 2 of X \(training data\) is constant \(spread .* around 97\.9"),
            "rows": (X, Y[:39], r"^eta has 39 rows but X has 40")}


@pytest.mark.parametrize("case", ["few", "dup", "const", "rows"])
@pytest.mark.parametrize("name", sorted(FAST))
def test_every_regressor_refuses_bad_training_data_before_fitting(name, case):
    X, Y, match = _bad_training_sets()[case]
    assert case != "const" or 0 < np.ptp(X[:, 2]) < 1e-12 * 97.9  # really a rounding-level spread
    with pytest.raises(ValueError, match=match):
        REGRESSORS[name](**FAST[name]).fit(X, Y, seed=0)


@pytest.mark.parametrize("name", ["lm-mlp", "rbf"])
def test_surrogate_refuses_duplicated_rows_before_its_split(name):
    # copies of a row on both sides of the train/test division made the paper network's test MSE optimistic
    X = inputs(60, 22)
    X = np.vstack([X, X[:20]])
    kw = (dict(regressor_options=dict(epochs=2, hidden=(4,))) if name == "lm-mlp"
          else dict(split=(0.7, 0.15, 0.15)))
    with pytest.raises(ValueError, match=r"^X rows 0 and 60 are identical \(20 duplicated row\(s\) in all\)"):
        Surrogate.fit(X, curves_of(X), T, p=2, regressor=name, seed=1, **kw)


def test_pce_leave_one_out_error_is_brute_force_leave_one_out():
    X = inputs(45, 23)
    Y = fn(X) + 0.01 * np.random.default_rng(0).standard_normal((45, 2))  # not exactly polynomial
    r = PCERegressor(MEANS, STD, max_degree=3, max_terms_ratio=1.0).fit(X, Y)
    Phi = r._phi(X)
    tdeg = r.multi_index.sum(axis=1)
    loo = {}
    for deg in (1, 2):  # degree 3 (56 terms) does not fit 45 rows
        cols = np.flatnonzero(tdeg <= deg)
        err = np.zeros((45, 2))
        for i in range(45):  # refit without row i, predict it
            keep = np.arange(45) != i
            c = np.linalg.lstsq(Phi[keep][:, cols], Y[keep], rcond=None)[0]
            err[i] = Y[i] - Phi[i, cols] @ c
        loo[deg] = np.mean(err ** 2, axis=0)
    best = np.where(loo[2] < loo[1], 2, 1)
    np.testing.assert_array_equal(r.degrees, best)
    np.testing.assert_allclose(r.loo_error, np.minimum(loo[1], loo[2]), rtol=1e-8)


def test_gp_shared_start_refines_each_coordinate_from_one_shared_kernel(tmp_path):
    """start="shared": one kernel for all coordinates, then each coordinate's own from it; as accurate as the
    default on the smooth function, seeded, each coordinate's likelihood at least the shared kernel's, and
    saved and re-loaded with its start."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    from cranelib.surrogate.regressors.gp import _kernel

    X = inputs(150, 0)
    g = GPRegressor(n_restarts_optimizer=0, max_iter=100, start="shared").fit(X, fn(X), seed=0)
    Xt = inputs(300, 1, clip=2.0)
    rel = np.sqrt(np.mean((g.predict(Xt) - fn(Xt)) ** 2, axis=0)) / fn(Xt).std(axis=0)
    assert np.all(rel < REL_RMSE["gp"]), rel
    again = GPRegressor(n_restarts_optimizer=0, max_iter=100, start="shared").fit(X, fn(X), seed=0)
    np.testing.assert_array_equal(g.thetas, again.thetas)
    Z, Y = (X - g.x_mean) / g.x_std, (fn(X) - g.y_mean) / g.y_std
    kern = _kernel(5, g.nu, g.length_scale_bounds, g.noise_bounds)
    for j in range(2):  # scikit-learn's own likelihood: each coordinate's kernel at least as likely as the shared one
        lml = GaussianProcessRegressor(kern, optimizer=None).fit(Z, Y[:, j]).log_marginal_likelihood
        assert lml(g.thetas[j]) >= lml(g.shared_theta) - 1e-9
        assert not np.array_equal(g.thetas[j], g.shared_theta)
    s = Surrogate.fit(X, np.column_stack([fn(X), fn(X) @ [[1.0], [2.0]]]), np.linspace(0, 1, 3), p=2, regressor="gp",
                      regressor_options=dict(n_restarts_optimizer=0, max_iter=30, start="shared"), seed=1)
    s.save(tmp_path / "gp.npz")
    s2 = Surrogate.load(tmp_path / "gp.npz")
    assert s2.regressor.start == "shared"
    np.testing.assert_array_equal(s2.predict(Xt, warn=False), s.predict(Xt, warn=False))
    with pytest.raises(ValueError, match="start = 'fast' is invalid; allowed: 'default', 'shared'"):
        GPRegressor(start="fast")


def test_gp_fast_likelihood_is_scikit_learns():
    """The shared start's likelihood and gradient equal scikit-learn's (every nu, one and two targets)."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    from cranelib.surrogate.regressors.gp import _Likelihood, _kernel

    rng = np.random.default_rng(0)
    Z = rng.normal(size=(40, 5))
    Y = np.column_stack([np.sin(Z[:, 0]) + Z[:, 1] * Z[:, 2], Z[:, 3] ** 2]) + 0.01 * rng.normal(size=(40, 2))
    theta = np.log([1.3, 0.7, 1.9, 2.5, 0.9, 3.0, 1e-3])
    for nu in (0.5, 1.5, 2.5, np.inf):
        for y in (Y, Y[:, 0]):
            gp = GaussianProcessRegressor(_kernel(5, nu, (1e-2, 1e3), (1e-8, 1e-1)), optimizer=None).fit(Z, y)
            ref, gref = gp.log_marginal_likelihood(theta, eval_gradient=True)
            neg, gneg = _Likelihood(Z, y, nu)(theta)
            np.testing.assert_allclose(-neg, ref, rtol=1e-12)
            np.testing.assert_allclose(-gneg, gref, rtol=1e-10, atol=1e-12 * np.abs(gref).max())
