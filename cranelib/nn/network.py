"""Feed-forward network of the surrogate (Trinh 2023, Sec. 3.2) and min–max normalization (Eq. 19).

The network maps the ``n_in = 5`` normalized crane inputs to the ``p`` normalized KL coordinates
``eta`` through fully connected hidden layers with a sigmoid (``f(v) = 1 / (1 + exp(-v))``, Eq. 16)
or ``tanh`` activation and a linear output layer. The paper uses four hidden layers of ``p = 10``
neurons (Sec. 4.2): 5-10-10-10-10-10, 500 weights and biases.

The network is *functional*: :class:`MLP` holds only the architecture, and all weights and biases
live in one flat ``float64`` vector ``theta``. ``MLP.forward(theta, x)`` is a pure function of
``theta`` and ``x``, so it can be differentiated with :mod:`torch.func` (``jacrev``, ``jacfwd``,
``vmap``); see :mod:`cranelib.nn.training.gauss_newton` for its ``J^T J`` and
:mod:`cranelib.nn.training.lm` for the Levenberg–Marquardt trainer built on it.

Layout of ``theta``
-------------------
Layer by layer, from the input to the output: first the weight matrix ``W_l`` of shape
``(n_{l+1}, n_l)`` in row-major (C) order, then the bias ``b_l`` of shape ``(n_{l+1},)``. A layer
computes ``z_{l+1} = f(z_l @ W_l.T + b_l)`` (``f`` is the identity for the output layer), so
``W_l[j, i]`` is the paper's ``w_ij^(l)`` and ``b_l[j]`` its ``theta_j^(l)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from .._common.validation import as_2d_finite, as_positive_int

__all__ = ["ACTIVATIONS", "MLP", "MinMaxScaler", "nguyen_widrow_layer"]

#: Supported hidden-layer activations and their integer codes (used in saved surrogate files).
ACTIVATIONS: dict[str, int] = {"sigmoid": 0, "tanh": 1}

# Active input range (where the transfer function is not saturated) and output range, as in
# MATLAB's logsig('active') = [-4, 4] and tansig('active') = [-2, 2].
_ACTIVE_RANGE = {"sigmoid": (-4.0, 4.0), "tanh": (-2.0, 2.0)}
_OUTPUT_RANGE = {"sigmoid": (0.0, 1.0), "tanh": (-1.0, 1.0)}


# ---------------------------------------------------------------------------- initialization
def nguyen_widrow_layer(
    rng: np.random.Generator,
    n_out: int,
    input_range: np.ndarray,
    active_range: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """Nguyen–Widrow weights and biases for one layer, as MATLAB's ``initnw``.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of randomness.
    n_out : int
        Number of neurons of the layer.
    input_range : ndarray, shape (n_in, 2)
        ``[min, max]`` of each input of the layer. Constant inputs (``min == max``) get zero weights.
    active_range : (float, float)
        Active input range of the transfer function, e.g. ``(-4, 4)`` for the sigmoid.

    Returns
    -------
    W : ndarray, shape (n_out, n_in)
    b : ndarray, shape (n_out,)

    Notes
    -----
    Weight rows are random directions (uniform in ``[-1, 1]`` then normalized) of magnitude
    ``0.7 * n_out ** (1 / n_in)``; the biases are spread evenly, ``wMag * linspace(-1, 1, n_out)``
    times the sign of the first weight. Both are then mapped from the reference net-input range
    ``[-1, 1]`` to ``active_range`` and from the reference input range ``[-1, 1]`` to
    ``input_range``, so that the active regions of the neurons tile the input box.
    """
    input_range = np.asarray(input_range, dtype=np.float64)
    n_in_all = input_range.shape[0]
    keep = input_range[:, 1] > input_range[:, 0]
    r = int(keep.sum())
    W = np.zeros((n_out, n_in_all))
    if r == 0:
        return W, np.zeros(n_out)
    pr = input_range[keep]
    w_mag = 0.7 * n_out ** (1.0 / r)
    a = rng.uniform(-1.0, 1.0, size=(n_out, r))
    norms = np.sqrt(np.sum(a * a, axis=1, keepdims=True))
    norms[norms == 0.0] = 1.0
    w = w_mag * a / norms
    if n_out == 1:
        b = np.zeros(1)
    else:
        b = w_mag * np.linspace(-1.0, 1.0, n_out) * np.sign(w[:, 0])
    lo, hi = active_range
    x = 0.5 * (hi - lo)
    y = 0.5 * (hi + lo)
    w = x * w
    b = x * b + y
    xs = 2.0 / (pr[:, 1] - pr[:, 0])
    ys = 1.0 - pr[:, 1] * xs
    b = w @ ys + b
    w = w * xs[None, :]
    W[:, keep] = w
    return W, b


# ------------------------------------------------------------------------------------- MLP
@dataclass(frozen=True)
class MLP:
    """Architecture of a fully connected feed-forward network with a linear output layer.

    Parameters
    ----------
    n_in : int
        Number of inputs (>= 1). Paper: 5 (``EI, m_b, m_c, m_p, l``).
    n_out : int
        Number of outputs (>= 1). Paper: ``p = 10`` KL coordinates.
    hidden : tuple of int
        Widths of the hidden layers (each >= 1; may be empty for a linear model).
        Paper: ``(10, 10, 10, 10)``.
    activation : {"sigmoid", "tanh"}
        Hidden-layer transfer function. Paper: ``"sigmoid"`` (``1 / (1 + exp(-v))``).

    Notes
    -----
    The object holds no weights; they live in a flat vector ``theta`` of length :attr:`n_params`,
    laid out as described in the module docstring. All torch computations use ``float64``.
    """

    n_in: int = 5
    n_out: int = 10
    hidden: tuple[int, ...] = (10, 10, 10, 10)
    activation: str = "sigmoid"

    def __post_init__(self):
        object.__setattr__(self, "n_in", as_positive_int("n_in", self.n_in))
        object.__setattr__(self, "n_out", as_positive_int("n_out", self.n_out))
        try:
            hidden = tuple(self.hidden)
        except TypeError:
            raise ValueError(
                f"hidden = {self.hidden!r} is invalid; allowed: a sequence of integers >= 1"
            ) from None
        hidden = tuple(as_positive_int(f"hidden[{k}]", h) for k, h in enumerate(hidden))
        object.__setattr__(self, "hidden", hidden)
        if self.activation not in ACTIVATIONS:
            raise ValueError(
                f"activation = {self.activation!r} is invalid; allowed: {', '.join(map(repr, ACTIVATIONS))}"
            )

    # ------------------------------------------------------------------ layout
    @property
    def layer_sizes(self) -> tuple[int, ...]:
        """``(n_in, *hidden, n_out)``."""
        return (self.n_in, *self.hidden, self.n_out)

    @property
    def n_layers(self) -> int:
        """Number of weight layers (``len(hidden) + 1``)."""
        return len(self.hidden) + 1

    @property
    def n_params(self) -> int:
        """Total number of weights and biases, the length of ``theta``."""
        s = self.layer_sizes
        return sum(s[i + 1] * (s[i] + 1) for i in range(len(s) - 1))

    def layer_slices(self) -> list[tuple[slice, slice, tuple[int, int]]]:
        """Positions of each layer's weights and biases in ``theta``.

        Returns
        -------
        list of (slice, slice, (int, int))
            For each layer ``l``: the slice of ``W_l`` (row-major), the slice of ``b_l`` and the
            shape ``(n_{l+1}, n_l)`` of ``W_l``.
        """
        out = []
        pos = 0
        s = self.layer_sizes
        for i in range(len(s) - 1):
            n_o, n_i = s[i + 1], s[i]
            ws = slice(pos, pos + n_o * n_i)
            pos += n_o * n_i
            bs = slice(pos, pos + n_o)
            pos += n_o
            out.append((ws, bs, (n_o, n_i)))
        return out

    def unflatten(self, theta):
        """Split a flat parameter vector into per-layer ``(W, b)`` views.

        Parameters
        ----------
        theta : torch.Tensor or ndarray, shape (n_params,)

        Returns
        -------
        list of (W, b)
            ``W`` of shape ``(n_{l+1}, n_l)`` and ``b`` of shape ``(n_{l+1},)``, same type as
            ``theta`` (views, no copy).
        """
        if tuple(theta.shape) != (self.n_params,):
            raise ValueError(
                f"theta must have shape ({self.n_params},) for layer sizes {self.layer_sizes}, "
                f"got shape {tuple(theta.shape)}"
            )
        return [(theta[ws].reshape(shape), theta[bs]) for ws, bs, shape in self.layer_slices()]

    def flatten(self, layers) -> np.ndarray:
        """Inverse of :meth:`unflatten` for numpy arrays: ``[(W, b), ...]`` → ``theta`` (float64)."""
        layers = list(layers)
        if len(layers) != self.n_layers:
            raise ValueError(f"expected {self.n_layers} (W, b) pairs, got {len(layers)}")
        parts = []
        for k, ((W, b), (_, _, shape)) in enumerate(zip(layers, self.layer_slices())):
            W = np.asarray(W, dtype=np.float64)
            b = np.asarray(b, dtype=np.float64)
            if W.shape != shape or b.shape != (shape[0],):
                raise ValueError(
                    f"layer {k}: expected W of shape {shape} and b of shape ({shape[0]},), "
                    f"got {W.shape} and {b.shape}"
                )
            parts += [W.ravel(), b]
        return np.concatenate(parts)

    # ------------------------------------------------------------------ evaluation
    def _act_torch(self, v):
        return torch.sigmoid(v) if self.activation == "sigmoid" else torch.tanh(v)

    def forward(self, theta: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """Network output, a pure function of ``theta`` (usable with :mod:`torch.func`).

        Parameters
        ----------
        theta : torch.Tensor, shape (n_params,)
            Flat float64 parameter vector.
        x : torch.Tensor, shape (n, n_in) or (n_in,)
            (Normalized) inputs.

        Returns
        -------
        torch.Tensor, shape (n, n_out) or (n_out,)
        """
        z = x
        layers = self.unflatten(theta)
        last = len(layers) - 1
        for k, (W, b) in enumerate(layers):
            z = z @ W.T + b
            if k < last:
                z = self._act_torch(z)
        return z

    __call__ = forward

    def split_params(self, theta) -> tuple:
        """``(W_0, b_0, W_1, b_1, ...)`` as separate contiguous tensors/arrays (copies).

        Use with :meth:`forward_params`: differentiating with respect to separate leaf tensors
        avoids the scatter of slice gradients into a full-length vector, which makes
        ``torch.func.jacrev`` much faster than on the flat ``theta``.
        """
        out = []
        for W, b in self.unflatten(theta):
            if isinstance(W, torch.Tensor):
                out += [W.contiguous().clone(), b.contiguous().clone()]
            else:
                out += [np.ascontiguousarray(W).copy(), np.ascontiguousarray(b).copy()]
        return tuple(out)

    def forward_params(self, params, x: torch.Tensor) -> torch.Tensor:
        """Network output from per-layer parameters ``(W_0, b_0, W_1, b_1, ...)``.

        Same result as :meth:`forward`; a pure function of ``params`` for :mod:`torch.func`.
        """
        if len(params) != 2 * self.n_layers:
            raise ValueError(f"params must hold {2 * self.n_layers} tensors (W, b per layer), got {len(params)}")
        z = x
        last = self.n_layers - 1
        for k in range(self.n_layers):
            z = z @ params[2 * k].T + params[2 * k + 1]
            if k < last:
                z = self._act_torch(z)
        return z

    def forward_numpy(self, theta: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Same as :meth:`forward` in numpy float64 (no autograd)."""
        z = np.asarray(x, dtype=np.float64)
        layers = self.unflatten(np.asarray(theta, dtype=np.float64))
        last = len(layers) - 1
        for k, (W, b) in enumerate(layers):
            z = z @ W.T + b
            if k < last:
                z = _act_numpy(self.activation, z)
        return z

    def init_params(self, seed=None, method: str = "nguyen-widrow", input_range=(0.0, 1.0)) -> np.ndarray:
        """Deterministic initial parameters.

        Parameters
        ----------
        seed : int, numpy.random.Generator or None
            Seed of :func:`numpy.random.default_rng` (or a generator). The same seed gives
            bit-identical parameters.
        method : {"nguyen-widrow", "xavier"}
            ``"nguyen-widrow"`` (default, as MATLAB's ``initnw`` used by ``feedforwardnet``):
            hidden layers by :func:`nguyen_widrow_layer` with the activation's active range
            (``[-4, 4]`` sigmoid, ``[-2, 2]`` tanh), first layer assuming inputs in
            ``input_range`` and later layers inputs in the activation's output range; the linear
            output layer, whose active range is infinite, gets weights and biases uniform in
            ``[-1, 1]`` (MATLAB's ``rands`` fallback). ``"xavier"``: Glorot-uniform weights,
            ``U(-a, a)`` with ``a = sqrt(6 / (n_in + n_out))`` (times 4 for the sigmoid), zero biases.
        input_range : (float, float) or array of shape (n_in, 2)
            Range of the network inputs, ``[0, 1]`` after :class:`MinMaxScaler`.

        Returns
        -------
        ndarray, shape (n_params,)
        """
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        if method not in ("nguyen-widrow", "xavier"):
            raise ValueError(f"method = {method!r} is invalid; allowed: 'nguyen-widrow', 'xavier'")
        ir = np.asarray(input_range, dtype=np.float64)
        if ir.shape == (2,):
            ir = np.tile(ir, (self.n_in, 1))
        if ir.shape != (self.n_in, 2) or not np.all(np.isfinite(ir)) or np.any(ir[:, 1] < ir[:, 0]):
            raise ValueError(
                f"input_range = {input_range!r} is invalid; allowed: finite (min, max) with min <= max, "
                f"one pair or shape ({self.n_in}, 2)"
            )
        layers = []
        s = self.layer_sizes
        for k in range(len(s) - 1):
            n_o, n_i = s[k + 1], s[k]
            is_output = k == len(s) - 2
            if method == "xavier":
                a = math.sqrt(6.0 / (n_i + n_o)) * (4.0 if self.activation == "sigmoid" and not is_output else 1.0)
                W = rng.uniform(-a, a, size=(n_o, n_i))
                b = np.zeros(n_o)
            elif is_output:
                W = rng.uniform(-1.0, 1.0, size=(n_o, n_i))
                b = rng.uniform(-1.0, 1.0, size=n_o)
            else:
                rng_in = ir if k == 0 else np.tile(_OUTPUT_RANGE[self.activation], (n_i, 1))
                W, b = nguyen_widrow_layer(rng, n_o, rng_in, _ACTIVE_RANGE[self.activation])
            layers.append((W, b))
        return self.flatten(layers)


def _act_numpy(activation: str, v: np.ndarray) -> np.ndarray:
    if activation == "sigmoid":
        # 1 / (1 + exp(-v)) without overflow warnings for very negative v
        out = np.exp(-np.abs(v))
        return np.where(v >= 0, 1.0 / (1.0 + out), out / (1.0 + out))
    return np.tanh(v)


# ------------------------------------------------------------------------------- scaler
class MinMaxScaler:
    """Column-wise min–max normalization to ``[0, 1]`` (Eq. 19), ``x' = (x - x_min) / (x_max - x_min)``.

    Parameters
    ----------
    data_min, data_max : array_like, shape (n_features,), optional
        Known extremes (e.g. read from a file). Usually the scaler is created with :meth:`fit`.

    Notes
    -----
    A constant column (``x_max == x_min``) makes Eq. 19 undefined; :meth:`fit` raises a
    :class:`ValueError` naming the column. Data outside the fitted range map outside ``[0, 1]``
    (no clipping), which keeps the transform affine and exactly invertible.
    """

    def __init__(self, data_min=None, data_max=None):
        if (data_min is None) != (data_max is None):
            raise ValueError("data_min and data_max must be given together")
        self.data_min = None
        self.data_max = None
        if data_min is not None:
            lo = np.asarray(data_min, dtype=np.float64)
            hi = np.asarray(data_max, dtype=np.float64)
            if lo.ndim != 1 or hi.shape != lo.shape or lo.size == 0:
                raise ValueError(f"data_min and data_max must be 1-D of equal length, got {lo.shape}, {hi.shape}")
            if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
                raise ValueError("data_min and data_max must be finite")
            self._check_range(lo, hi, "data")
            self.data_min, self.data_max = lo.copy(), hi.copy()

    @staticmethod
    def _check_range(lo, hi, name):
        bad = np.flatnonzero(~(hi > lo))
        if bad.size:
            j = int(bad[0])
            raise ValueError(
                f"column {j} of {name} is constant or inverted (min = {lo[j]!r}, max = {hi[j]!r}); "
                "min-max normalization (Eq. 19) needs max > min in every column: drop constant columns"
            )

    def fit(self, X, name: str = "X") -> "MinMaxScaler":
        """Record the column minima and maxima of ``X`` (shape ``(n, n_features)``, finite)."""
        X = as_2d_finite(name, X)
        lo, hi = X.min(axis=0), X.max(axis=0)
        self._check_range(lo, hi, name)
        self.data_min, self.data_max = lo, hi
        return self

    @property
    def n_features(self) -> int:
        self._check_fitted()
        return self.data_min.shape[0]

    @property
    def scale(self) -> np.ndarray:
        """``data_max - data_min``."""
        self._check_fitted()
        return self.data_max - self.data_min

    def _check_fitted(self):
        if self.data_min is None:
            raise RuntimeError("MinMaxScaler is not fitted; call fit(X) first")

    def _check_cols(self, X, name):
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_features:
            raise ValueError(f"{name} must have shape (n, {self.n_features}), got {X.shape}")
        return X

    def transform(self, X, name: str = "X") -> np.ndarray:
        """Map ``X`` to ``(X - data_min) / (data_max - data_min)``."""
        X = self._check_cols(X, name)
        return (X - self.data_min) / (self.data_max - self.data_min)

    def fit_transform(self, X, name: str = "X") -> np.ndarray:
        return self.fit(X, name).transform(X, name)

    def inverse_transform(self, Xn, name: str = "X") -> np.ndarray:
        """Map normalized data back: ``Xn * (data_max - data_min) + data_min``."""
        Xn = self._check_cols(Xn, name)
        return Xn * (self.data_max - self.data_min) + self.data_min

    def __repr__(self):
        if self.data_min is None:
            return "MinMaxScaler(unfitted)"
        return f"MinMaxScaler(n_features={self.n_features})"
