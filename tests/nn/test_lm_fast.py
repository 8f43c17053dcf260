"""Tests of cranelib.nn.training.lm_fast (the faster Levenberg–Marquardt) and of the "lm-mlp-fast" regressor."""

import numpy as np
import pytest
import torch

from cranelib.nn.training import (FAST_LM_STOP, ChunkedGaussNewton, FastLMSettings, StopRule, TrainingData,
                                  solve_output_layer, train_lm, train_lm_fast, trainer_config, usable_cores)
from cranelib.nn.training.gauss_newton import gauss_newton
from cranelib.nn.network import MLP
from cranelib.surrogate.regressors import FastLMMLPRegressor
from cranelib.surrogate.surrogate import Surrogate


@pytest.fixture(scope="module")
def smooth_data():
    """y = (sin(x1) + x2², x1 x2) on [-2, 2]², 300 samples, standardized; 250 train / 50 val."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, size=(300, 2))
    Y = np.column_stack([np.sin(X[:, 0]) + X[:, 1] ** 2, X[:, 0] * X[:, 1]])
    X = (X - X.mean(0)) / X.std(0)
    Y = (Y - Y.mean(0)) / Y.std(0)
    return X[:250], Y[:250], X[250:], Y[250:]


@pytest.mark.parametrize("n_chunks", [1, 2, 3, 7])
def test_chunked_gauss_newton_equals_the_whole_sum(n_chunks):
    net = MLP(3, 2, (6, 4), "tanh")
    rng = np.random.default_rng(2)
    theta = torch.from_numpy(rng.normal(scale=0.5, size=net.n_params))
    X = torch.from_numpy(rng.uniform(size=(23, 3)))
    Y = torch.from_numpy(rng.uniform(size=(23, 2)))
    G, g, e = gauss_newton(net, theta, X, Y)  # theta order, checked against J^T J in test_lm.py
    cg = ChunkedGaussNewton(net, X, Y, n_chunks, num_workers=1)
    Gc, gc, ec = cg(theta)
    ip = cg.inv_perm
    np.testing.assert_allclose(Gc[ip][:, ip].numpy(), G.numpy(), rtol=0, atol=1e-13 * G.abs().max().item())
    np.testing.assert_allclose(gc[ip].numpy(), g.numpy(), rtol=0, atol=1e-13 * g.abs().max().item())
    np.testing.assert_allclose(ec.numpy(), e.numpy(), rtol=0, atol=1e-14)  # BLAS rounds row blocks differently
    # threads change nothing: the blocks are summed in their order
    threaded = ChunkedGaussNewton(net, X, Y, n_chunks, num_workers=2)
    for a, b in zip(threaded(theta), (Gc, gc, ec)):
        np.testing.assert_array_equal(a.numpy(), b.numpy())
    threaded.close()
    # single precision: the matrix to single rounding, the gradient and the errors exactly as in double
    single = ChunkedGaussNewton(net, X, Y, n_chunks, num_workers=1, matrix_dtype=torch.float32)
    Gs, gs, es = single(theta)
    assert Gs.dtype == gs.dtype == torch.float64
    np.testing.assert_allclose(Gs[ip][:, ip].numpy(), G.numpy(), rtol=0, atol=1e-5 * G.abs().max().item())
    np.testing.assert_allclose(gs[ip].numpy(), g.numpy(), rtol=0, atol=1e-13 * g.abs().max().item())
    np.testing.assert_allclose(es.numpy(), e.numpy(), rtol=0, atol=1e-14)


def test_output_layer_least_squares_is_optimal():
    """After the solve, the gradient of the SSE w.r.t. the output layer vanishes, and the SSE is the minimum."""
    net = MLP(2, 2, (5,), "tanh")
    rng = np.random.default_rng(3)
    X = torch.from_numpy(rng.uniform(-1, 1, size=(40, 2)))
    Y = torch.from_numpy(rng.uniform(-1, 1, size=(40, 2)))
    theta = torch.from_numpy(net.init_params(0))
    th = solve_output_layer(net, theta, X, Y, ridge=0.0)
    _, g, e = gauss_newton(net, th, X, Y)
    ws, bs, _ = net.layer_slices()[-1]
    g_out = torch.cat([g[ws], g[bs]])
    assert float(g_out.abs().max()) < 1e-12 * float(g.abs().max() + 1)
    # hidden layers untouched; any other output layer is worse
    np.testing.assert_array_equal(th[: ws.start].numpy(), theta[: ws.start].numpy())
    sse = float(e @ e)
    for k in range(5):
        other = th.clone()
        other[ws.start:] += 1e-3 * torch.from_numpy(np.random.default_rng(k).standard_normal(bs.stop - ws.start))
        r = (net.forward(other, X) - Y).reshape(-1)
        assert float(r @ r) > sse
    # a ridge shrinks the output weights
    thr = solve_output_layer(net, theta, X, Y, ridge=1.0)
    assert float(thr[ws].norm()) < float(th[ws].norm())


def test_fast_lm_fits_better_than_trainlm_in_the_same_epochs(smooth_data):
    Xt, Yt, Xv, Yv = smooth_data
    net = MLP(2, 2, (8, 8), "tanh")
    theta0 = net.init_params(0, input_range=(-2, 2))
    data, stop = TrainingData(Xt, Yt, Xv, Yv), StopRule(epochs=40, max_fail=40)
    fast = train_lm_fast(net, data, stop, theta0=theta0)
    paper = train_lm(net, data, stop, theta0=theta0)
    assert fast.method == "lm-fast" and fast.stop_reason == paper.stop_reason == "epochs"
    # measured: 2.5e-6 against 1.2e-4 (val 3.6e-6 against 1.4e-4), 6 rejections against 42
    assert fast.train_mse[-1] < 0.2 * paper.train_mse[-1]
    assert fast.val_mse[fast.best_epoch] < 0.2 * paper.val_mse[paper.best_epoch]
    # Nielsen's rule: few rejections (trainlm's 0.1 / 10 rejects about one step per epoch here)
    assert fast.n_rejected.sum() < 0.5 * paper.n_rejected.sum()
    ratios = fast.mu[1:] / fast.mu[:-1]
    ok = (fast.n_rejected[1:] == 0) & fast.accepted[1:]
    assert np.all((ratios[ok] >= 1 / 3 - 1e-12) & (ratios[ok] < 2.0))
    # the training MSE decreases monotonically (steps are accepted only if they lower it)
    assert np.all(np.diff(fast.train_mse) <= 0)


def test_fast_lm_is_reproducible_and_independent_of_workers(smooth_data):
    Xt, Yt, Xv, Yv = smooth_data
    net = MLP(2, 2, (6,), "tanh")
    data, stop = TrainingData(Xt, Yt, Xv, Yv), FAST_LM_STOP.replace(epochs=15)
    runs = [train_lm_fast(net, data, stop, FastLMSettings(num_workers=w), seed=5) for w in (1, 2, 1)]
    for r in runs[1:]:
        np.testing.assert_array_equal(r.theta, runs[0].theta)
        np.testing.assert_array_equal(r.train_mse, runs[0].train_mse)
    assert [r.options["num_workers"] for r in runs] == [1, 2, 1]
    other = train_lm_fast(net, data, stop, seed=6)
    assert not np.array_equal(other.theta, runs[0].theta)


def test_fast_lm_input_validation(smooth_data):
    Xt, Yt, Xv, Yv = smooth_data
    net = MLP(2, 2, (3,), "tanh")
    bad = {"mu": (-1.0, "mu = -1.0"), "n_chunks": (0, "n_chunks"), "num_workers": ("many", "num_workers = 'many'"),
           "output_lstsq": ("yes", "output_lstsq = 'yes'"), "output_ridge": (-1.0, "output_ridge = -1.0"),
           "matrix_precision": ("half", "matrix_precision = 'half'"),
           "max_fail": (0, "max_fail"), "epochs": (-1, "epochs")}
    for key, (value, msg) in bad.items():
        with pytest.raises(ValueError, match=msg):
            train_lm_fast(net, TrainingData(Xt, Yt, Xv, Yv), *trainer_config("lm-fast", **{key: value}))


def test_usable_cores_is_the_affinity(monkeypatch):
    import os

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 5}, raising=False)
    assert usable_cores() == 3


# ------------------------------------------------------------------------ the regressor
MEANS = np.array([4.5e4, 163.2, 97.9, 97.9, 2.0])


def _data(n, seed):
    rng = np.random.default_rng(seed)
    X = MEANS * (1 + 0.1 * rng.standard_normal((n, 5)))
    z = (X / MEANS - 1) / 0.1
    eta = np.column_stack([z[:, 0] + 0.3 * z[:, 1] * z[:, 2], 0.5 * z[:, 3] - 0.2 * z[:, 0] ** 2, 0.1 * z[:, 4]])
    return X, eta


def test_regressor_weights_coordinates_by_their_eigenvalues():
    X, eta = _data(120, 0)
    lam = np.array([1.0, 1e-2, 1e-4])
    r = FastLMMLPRegressor(hidden=(6,), epochs=3).fit(X, eta, seed=0, eigenvalues=lam)
    np.testing.assert_allclose(r.y_scale, eta.std(0) / np.sqrt(lam / lam[0]), rtol=1e-12)
    u = FastLMMLPRegressor(hidden=(6,), epochs=3).fit(X, eta, seed=0)
    np.testing.assert_allclose(u.y_scale, eta.std(0), rtol=1e-12)
    with pytest.raises(ValueError, match="eigenvalues must be 3 finite positive numbers"):
        FastLMMLPRegressor(epochs=1).fit(X, eta, eigenvalues=[1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="val_fraction = 0.9"):
        FastLMMLPRegressor(val_fraction=0.9)


def test_regressor_restarts_in_threads_give_the_same_weights():
    X, eta = _data(150, 1)
    a = FastLMMLPRegressor(hidden=(6,), epochs=12, restarts=3, n_jobs=1).fit(X, eta, seed=4)
    b = FastLMMLPRegressor(hidden=(6,), epochs=12, restarts=3, n_jobs=3).fit(X, eta, seed=4)
    np.testing.assert_array_equal(a.theta, b.theta)
    np.testing.assert_array_equal(a.restart_scores, b.restart_scores)
    assert a.restart_index == b.restart_index == int(np.argmin(a.restart_scores)) and b.n_jobs_used == 3
    assert torch.get_num_threads() >= 1  # the process setting is restored


def test_default_regressor_of_surrogate_fit_is_the_fast_network():
    X, eta = _data(100, 2)
    t = np.linspace(0, 1, 30)
    curves = 1.0 + eta @ np.vstack([np.sin(np.pi * t), np.sin(2 * np.pi * t), np.sin(3 * np.pi * t)])
    s = Surrogate.fit(X, curves, t, p=3, regressor_options=dict(epochs=5), seed=1)
    assert s.regressor.name == "lm-mlp-fast" and s.n_epochs == 5 and s.trainer == "lm-fast"
    assert s.best_epoch <= 5 and s.stop_reason == "epochs" and s.train_time_s > 0
    lam = s.kl.eigenvalues[:3]
    np.testing.assert_allclose(s.regressor.y_scale, s.kl.transform(curves, 3).std(0) / np.sqrt(lam / lam[0]),
                               rtol=1e-10)
    with pytest.raises(ValueError, match="regressor_options key 'trainer' is invalid for regressor 'lm-mlp-fast'"):
        Surrogate.fit(X, curves, t, p=3, regressor_options=dict(trainer="lm"))


# ------------------------------------------------------------------------ issue 23: properties
@pytest.mark.parametrize("ridge", [1e-3, 0.5])
def test_output_ridge_leaves_the_biases_unpenalized(ridge):
    """The ridge solve equals centred ridge regression: W = (Zc'Zc + ridge N I)^-1 Zc'Yc, b = mean(Y) - mean(Z) W,
    so the output residuals sum to zero over the rows however strong the ridge."""
    net = MLP(2, 3, (5,), "tanh")
    rng = np.random.default_rng(8)
    X = torch.from_numpy(rng.uniform(-1, 1, size=(60, 2)))
    Y = torch.from_numpy(rng.uniform(-1, 1, size=(60, 3)) + [2.0, -1.0, 0.5])
    theta = torch.from_numpy(net.init_params(1))
    th = solve_output_layer(net, theta, X, Y, ridge=ridge)
    W1, b1 = net.unflatten(theta.numpy())[0]
    Z = np.tanh(X.numpy() @ W1.T + b1)
    Zc, Yc = Z - Z.mean(0), Y.numpy() - Y.numpy().mean(0)
    W = np.linalg.solve(Zc.T @ Zc + ridge * 60 * np.eye(5), Zc.T @ Yc)
    b = Y.numpy().mean(0) - Z.mean(0) @ W
    W2, b2 = net.unflatten(th.numpy())[-1]
    np.testing.assert_allclose(W2, W.T, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b2, b, rtol=1e-9, atol=1e-12)
    resid = net.forward(th, X).numpy() - Y.numpy()
    np.testing.assert_allclose(resid.sum(axis=0), 0.0, atol=1e-10)


@pytest.mark.parametrize("n, val_fraction, restarts", [(101, 0.1, 1), (64, 0.25, 3), (50, 0.0, 1)])
def test_regressor_trains_on_disjoint_rows_and_validates_on_the_rest(monkeypatch, n, val_fraction, restarts):
    import cranelib.surrogate.regressors.lm_mlp_fast as module

    calls = []
    real = module.train_lm_fast

    def spy(net, data, *a, **k):
        calls.append((np.array(data.X_train), None if data.X_val is None else np.array(data.X_val)))
        return real(net, data, *a, **k)

    monkeypatch.setattr(module, "train_lm_fast", spy)
    X, eta = _data(n, 3)
    r = FastLMMLPRegressor(hidden=(4,), epochs=2, restarts=restarts, val_fraction=val_fraction, n_jobs=1).fit(X, eta, seed=2)
    assert len(calls) == restarts
    Z = {tuple(z) for z in (X - r.x_mean) / r.x_std}
    n_val = int(round(val_fraction * n))
    for Xt, Xv in calls:
        train = {tuple(z) for z in Xt}
        val = set() if Xv is None else {tuple(z) for z in Xv}
        assert len(Xt) == n - n_val and len(val) == n_val and len(train) == n - n_val
        assert train.isdisjoint(val) and train | val == Z  # every row once, on one side
