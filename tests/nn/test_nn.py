"""Tests of cranelib.nn.network: MLP layout, forward passes, initialization, min–max scaler."""

import numpy as np
import pytest
import torch

from cranelib.nn.network import MLP, MinMaxScaler, nguyen_widrow_layer


def test_paper_architecture_has_500_parameters():
    net = MLP()  # defaults: 5 -> (10, 10, 10, 10) -> 10, sigmoid
    assert net.layer_sizes == (5, 10, 10, 10, 10, 10)
    assert net.n_params == 5 * 10 + 10 + 3 * (10 * 10 + 10) + 10 * 10 + 10 == 500
    assert net.n_layers == 5


def test_unflatten_flatten_roundtrip_and_layout():
    net = MLP(3, 2, (4, 5))
    theta = np.arange(net.n_params, dtype=np.float64)
    layers = net.unflatten(theta)
    assert [W.shape for W, _ in layers] == [(4, 3), (5, 4), (2, 5)]
    # layout: W_0 row-major, then b_0, then W_1 ...
    assert layers[0][0][0, 1] == 1.0 and layers[0][1][0] == 12.0 and layers[1][0][0, 0] == 16.0
    np.testing.assert_array_equal(net.flatten(layers), theta)
    with pytest.raises(ValueError, match="theta must have shape"):
        net.unflatten(np.zeros(net.n_params + 1))


@pytest.mark.parametrize("activation", ["sigmoid", "tanh"])
def test_forward_variants_agree(activation):
    net = MLP(4, 3, (6, 5), activation)
    rng = np.random.default_rng(0)
    theta = net.init_params(1)
    x = rng.uniform(size=(7, 4))
    y_t = net.forward(torch.from_numpy(theta), torch.from_numpy(x)).numpy()
    y_p = net.forward_params(net.split_params(torch.from_numpy(theta)), torch.from_numpy(x)).numpy()
    y_n = net.forward_numpy(theta, x)
    act = (lambda v: 1 / (1 + np.exp(-v))) if activation == "sigmoid" else np.tanh
    z = x
    for k, (W, b) in enumerate(net.unflatten(theta)):
        z = z @ W.T + b
        if k < 2:
            z = act(z)
    np.testing.assert_allclose(y_t, z, rtol=1e-13, atol=1e-14)
    np.testing.assert_array_equal(y_p, y_t)
    np.testing.assert_allclose(y_n, z, rtol=1e-13, atol=1e-14)
    assert y_t.dtype == np.float64


def test_linear_network_without_hidden_layers():
    net = MLP(3, 2, ())
    theta = net.init_params(0)
    x = np.random.default_rng(1).uniform(size=(4, 3))
    W, b = net.unflatten(theta)[0]
    np.testing.assert_allclose(net.forward_numpy(theta, x), x @ W.T + b, rtol=1e-15)


def test_init_is_deterministic_and_seed_dependent():
    net = MLP()
    a, b, c = net.init_params(7), net.init_params(7), net.init_params(8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    xa = net.init_params(7, method="xavier")
    np.testing.assert_array_equal(xa, net.init_params(7, method="xavier"))
    assert not np.array_equal(xa, a)
    assert np.all(np.isfinite(a)) and a.dtype == np.float64


def test_nguyen_widrow_magnitudes_and_output_layer():
    net = MLP()
    layers = net.unflatten(net.init_params(3))
    # first layer: inputs in [0, 1], sigmoid active range [-4, 4]: |row| = 0.7 S^(1/R) * 4 * 2
    W0, b0 = layers[0]
    np.testing.assert_allclose(np.linalg.norm(W0, axis=1), 0.7 * 10 ** (1 / 5) * 4 * 2, rtol=1e-12)
    # hidden layers fed by sigmoid outputs in [0, 1] (R = 10)
    W1, _ = layers[1]
    np.testing.assert_allclose(np.linalg.norm(W1, axis=1), 0.7 * 10 ** (1 / 10) * 8, rtol=1e-12)
    # the neurons' centres -b/(w.1) ... the net inputs at the box centre are spread over the active range
    s_centre = W0 @ np.full(5, 0.5) + b0
    assert np.all(np.abs(s_centre) <= 4 * 0.7 * 10 ** (1 / 5) + 1e-9)
    # linear output layer: MATLAB's rands fallback, uniform in [-1, 1]
    Wo, bo = layers[-1]
    assert np.all(np.abs(Wo) <= 1) and np.all(np.abs(bo) <= 1)


def test_nguyen_widrow_constant_input_gets_zero_weight():
    rng = np.random.default_rng(0)
    W, b = nguyen_widrow_layer(rng, 4, np.array([[0.0, 1.0], [2.0, 2.0]]), (-2.0, 2.0))
    assert W.shape == (4, 2) and b.shape == (4,)
    assert np.all(W[:, 1] == 0) and np.all(W[:, 0] != 0)


def test_mlp_validation_messages():
    with pytest.raises(ValueError, match=r"hidden\[1\] = 0"):
        MLP(5, 10, (10, 0))
    with pytest.raises(ValueError, match="activation = 'relu'"):
        MLP(activation="relu")
    with pytest.raises(ValueError, match="n_in = 0"):
        MLP(n_in=0)
    with pytest.raises(ValueError, match="method"):
        MLP().init_params(0, method="he")


def test_minmax_scaler_maps_to_unit_interval_and_inverts():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(50, 3)) * [1e4, 1.0, 1e-3] + [4.5e4, 0.0, 2.0]
    sc = MinMaxScaler().fit(X)
    Xn = sc.transform(X)
    np.testing.assert_allclose(Xn.min(axis=0), 0.0, atol=1e-15)
    np.testing.assert_allclose(Xn.max(axis=0), 1.0, rtol=1e-14)
    np.testing.assert_allclose(sc.inverse_transform(Xn), X, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(sc.scale, X.max(0) - X.min(0))
    # rebuilt from stored extremes: identical transform
    sc2 = MinMaxScaler(sc.data_min, sc.data_max)
    np.testing.assert_array_equal(sc2.transform(X), Xn)


def test_minmax_scaler_errors():
    X = np.array([[1.0, 2.0], [3.0, 2.0], [0.0, 2.0]])
    with pytest.raises(ValueError, match="column 1 of X is constant"):
        MinMaxScaler().fit(X)
    with pytest.raises(ValueError, match="non-finite"):
        MinMaxScaler().fit(np.array([[1.0, np.nan], [2.0, 3.0]]))
    with pytest.raises(RuntimeError, match="not fitted"):
        MinMaxScaler().transform(X)
    sc = MinMaxScaler().fit(np.array([[0.0, 1.0], [1.0, 2.0]]))
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        sc.transform(np.zeros((3, 3)))
