"""Tests of cranelib.nn.training (lm, adam, gauss_newton): Jacobian, Gauss-Newton matrices, LM and Adam trainers."""

import inspect
import math
import os

import numpy as np
import pytest
import torch

import cranelib.nn.training
import cranelib.nn.training.gauss_newton
from cranelib.nn.training import (ADAM_STOP, LM_STOP, MU_MIN, STOP_REASONS, AdamSettings, LMSettings, StopRule,
                                  TrainingData, jacobian, resolve_threads, train_adam, train_lm, trainer_defaults)
from cranelib.nn.training.gauss_newton import gauss_newton
from cranelib.nn.network import MLP, MinMaxScaler


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def smooth_data():
    """y = sin(x1) + x2^2 on [-2, 2]^2, 200 samples, min-max normalized; 160 train / 40 val."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, size=(200, 2))
    Y = (np.sin(X[:, 0]) + X[:, 1] ** 2)[:, None]
    Xn = MinMaxScaler().fit_transform(X)
    Yn = MinMaxScaler().fit_transform(Y)
    return Xn[:160], Yn[:160], Xn[160:], Yn[160:]


@pytest.fixture(scope="module")
def overfit_data():
    """12 noisy training points and 50 clean validation points: LM overfits within a few epochs."""
    rng = np.random.default_rng(1)
    f = lambda X: (np.sin(3 * X[:, 0]) + X[:, 1] ** 2)[:, None]
    Xt = rng.uniform(0, 1, size=(12, 2))
    Yt = f(Xt) + 0.3 * rng.standard_normal((12, 1))
    Xv = rng.uniform(0, 1, size=(50, 2))
    return Xt, Yt, Xv, f(Xv)


# ----------------------------------------------------------------------------- Jacobian
@pytest.mark.parametrize("activation", ["sigmoid", "tanh"])
@pytest.mark.parametrize("method", ["jacrev", "jacfwd"])
def test_jacobian_matches_central_differences(activation, method):
    net = MLP(3, 2, (4, 5), activation)
    rng = np.random.default_rng(5)
    theta = rng.normal(size=net.n_params)  # a random point, not the initialization
    X = rng.uniform(size=(7, 3))
    J = jacobian(net, theta, X, method).numpy()
    assert J.shape == (7 * 2, net.n_params)
    h = 1e-5
    J_fd = np.empty_like(J)
    for j in range(net.n_params):
        tp, tm = theta.copy(), theta.copy()
        tp[j] += h
        tm[j] -= h
        J_fd[:, j] = (net.forward_numpy(tp, X) - net.forward_numpy(tm, X)).ravel() / (2 * h)
    rel = np.linalg.norm(J - J_fd) / np.linalg.norm(J)
    assert rel < 1e-6, rel  # central differences: O(h^2) ~ 1e-10 truncation + 1e-11 rounding


@pytest.mark.parametrize(
    "n_in,hidden,n_out,activation",
    [(5, (10, 10, 10, 10), 10, "sigmoid"), (3, (6, 4), 2, "tanh"), (2, (7,), 3, "sigmoid"), (4, (), 3, "sigmoid")],
)
def test_layerwise_gauss_newton_equals_jtj(n_in, hidden, n_out, activation):
    net = MLP(n_in, n_out, hidden, activation)
    rng = np.random.default_rng(2)
    theta = rng.normal(scale=0.5, size=net.n_params)
    X = rng.uniform(size=(23, n_in))
    Y = rng.uniform(size=(23, n_out))
    J = jacobian(net, theta, X)
    e = (net.forward(torch.from_numpy(theta), torch.from_numpy(X)) - torch.from_numpy(Y)).reshape(-1)
    G, g, e2 = gauss_newton(net, theta, X, Y)  # layer-wise, no J
    JtJ = (J.T @ J).numpy()
    np.testing.assert_allclose(G.numpy(), JtJ, rtol=0, atol=1e-12 * np.abs(JtJ).max())
    np.testing.assert_allclose(g.numpy(), (J.T @ e).numpy(), rtol=0, atol=1e-12 * np.abs(g.numpy()).max())
    np.testing.assert_array_equal(e2.numpy(), e.detach().numpy())
    np.testing.assert_array_equal(G.numpy(), G.numpy().T)  # exactly symmetric
    G2, g2, _ = gauss_newton(net, theta, X, Y, method="jacrev")
    np.testing.assert_allclose(G2.numpy(), JtJ, rtol=1e-14, atol=1e-14 * np.abs(JtJ).max())


def test_lm_trajectory_independent_of_jacobian_method(smooth_data):
    Xt, Yt, Xv, Yv = smooth_data
    net = MLP(2, 1, (5,))
    a = train_lm(net, TrainingData(Xt, Yt, Xv, Yv), StopRule(epochs=8), seed=0)
    b = train_lm(net, TrainingData(Xt, Yt, Xv, Yv), StopRule(epochs=8), LMSettings(jacobian="jacrev"), seed=0)
    np.testing.assert_allclose(a.train_mse, b.train_mse, rtol=1e-8)
    np.testing.assert_array_equal(a.mu, b.mu)


# ----------------------------------------------------------------------------- LM behaviour
def test_lm_fits_smooth_function_and_beats_adam(smooth_data):
    Xt, Yt, Xv, Yv = smooth_data
    net = MLP(2, 1, (8, 8))  # 105 parameters
    epochs = 60
    data, stop = TrainingData(Xt, Yt, Xv, Yv), StopRule(epochs=epochs, max_fail=epochs)
    lm = train_lm(net, data, stop, seed=0)
    adam = train_adam(net, data, stop, AdamSettings(lr=0.05), seed=0)
    # Normalized targets have variance ~0.064, so MSE < 2e-5 means R^2 > 0.9997 (the paper's
    # accuracy level); LM reaches ~1e-6 on this smooth 2-D function in < 50 epochs for every
    # seed tried (worst ~4e-6), a 5x margin.
    assert lm.epochs <= epochs
    assert lm.train_mse[lm.best_epoch] < 2e-5
    assert lm.val_mse[lm.best_epoch] < 5e-5
    assert lm.train_mse[lm.best_epoch] < 1e-2 * adam.train_mse[adam.best_epoch]
    assert adam.method == "adam" and adam.mu is None and len(adam.train_mse) == adam.epochs + 1
    # max_fail = epochs: the validation rule cannot fire first, both run the full budget
    assert lm.stop_reason == adam.stop_reason == "epochs" and lm.epochs == adam.epochs == epochs
    for r in (lm, adam):
        assert r.best_epoch == np.argmin(r.val_mse)  # first epoch of the lowest validation MSE
        # the returned weights really have the recorded errors (recomputed with numpy)
        train = np.mean((net.forward_numpy(r.theta, Xt) - Yt) ** 2)
        val = np.mean((net.forward_numpy(r.theta, Xv) - Yv) ** 2)
        np.testing.assert_allclose([train, val], [r.train_mse[r.best_epoch], r.val_mse[r.best_epoch]], rtol=1e-10)


def test_early_stopping_returns_best_validation_weights(overfit_data):
    Xt, Yt, Xv, Yv = overfit_data
    net = MLP(2, 1, (8, 8))
    r = train_lm(net, TrainingData(Xt, Yt, Xv, Yv), StopRule(epochs=200, max_fail=6), seed=0, record_params=True)
    assert r.stop_reason == "validation" and r.stop_message == STOP_REASONS["validation"]
    assert r.best_epoch == r.epochs - 6
    assert r.val_mse[r.best_epoch] == r.val_mse.min()
    assert np.all(r.val_mse[r.best_epoch + 1:] >= r.val_mse[r.best_epoch])
    np.testing.assert_array_equal(r.theta, r.theta_history[r.best_epoch])
    np.testing.assert_array_equal(r.theta_final, r.theta_history[-1])
    assert not np.array_equal(r.theta, r.theta_final)
    # the returned weights really have the recorded validation error
    val = np.mean((net.forward_numpy(r.theta, Xv) - Yv) ** 2)
    np.testing.assert_allclose(val, r.val_mse[r.best_epoch], rtol=1e-10)
    assert r.train_mse[-1] < r.train_mse[r.best_epoch]  # still improving on the training set
    assert r.theta_history.shape == (r.epochs + 1, net.n_params)
    # the whole validation history, recomputed with numpy from the recorded parameters
    val_hist = [np.mean((net.forward_numpy(th, Xv) - Yv) ** 2) for th in r.theta_history]
    np.testing.assert_allclose(val_hist, r.val_mse, rtol=1e-10)
    assert r.best_epoch == np.argmin(val_hist) and 0 < r.best_epoch < r.epochs < 200
    assert all(v >= val_hist[r.best_epoch] for v in val_hist[r.best_epoch + 1:])  # six failures in a row


def test_adam_early_stopping_uses_same_logic(overfit_data):
    Xt, Yt, Xv, Yv = overfit_data
    net = MLP(2, 1, (8, 8))
    r = train_adam(net, TrainingData(Xt, Yt, Xv, Yv), StopRule(epochs=2000, max_fail=10), AdamSettings(lr=0.05), seed=0,
                   record_params=True)
    assert r.stop_reason == "validation"
    assert r.best_epoch == r.epochs - 10
    np.testing.assert_array_equal(r.theta, r.theta_history[r.best_epoch])
    assert r.epochs < 2000 and r.stop_message == "Validation stop."
    val_hist = [np.mean((net.forward_numpy(th, Xv) - Yv) ** 2) for th in r.theta_history]
    np.testing.assert_allclose(val_hist, r.val_mse, rtol=1e-10)
    assert r.best_epoch == np.argmin(val_hist) > 0
    train_hist = [np.mean((net.forward_numpy(th, Xt) - Yt) ** 2) for th in r.theta_history]
    np.testing.assert_allclose(train_hist, r.train_mse, rtol=1e-10)


@pytest.mark.parametrize("mu_dec,mu_inc", [(0.1, 10.0), (0.5, 3.0)])
def test_mu_follows_decrease_increase_rules(overfit_data, mu_dec, mu_inc):
    Xt, Yt, Xv, Yv = overfit_data
    net = MLP(2, 1, (8, 8))
    settings = LMSettings(mu=1e-3, mu_dec=mu_dec, mu_inc=mu_inc)
    r = train_lm(net, TrainingData(Xt, Yt), StopRule(epochs=40, min_grad=0.0), settings, seed=3)
    assert r.mu[0] == 1e-3 and len(r.mu) == r.epochs + 1
    assert r.n_rejected.sum() > 0  # the run exercises rejections
    for k in range(1, r.epochs + 1):
        mu = r.mu[k - 1]
        for _ in range(r.n_rejected[k]):
            mu = mu * mu_inc
        if r.accepted[k]:
            mu = max(mu * mu_dec, MU_MIN)
            assert r.train_mse[k] < r.train_mse[k - 1]
        else:
            assert r.train_mse[k] == r.train_mse[k - 1]
        assert r.mu[k] == mu, (k, r.mu[k], mu)


def test_stop_on_mu_max_min_grad_goal_and_epochs():
    rng = np.random.default_rng(0)
    X = rng.uniform(size=(40, 3))
    Y = X @ rng.standard_normal((3, 2)) + 0.1 * rng.standard_normal((40, 2))
    net = MLP(3, 2, ())  # linear least squares: LM converges in a few steps, then cannot improve
    r = train_lm(net, TrainingData(X, Y), StopRule(epochs=100, min_grad=0.0))
    assert r.stop_reason == "mu_max" and r.mu[-1] > 1e10 and not r.accepted[-1]
    r = train_lm(net, TrainingData(X, Y), StopRule(epochs=100, min_grad=1e-7))
    assert r.stop_reason == "min_grad" and r.grad_norm[-1] < 1e-7 <= r.grad_norm[-2]
    r = train_lm(net, TrainingData(X, Y), StopRule(epochs=100, goal=0.05))
    assert r.stop_reason == "goal" and r.train_mse[-1] <= 0.05 < r.train_mse[-2]
    r = train_lm(net, TrainingData(X, Y), StopRule(epochs=0), seed=4)
    assert r.stop_reason == "epochs" and r.epochs == 0 and r.best_epoch == 0
    np.testing.assert_array_equal(r.theta, net.init_params(4))
    r = train_lm(net, TrainingData(X, Y), StopRule(epochs=2, min_grad=0.0))
    assert r.stop_reason == "epochs" and r.epochs == 2 and r.val_mse is None and r.best_epoch == 2


def test_seeds_reproduce_exactly(smooth_data):
    Xt, Yt, Xv, Yv = smooth_data
    net = MLP(2, 1, (6,))
    data = TrainingData(Xt, Yt, Xv, Yv)
    a = train_lm(net, data, StopRule(epochs=10), seed=11)
    b = train_lm(net, data, StopRule(epochs=10), seed=11)
    c = train_lm(net, data, StopRule(epochs=10), seed=12)
    np.testing.assert_array_equal(a.theta, b.theta)
    np.testing.assert_array_equal(a.train_mse, b.train_mse)
    np.testing.assert_array_equal(a.mu, b.mu)
    assert not np.array_equal(a.theta, c.theta)
    d = train_adam(net, data, ADAM_STOP.replace(epochs=10), seed=11)
    e = train_adam(net, data, ADAM_STOP.replace(epochs=10), seed=11)
    np.testing.assert_array_equal(d.theta, e.theta)


def test_history_records_all_sets_and_original_units(smooth_data):
    Xt, Yt, Xv, Yv = smooth_data
    net = MLP(2, 1, (6,))
    data = TrainingData(Xt, Yt, Xv, Yv, Xv[:10], Yv[:10], target_scale=[3.0])
    r = train_lm(net, data, StopRule(epochs=5, max_fail=50))
    h = r.history
    for key in ("epoch", "train_mse", "val_mse", "test_mse", "mu", "grad_norm", "n_rejected", "train_mse_orig"):
        assert h[key].shape == (r.epochs + 1,), key
    np.testing.assert_allclose(r.train_mse_orig, 9.0 * r.train_mse, rtol=1e-12)
    np.testing.assert_allclose(r.train_mse[0], np.mean((net.forward_numpy(net.init_params(0), Xt) - Yt) ** 2))
    assert np.all(np.isfinite(r.grad_norm)) and r.wall_time_s > 0
    # epoch 0 recomputed independently: test MSE with numpy, ||J^T e|| with the torch.func Jacobian
    th0 = net.init_params(0)
    np.testing.assert_allclose(r.test_mse[0], np.mean((net.forward_numpy(th0, Xv[:10]) - Yv[:10]) ** 2), rtol=1e-12)
    e0 = (net.forward_numpy(th0, Xt) - Yt).ravel()
    np.testing.assert_allclose(r.grad_norm[0], np.linalg.norm(jacobian(net, th0, Xt).numpy().T @ e0), rtol=1e-10)


def test_input_validation_messages(smooth_data):
    Xt, Yt, Xv, Yv = smooth_data
    net = MLP(2, 1, (4,))
    with pytest.raises(ValueError, match="X_val and Y_val must be given together"):
        train_lm(net, TrainingData(Xt, Yt, Xv, None))
    with pytest.raises(ValueError, match="X_train must have 2 columns"):
        train_lm(net, TrainingData(np.zeros((5, 3)), Yt[:5]))
    with pytest.raises(ValueError, match="same number of rows"):
        train_lm(net, TrainingData(Xt, Yt[:10]))
    bad = Xt.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="X_train contains a non-finite value"):
        train_lm(net, TrainingData(bad, Yt))
    with pytest.raises(ValueError, match=r"mu_dec = 1.5 is invalid; allowed range: 0.0 < mu_dec < 1.0"):
        train_lm(net, TrainingData(Xt, Yt), settings=LMSettings(mu_dec=1.5))
    with pytest.raises(ValueError, match="mu_inc"):
        train_lm(net, TrainingData(Xt, Yt), settings=LMSettings(mu_inc=1.0))
    with pytest.raises(ValueError, match="max_fail"):
        train_lm(net, TrainingData(Xt, Yt), StopRule(max_fail=0))
    with pytest.raises(ValueError, match="theta0 must have shape"):
        train_lm(net, TrainingData(Xt, Yt), theta0=np.zeros(3))
    with pytest.raises(ValueError, match="jacobian = 'fd'"):
        train_lm(net, TrainingData(Xt, Yt), settings=LMSettings(jacobian="fd"))
    with pytest.raises(ValueError, match="lr"):
        train_adam(net, TrainingData(Xt, Yt), settings=AdamSettings(lr=0))


def test_num_threads_restored_and_auto(smooth_data):
    Xt, Yt, _, _ = smooth_data
    before = torch.get_num_threads()
    r = train_lm(MLP(2, 1, (3,)), TrainingData(Xt, Yt), StopRule(epochs=2), num_threads=1)
    assert torch.get_num_threads() == before and r.options["num_threads"] == 1
    r = train_lm(MLP(2, 1, (3,)), TrainingData(Xt, Yt), StopRule(epochs=2))  # "auto": small problem -> one thread
    assert r.options["num_threads"] == 1 and torch.get_num_threads() == before
    assert resolve_threads("auto", MLP(), 760) in (1, 2)  # paper size: 2 only on an idle machine
    assert resolve_threads(None, MLP(), 760) is None
    with pytest.raises(ValueError, match="num_threads = 'many'"):
        train_lm(MLP(2, 1, (3,)), TrainingData(Xt, Yt), num_threads="many")
    with pytest.raises(ValueError, match="num_threads = 0"):
        train_lm(MLP(2, 1, (3,)), TrainingData(Xt, Yt), num_threads=0)


def test_recorded_training_mse_is_the_one_used_for_acceptance(smooth_data):
    # the SSE of an accepted trial step and the SSE recomputed at the start of the next epoch
    # are computed by the same operations, so the history is consistent with the decisions
    Xt, Yt, _, _ = smooth_data
    net = MLP(2, 1, (6, 6))
    r = train_lm(net, TrainingData(Xt, Yt), StopRule(epochs=30, min_grad=0.0), seed=2, record_params=True)
    for k in range(r.epochs + 1):
        e = (net.forward(torch.from_numpy(r.theta_history[k]), torch.from_numpy(Xt)) - torch.from_numpy(Yt)).reshape(-1)
        assert float(e @ e) / e.numel() == r.train_mse[k]


def test_default_training_does_not_depend_on_the_process_thread_setting():
    """Same seed, same weights, whatever torch's global thread count (BLAS sums differ across counts)."""
    import torch

    from cranelib.nn.training import StopRule, TrainingData, train_lm
    from cranelib.nn.network import MLP

    net = MLP(5, 4, (8, 8))
    rng = np.random.default_rng(3)
    X = rng.random((300, 5))
    Y = np.sin(X @ rng.random((5, 4)))
    old = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        a = train_lm(net, TrainingData(X, Y, X[:40], Y[:40]), StopRule(epochs=15, max_fail=100), seed=5)
        torch.set_num_threads(1)
        b = train_lm(net, TrainingData(X, Y, X[:40], Y[:40]), StopRule(epochs=15, max_fail=100), seed=5)
    finally:
        torch.set_num_threads(old)
    assert a.options["num_threads"] == b.options["num_threads"] == 1
    assert np.array_equal(a.theta, b.theta)


# ----------------------------------------------------------------------------- MATLAB trainlm
def test_train_lm_defaults_are_matlab_trainlm():
    """The paper uses MATLAB's default trainlm settings: pinned, so that any change fails here."""
    p = trainer_defaults("lm")
    names = ("mu", "mu_dec", "mu_inc", "mu_max", "epochs", "min_grad", "max_fail", "goal", "max_time")
    assert {k: p[k] for k in names} == {
        "mu": 1e-3, "mu_dec": 0.1, "mu_inc": 10.0, "mu_max": 1e10, "epochs": 1000, "min_grad": 1e-7,
        "max_fail": 6, "goal": 0.0, "max_time": math.inf,
    }
    sig = inspect.signature(train_lm).parameters
    assert p["jacobian"] == "layerwise" and sig["num_threads"].default == 1 and MU_MIN == 1e-20
    assert sig["stop"].default is LM_STOP and sig["settings"].default == LMSettings()
    q = trainer_defaults("adam")
    assert {k: q[k] for k in ("lr", "betas", "eps", "epochs", "min_grad", "max_fail")} == {
        "lr": 1e-2, "betas": (0.9, 0.999), "eps": 1e-8, "epochs": 1000, "min_grad": 1e-7, "max_fail": 50,
    }
    # ... and they are what a default call really uses
    r = train_lm(MLP(2, 1, (3,)), TrainingData(np.zeros((4, 2)), np.zeros((4, 1))), LM_STOP.replace(epochs=0))
    assert {k: r.options[k] for k in names if k != "epochs"} == {k: p[k] for k in names if k != "epochs"}


def test_default_mu_is_multiplied_by_ten_per_rejection(smooth_data):
    """With the default settings, the recorded mu history shows x10 per rejected trial step and
    x0.1 per accepted step; a changed default mu_inc or mu_dec gives another history."""
    Xt, Yt, _, _ = smooth_data
    net = MLP(2, 1, (6, 6))
    r = train_lm(net, TrainingData(Xt, Yt), StopRule(epochs=12, min_grad=0.0), seed=2)  # every mu setting default
    np.testing.assert_array_equal(r.history["mu"], r.mu)
    assert r.mu[0] == 1e-3 and r.accepted.all()
    assert set(r.n_rejected[1:]) == {0, 1, 2}  # steps taken at once, after one and after two rejections
    for k in range(1, r.epochs + 1):
        mu = r.mu[k - 1]
        for _ in range(r.n_rejected[k]):
            mu = mu * 10.0
        assert r.mu[k] == mu * 0.1, (k, r.mu[k - 1], r.n_rejected[k], r.mu[k])
        np.testing.assert_allclose(r.mu[k] / r.mu[k - 1], 10.0 ** (r.n_rejected[k] - 1), rtol=1e-12)
    other = train_lm(net, TrainingData(Xt, Yt), StopRule(epochs=12, min_grad=0.0), LMSettings(mu_inc=5.0), seed=2)
    assert not np.array_equal(other.mu, r.mu)
    # an epoch with no acceptable step: mu climbs by x10 per rejection until it passes mu_max
    rng = np.random.default_rng(0)
    X = rng.uniform(size=(40, 3))
    Y = X @ rng.standard_normal((3, 2)) + 0.1 * rng.standard_normal((40, 2))
    s = train_lm(MLP(3, 2, ()), TrainingData(X, Y), StopRule(min_grad=0.0))
    assert s.stop_reason == "mu_max" and not s.accepted[-1] and s.n_rejected[-1] > 1
    mu = s.mu[-2]
    for _ in range(s.n_rejected[-1]):
        mu = mu * 10.0
    assert s.mu[-1] == mu and s.mu[-1] / 10.0 <= 1e10 < s.mu[-1]


def test_gauss_newton_names_importable_from_the_training_package():
    assert cranelib.nn.training.jacobian is cranelib.nn.training.gauss_newton.jacobian
    assert cranelib.nn.training.gauss_newton.gauss_newton is gauss_newton


def test_auto_threads_rule_is_deterministic_given_load(monkeypatch):
    """``num_threads="auto"``: 2 threads only for a large problem on an idle machine."""
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    old = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        monkeypatch.setattr(os, "getloadavg", lambda: (0.2, 0.2, 0.2))
        assert resolve_threads("auto", MLP(), 760) == 2  # paper size: 760 * 10 * 500 = 3.8e6 entries
        assert resolve_threads("auto", MLP(2, 1, (3,)), 760) == 1  # small problem
        monkeypatch.setattr(os, "getloadavg", lambda: (1.0, 1.0, 1.0))
        assert resolve_threads("auto", MLP(), 760) == 1  # busy machine
        assert resolve_threads(3, MLP(), 760) == 3
    finally:
        torch.set_num_threads(old)


# ----------------------------------------------------------------------------- call objects
def test_training_data_stop_rule_and_settings_objects(smooth_data):
    """The data, stopping rule and settings objects: checked on construction, rows picked by index."""
    Xt, Yt, Xv, Yv = smooth_data
    X, Y = np.vstack([Xt, Xv]), np.vstack([Yt, Yv])
    rows = {"train": np.arange(160), "val": np.arange(160, 200), "test": np.arange(0)}
    d = TrainingData.from_rows(X, Y, rows, target_scale=[2.0])
    np.testing.assert_array_equal(d.X_val, Xv)
    assert d.X_test is None and d.Y_test is None and d.target_scale == [2.0]
    net = MLP(2, 1, (4,))
    a = train_lm(net, d, StopRule(epochs=3), seed=1)
    b = train_lm(net, TrainingData(Xt, Yt, Xv, Yv, target_scale=[2.0]), StopRule(epochs=3), seed=1)
    np.testing.assert_array_equal(a.theta, b.theta)
    with pytest.raises(ValueError, match="a 'train' entry is required"):
        TrainingData.from_rows(X, Y, {"val": rows["val"]})
    with pytest.raises(ValueError, match="epochs = -1 is invalid"):
        LM_STOP.replace(epochs=-1)
    assert LM_STOP.replace(epochs=5) == StopRule(epochs=5) and LM_STOP.epochs == 1000
    assert ADAM_STOP == StopRule(max_fail=50)
    with pytest.raises(ValueError, match="mu_max = 0.0001 is invalid; allowed range: 0.01 < mu_max"):
        LMSettings(mu=0.01, mu_max=1e-4)
    with pytest.raises(ValueError, match=r"betas = \(0.9,\) is invalid"):
        AdamSettings(betas=(0.9,))
    with pytest.raises(ValueError, match="stop of type dict is invalid; allowed: a cranelib.nn.training.StopRule"):
        train_lm(net, d, {"epochs": 3})
    with pytest.raises(ValueError, match="settings of type AdamSettings is invalid"):
        train_lm(net, d, LM_STOP, AdamSettings())
    with pytest.raises(ValueError, match="data of type ndarray is invalid"):
        train_adam(net, Xt)


def test_trainer_config_maps_flat_options():
    from cranelib.nn.training import FAST_LM_STOP, FastLMSettings, trainer_config

    stop, settings = trainer_config("lm", epochs=7, mu_inc=5.0)
    assert stop == LM_STOP.replace(epochs=7) and settings == LMSettings(mu_inc=5.0)
    stop, settings = trainer_config("lm-fast", max_fail=9, n_chunks=3)
    assert stop == FAST_LM_STOP.replace(max_fail=9) and settings == FastLMSettings(n_chunks=3)
    assert trainer_config("adam") == (ADAM_STOP, AdamSettings())
    with pytest.raises(ValueError, match="option 'lr' is invalid for trainer 'lm'; allowed: mu, mu_dec, "):
        trainer_config("lm", lr=0.1)
    with pytest.raises(ValueError, match="trainer = 'sgd' is invalid"):
        trainer_config("sgd")
    assert list(trainer_defaults("adam"))[:3] == ["lr", "betas", "eps"]
