"""Training of the surrogate network: Levenberg–Marquardt (MATLAB ``trainlm``) and Adam.

The paper trains its network with MATLAB's ``trainlm`` (Sec. 3.2, Eq. 18),

    w_{k+1} = w_k - (J^T J + mu I)^{-1} J^T e,

with the default ``trainlm`` settings and early stopping on a validation set (Sec. 4.2, Fig. 7a).
:func:`train_lm` reproduces that algorithm; :func:`train_adam` is a first-order baseline with the
same stopping and best-validation logic.

Conventions
-----------
* The residual vector ``e`` stacks ``net(theta, X) - Y`` over all samples and outputs
  (length ``N * n_out``, sample-major). ``J`` is its Jacobian with respect to the flat parameter
  vector ``theta`` (shape ``(N * n_out, n_params)``).
* **MSE** is ``SSE / (N * n_out)``, the mean over all samples *and* outputs of the squared error
  on the targets as given. In :class:`cranelib.surrogate.Surrogate` the targets are the min–max
  normalized KL coordinates (Eq. 19), so ``train_mse`` / ``val_mse`` / ``test_mse`` are on
  normalized targets. MATLAB by default reports the performance after reversing its output
  normalization; pass ``target_scale = data_max - data_min`` to also record that
  (``*_mse_orig``, in the units of ``eta``), as the surrogate does.
* The gradient whose norm is compared with ``min_grad`` is ``g = J^T e``, the gradient of
  ``SSE / 2``.
* ``J^T J`` and ``J^T e`` are by default computed layer-wise without forming ``J``
  (``jacobian="layerwise"``, exact; about 6-9 ms per evaluation for the paper's 500-parameter
  net on 760 x 10 targets, 2 threads on an idle machine); ``jacobian="jacrev"`` forms ``J``
  (7600 x 500) with :mod:`torch.func` (``vmap`` of ``jacrev``, about 8 ms) and multiplies
  ``J.T @ J`` (about 30 ms more). Both agree to
  rounding (see ``tests/test_lm.py``).
"""

from __future__ import annotations

import math
import os
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import torch
from torch.func import jacfwd, jacrev, vmap

from .nn import MLP, _as_2d_finite, _as_positive_int

__all__ = [
    "TrainResult",
    "train_lm",
    "train_adam",
    "jacobian",
    "gauss_newton",
    "STOP_REASONS",
]

#: Possible values of :attr:`TrainResult.stop_reason`, with MATLAB's wording.
STOP_REASONS: dict[str, str] = {
    "goal": "Performance goal met.",
    "mu_max": "Maximum MU reached.",
    "min_grad": "Minimum gradient reached.",
    "epochs": "Maximum epoch reached.",
    "time": "Maximum time elapsed.",
    "validation": "Validation stop.",
}

#: Lower bound on mu after a successful step (as MATLAB's trainlm).
MU_MIN = 1e-20


# ----------------------------------------------------------------------------- result
@dataclass
class TrainResult:
    """Outcome and record of a training run.

    Attributes
    ----------
    theta : ndarray, shape (n_params,)
        Parameters of the best epoch: the epoch with the lowest validation MSE when a validation
        set was given, otherwise the last epoch. This is what the trainers return as "the network".
    theta_final : ndarray, shape (n_params,)
        Parameters at the last epoch.
    best_epoch : int
        Epoch of :attr:`theta` (0 = initial parameters).
    epochs : int
        Number of epochs run; histories have ``epochs + 1`` entries (entry 0 = initial).
    stop_reason : str
        One of the keys of :data:`STOP_REASONS`.
    train_mse, val_mse, test_mse : ndarray or None
        MSE per epoch (see the module docstring); ``None`` for a set that was not given.
    grad_norm : ndarray
        ``||J^T e||`` (LM) or the equivalent ``||grad(SSE/2)||`` (Adam) at each epoch's parameters.
    mu : ndarray or None
        LM only: ``mu[0]`` the initial damping, ``mu[k]`` the value after epoch ``k``.
    n_rejected : ndarray of int or None
        LM only: number of rejected trial steps (``mu <- mu * mu_inc``) in epoch ``k``
        (``n_rejected[0] = 0``).
    accepted : ndarray of bool or None
        LM only: whether epoch ``k`` found a step that lowered the training SSE.
    wall_time_s : float
        Wall-clock time of the whole call.
    method : str
        ``"lm"`` or ``"adam"``.
    theta_history : ndarray or None
        Parameters at every epoch, shape ``(epochs + 1, n_params)``, if ``record_params=True``.
    train_mse_orig, val_mse_orig, test_mse_orig : ndarray or None
        If ``target_scale`` was given: the MSE of ``(net - Y) * target_scale`` per epoch, i.e. in
        the original units of min–max normalized targets (``target_scale = data_max - data_min``).
    options : dict
        The hyper-parameters used.
    """

    theta: np.ndarray
    theta_final: np.ndarray
    best_epoch: int
    epochs: int
    stop_reason: str
    train_mse: np.ndarray
    val_mse: np.ndarray | None
    test_mse: np.ndarray | None
    grad_norm: np.ndarray
    wall_time_s: float
    method: str
    mu: np.ndarray | None = None
    n_rejected: np.ndarray | None = None
    accepted: np.ndarray | None = None
    theta_history: np.ndarray | None = None
    train_mse_orig: np.ndarray | None = None
    val_mse_orig: np.ndarray | None = None
    test_mse_orig: np.ndarray | None = None
    options: dict = field(default_factory=dict)

    @property
    def stop_message(self) -> str:
        """MATLAB-style description of :attr:`stop_reason`."""
        return STOP_REASONS[self.stop_reason]

    @property
    def history(self) -> dict[str, np.ndarray]:
        """Per-epoch records as a dict (only those that exist): ``epoch``, ``train_mse``,
        ``val_mse``, ``test_mse``, ``grad_norm``, ``mu``, ``n_rejected``, ``*_mse_orig``."""
        out = {"epoch": np.arange(self.epochs + 1), "train_mse": self.train_mse, "grad_norm": self.grad_norm}
        for name in ("val_mse", "test_mse", "mu", "n_rejected", "train_mse_orig", "val_mse_orig", "test_mse_orig"):
            v = getattr(self, name)
            if v is not None:
                out[name] = v
        return out

    def __repr__(self):
        best = f"val_mse={self.val_mse[self.best_epoch]:.3e}, " if self.val_mse is not None else ""
        return (
            f"TrainResult(method={self.method!r}, epochs={self.epochs}, best_epoch={self.best_epoch}, "
            f"stop_reason={self.stop_reason!r}, train_mse={self.train_mse[self.best_epoch]:.3e}, {best}"
            f"wall_time_s={self.wall_time_s:.3f})"
        )


# ----------------------------------------------------------------------- Jacobian, J^T J
def jacobian(net: MLP, theta, X, method: str = "jacrev") -> torch.Tensor:
    """Jacobian of the residual vector (= of the stacked network outputs) w.r.t. ``theta``.

    Parameters
    ----------
    net : MLP
    theta : torch.Tensor or ndarray, shape (n_params,)
    X : torch.Tensor or ndarray, shape (N, n_in)
    method : {"jacrev", "jacfwd"}
        ``"jacrev"`` (default): one ``torch.func.vmap`` over samples of the per-sample
        reverse-mode Jacobian (``n_out`` vector-Jacobian products per sample, batched), taken
        with respect to the per-layer tensors of :meth:`MLP.split_params` and concatenated
        (about 8 ms for the paper's net on 760 samples; 10x slower with respect to the flat
        vector); ``"jacfwd"``: forward mode over the whole batch with respect to the flat
        ``theta`` (``n_params`` batched Jacobian-vector products, slower).

    Returns
    -------
    torch.Tensor, shape (N * n_out, n_params)
        Row ``i * n_out + k`` is ``d net(theta, X)[i, k] / d theta``.
    """
    theta = torch.as_tensor(theta, dtype=torch.float64)
    X = torch.as_tensor(X, dtype=torch.float64)
    N = X.shape[0]
    if method == "jacrev":
        Js = vmap(jacrev(net.forward_params), in_dims=(None, 0))(net.split_params(theta), X)
        # per layer: (N, n_out, n_{l+1}, n_l) and (N, n_out, n_{l+1}); row-major = theta layout
        return torch.cat([j.reshape(N * net.n_out, -1) for j in Js], dim=1)
    if method == "jacfwd":
        with warnings.catch_warnings():  # torch's forward-AD set-up calls the deprecated torch.jit.script
            warnings.filterwarnings("ignore", message=".*torch.jit.script.*", category=DeprecationWarning)
            J = jacfwd(lambda th: net.forward(th, X))(theta)
        return J.reshape(N * net.n_out, net.n_params)
    raise ValueError(f"method = {method!r} is invalid; allowed: 'jacrev', 'jacfwd'")


class _LayerwiseGN:
    """``J^T J`` and ``J^T e`` of an :class:`MLP` without forming ``J``.

    For layer ``l`` with input ``z_l`` (augmented with a 1 for the bias) and pre-activation
    ``s_l``, ``J[(i,k), (l,a,b)] = delta_l[i,k,a] * z_l[i,b]`` with
    ``delta_l[i,k,a] = d y_ik / d s_l[i,a]``. Hence the ``(l, m)`` block of ``J^T J`` is
    ``sum_i D_i[a,c] z_l[i,b] z_m[i,d]`` with ``D_i = delta_l[i]^T delta_m[i]``: one GEMM with
    inner dimension ``N`` (samples) instead of ``N * n_out`` (residuals), i.e. ``n_out`` times
    fewer flops than ``J.T @ J`` (about 0.3 GFLOP instead of 3.8 for the paper's net on 760
    samples). Results equal ``J.T @ J`` and ``J.T @ e`` up to rounding (tested against
    :func:`jacobian`).
    """

    def __init__(self, net: MLP):
        self.net = net
        sizes = net.layer_sizes
        # permutation from the "augmented" order (l, a, b~) with b~ = n_l meaning the bias, to
        # the flat theta layout (W_l row-major, then b_l)
        perm = []
        for (ws, bs, (n_o, n_i)) in net.layer_slices():
            for a in range(n_o):
                perm.extend(range(ws.start + a * n_i, ws.start + (a + 1) * n_i))
                perm.append(bs.start + a)
        perm = np.asarray(perm)
        inv = np.empty_like(perm)
        inv[perm] = np.arange(perm.size)
        self.inv_perm = torch.as_tensor(inv)  # theta index -> augmented index
        self.offsets = np.cumsum([0] + [sizes[i + 1] * (sizes[i] + 1) for i in range(len(sizes) - 1)])
        self.sigmoid = net.activation == "sigmoid"
        widths = sizes[1:]
        self.unit_starts = np.cumsum([0] + list(widths))
        groups: dict[tuple, list] = {}
        for l in range(len(widths) - 1):  # the (output, output) block is a Kronecker product
            for mm in range(l, len(widths)):
                key = (widths[l], sizes[l] + 1, widths[mm], sizes[mm] + 1)
                groups.setdefault(key, []).append((l, mm))
        self.groups = list(groups.items())

    def __call__(self, theta: torch.Tensor, X: torch.Tensor, Y: torch.Tensor, permute: bool = True):
        """Return ``(JtJ, Jte, e)`` at ``theta`` for the residual ``net(theta, X) - Y``.

        With ``permute=False`` ``JtJ`` and ``Jte`` are in the internal "augmented" parameter
        order (per layer and neuron: weights then bias); ``x_theta = x_aug[self.inv_perm]``.
        """
        net = self.net
        layers = net.unflatten(theta)
        N = X.shape[0]
        ones = torch.ones((1, N), dtype=X.dtype)
        zs = []  # augmented inputs of each layer, transposed: (n_l + 1, N), samples innermost
        dact = []  # activation derivatives f'(s_l) of the hidden layers
        z = X
        last = len(layers) - 1
        for k, (W, b) in enumerate(layers):
            zs.append(torch.cat([z.T, ones], dim=0))
            s = z @ W.T + b  # same operations as MLP.forward: bit-identical residuals
            if k < last:
                if self.sigmoid:
                    z = torch.sigmoid(s)
                    dact.append(z * (1.0 - z))
                else:
                    z = torch.tanh(s)
                    dact.append(1.0 - z * z)
            else:
                z = s
        e = (z - Y).reshape(-1)
        m = net.n_out
        # deltas[l]: (N, m, n_{l+1}); output layer: identity
        deltas = [None] * len(layers)
        deltas[last] = torch.eye(m, dtype=X.dtype).expand(N, m, m)
        for k in range(last - 1, -1, -1):
            W_next = layers[k + 1][0]
            d = deltas[k + 1].reshape(N * m, -1) @ W_next
            deltas[k] = d.reshape(N, m, -1) * dact[k][:, None, :]
        E = e.reshape(N, m)
        P = net.n_params
        off = self.offsets
        # transposed deltas (N, n_{l+1}, m), contiguous for fast batched GEMMs
        dT = [d.transpose(1, 2).contiguous() for d in deltas[:last]]
        g = torch.empty(P, dtype=X.dtype)
        for l in range(len(layers)):
            eps_l = torch.bmm(dT[l], E[:, :, None])[:, :, 0] if l < last else E  # backpropagated errors
            g[off[l]:off[l + 1]] = (eps_l.T @ zs[l].T).reshape(-1)
        # upper blocks of G; G = Gu + Gu^T with halved diagonal blocks (exactly symmetric)
        Gu = torch.zeros((P, P), dtype=X.dtype)
        zo = zs[last]
        Gu[off[last]:, off[last]:] = torch.kron(torch.eye(m, dtype=X.dtype), 0.5 * (zo @ zo.T))
        for (A, B, C, Dd), pairs in self.groups:
            n = len(pairs)
            Dst = torch.empty((n, N, A, C), dtype=X.dtype)
            for j, (l, mm) in enumerate(pairs):
                if mm == last:  # D_i[a, k] = delta_l[i, k, a]
                    Dst[j].copy_(dT[l])
                else:
                    torch.bmm(dT[l], deltas[mm], out=Dst[j])
            Zl = torch.stack([zs[l] for l, _ in pairs])
            Zm = Zl if all(l == mm for l, mm in pairs) else torch.stack([zs[mm] for _, mm in pairs])
            Yst = Zl[:, :, None, :] * Zm[:, None, :, :]  # (n, B, Dd, N): samples innermost (vectorized)
            R = torch.bmm(Dst.view(n, N, A * C).transpose(1, 2), Yst.view(n, B * Dd, N).transpose(1, 2))
            blks = R.view(n, A, C, B, Dd).permute(0, 1, 3, 2, 4).reshape(n, A * B, C * Dd)
            for j, (l, mm) in enumerate(pairs):
                blk = blks[j] if mm != l else 0.5 * blks[j]
                Gu[off[l]:off[l + 1], off[mm]:off[mm + 1]] = blk
        G = Gu + Gu.T
        if not permute:
            return G, g, e
        ip = self.inv_perm
        return G[ip][:, ip], g[ip], e


def gauss_newton(net: MLP, theta, X, Y, method: str = "layerwise"):
    """``(J^T J, J^T e, e)`` for the residual ``e = net(theta, X) - Y``.

    Parameters
    ----------
    net : MLP
    theta : array_like, shape (n_params,)
    X : array_like, shape (N, n_in)
    Y : array_like, shape (N, n_out)
    method : {"layerwise", "jacrev", "jacfwd"}
        ``"layerwise"`` (default, fastest): exploits the layer structure, never forms ``J``
        (see :class:`_LayerwiseGN`); ``"jacrev"`` / ``"jacfwd"``: forms ``J`` with
        :func:`jacobian` (:mod:`torch.func`) and multiplies ``J.T @ J``.

    Returns
    -------
    JtJ : torch.Tensor, shape (n_params, n_params)
    Jte : torch.Tensor, shape (n_params,)
    e : torch.Tensor, shape (N * n_out,)
    """
    theta = torch.as_tensor(theta, dtype=torch.float64)
    X = torch.as_tensor(X, dtype=torch.float64)
    Y = torch.as_tensor(Y, dtype=torch.float64)
    return _gn_function(net, method)(theta, X, Y)


def _gn_function(net: MLP, method: str):
    if method == "layerwise":
        return _LayerwiseGN(net)
    if method in ("jacrev", "jacfwd"):

        def f(theta, X, Y):
            with torch.no_grad():
                e = (net.forward(theta, X) - Y).reshape(-1)
            J = jacobian(net, theta, X, method)
            return J.T @ J, J.T @ e, e

        return f
    raise ValueError(f"jacobian = {method!r} is invalid; allowed: 'layerwise', 'jacrev', 'jacfwd'")


# ---------------------------------------------------------------------------- helpers
#: With ``num_threads="auto"``, problems with fewer Jacobian entries (N * n_out * n_params) than
#: this train on one thread: their BLAS calls are too small to gain from a second thread.
AUTO_THREADS_MIN_SIZE = 1_000_000


def _resolve_threads(num_threads, net: MLP, n_rows: int):
    """Number of torch threads for a training call (None: leave the setting alone).

    ``"auto"``: 2 threads (at most the current setting and the CPUs available) for problems with
    at least :data:`AUTO_THREADS_MIN_SIZE` Jacobian entries *and* an idle machine (1-minute load
    average below ``n_cpu - 1.5``, i.e. 0.5 on 2 CPUs), else 1. On a busy machine every
    multi-threaded BLAS call can wait a scheduler time slice for its partner thread: the paper's
    problem measured 10.6 ms/epoch on 2 idle threads, 15-18 ms on 1, but 100-250 ms on 2 threads
    of a 2-core machine shared with other jobs.
    """
    if num_threads is None:
        return None
    if isinstance(num_threads, str):
        if num_threads != "auto":
            raise ValueError(f"num_threads = {num_threads!r} is invalid; allowed: 'auto', None or an integer >= 1")
        if n_rows * net.n_out * net.n_params < AUTO_THREADS_MIN_SIZE:
            return 1
        try:
            n_cpu = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):
            n_cpu = os.cpu_count() or 1
        n = max(1, min(2, torch.get_num_threads(), n_cpu))
        try:
            load = os.getloadavg()[0]
        except (AttributeError, OSError):
            load = 0.0
        return n if load < n_cpu - n + 0.5 else 1
    return _as_positive_int("num_threads", num_threads)


@contextmanager
def _torch_threads(n):
    if n is None:
        yield
        return
    old = torch.get_num_threads()
    if n != old:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        if n != old:
            torch.set_num_threads(old)


def _prep_data(net: MLP, X_train, Y_train, X_val, Y_val, X_test, Y_test):
    out = []
    for tag, X, Y, required in (
        ("train", X_train, Y_train, True),
        ("val", X_val, Y_val, False),
        ("test", X_test, Y_test, False),
    ):
        if X is None and Y is None and not required:
            out.append(None)
            continue
        if X is None or Y is None:
            raise ValueError(f"X_{tag} and Y_{tag} must be given together (got one of them as None)")
        Xa = _as_2d_finite(f"X_{tag}", X, net.n_in)
        Ya = _as_2d_finite(f"Y_{tag}", Y, net.n_out)
        if Xa.shape[0] != Ya.shape[0]:
            raise ValueError(
                f"X_{tag} and Y_{tag} must have the same number of rows, got {Xa.shape[0]} and {Ya.shape[0]}"
            )
        out.append((torch.from_numpy(np.ascontiguousarray(Xa)), torch.from_numpy(np.ascontiguousarray(Ya))))
    return out


def _prep_theta(net: MLP, theta0, seed) -> torch.Tensor:
    if theta0 is None:
        theta0 = net.init_params(seed)
    try:
        th = np.array(theta0, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"theta0 must be an array of {net.n_params} real numbers") from None
    if th.shape != (net.n_params,):
        raise ValueError(
            f"theta0 must have shape ({net.n_params},) for layer sizes {net.layer_sizes}, "
            f"got shape {np.shape(theta0)}"
        )
    if not np.all(np.isfinite(th)):
        raise ValueError("theta0 contains non-finite values")
    return torch.from_numpy(th)


def _check_real(name, value, lo=None, hi=None, lo_open=False, hi_open=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is invalid; it must be a real number") from None
    ok = not math.isnan(v)
    if lo is not None:
        ok = ok and (v > lo if lo_open else v >= lo)
    if hi is not None:
        ok = ok and (v < hi if hi_open else v <= hi)
    if not ok:
        lo_s = "" if lo is None else f"{lo} {'<' if lo_open else '<='} "
        hi_s = "" if hi is None else f" {'<' if hi_open else '<='} {hi}"
        raise ValueError(f"{name} = {value!r} is invalid; allowed range: {lo_s}{name}{hi_s}")
    return v


def _mse(net, theta, data, scale=None):
    """MSE of ``net(theta, X) - Y``, and of the residual times ``scale`` (or None)."""
    if data is None:
        return None, None
    X, Y = data
    r = net.forward(theta, X) - Y
    orig = None if scale is None else float(torch.mean((r * scale) ** 2))
    return float(torch.mean(r * r)), orig


def _prep_scale(net, target_scale):
    if target_scale is None:
        return None
    sc = np.asarray(target_scale, dtype=np.float64)
    if sc.shape != (net.n_out,) or not np.all(np.isfinite(sc)) or not np.all(sc > 0):
        raise ValueError(
            f"target_scale must be {net.n_out} finite positive numbers (data_max - data_min of the targets), "
            f"got {target_scale!r}"
        )
    return torch.from_numpy(sc.copy())


class _Tracker:
    """Per-epoch histories and the best-validation bookkeeping shared by both trainers."""

    def __init__(self, net, theta, train, val, test, record_params, scale=None):
        self.net, self.train, self.val, self.test = net, train, val, test
        self.scale = scale
        self.train_mse, self.val_mse, self.test_mse, self.grad = [], [], [], []
        self.orig = ([], [], [])
        self.record = [] if record_params else None
        self.best_vperf = math.inf
        self.best_epoch = 0
        self.best_theta = theta.clone()
        self.val_fail = 0

    def log(self, epoch, theta, train_mse, grad_norm):
        """Record epoch ``epoch`` at ``theta``; update best-validation state."""
        with torch.no_grad():
            v, v_o = _mse(self.net, theta, self.val, self.scale)
            t, t_o = _mse(self.net, theta, self.test, self.scale)
            if self.scale is not None:
                tr_o = _mse(self.net, theta, self.train, self.scale)[1]
                for lst, val in zip(self.orig, (tr_o, v_o, t_o)):
                    lst.append(val)
        self.train_mse.append(train_mse)
        self.grad.append(grad_norm)
        self.val_mse.append(v)
        self.test_mse.append(t)
        if self.record is not None:
            self.record.append(theta.detach().numpy().copy())
        if self.val is None:
            self.best_epoch, self.best_theta = epoch, theta.detach().clone()
        elif v < self.best_vperf:
            self.best_vperf, self.best_epoch, self.best_theta = v, epoch, theta.detach().clone()
            self.val_fail = 0
        elif epoch > 0:
            self.val_fail += 1

    def result(self, theta_final, epochs, reason, t0, method, options, **extra):
        arr = lambda lst: None if not lst or lst[0] is None else np.asarray(lst, dtype=np.float64)
        return TrainResult(
            theta=self.best_theta.numpy().copy(),
            theta_final=theta_final.detach().numpy().copy(),
            best_epoch=int(self.best_epoch),
            epochs=int(epochs),
            stop_reason=reason,
            train_mse=np.asarray(self.train_mse, dtype=np.float64),
            val_mse=arr(self.val_mse),
            test_mse=arr(self.test_mse),
            grad_norm=np.asarray(self.grad, dtype=np.float64),
            wall_time_s=time.perf_counter() - t0,
            method=method,
            theta_history=None if self.record is None else np.stack(self.record),
            train_mse_orig=arr(self.orig[0]),
            val_mse_orig=arr(self.orig[1]),
            test_mse_orig=arr(self.orig[2]),
            options=options,
            **extra,
        )


# ---------------------------------------------------------------------------------- LM
def train_lm(
    net: MLP,
    X_train,
    Y_train,
    X_val=None,
    Y_val=None,
    X_test=None,
    Y_test=None,
    *,
    theta0=None,
    seed=0,
    mu: float = 1e-3,
    mu_dec: float = 0.1,
    mu_inc: float = 10.0,
    mu_max: float = 1e10,
    epochs: int = 1000,
    min_grad: float = 1e-7,
    max_fail: int = 6,
    goal: float = 0.0,
    max_time: float = math.inf,
    jacobian: str = "layerwise",
    record_params: bool = False,
    target_scale=None,
    num_threads: int | str | None = 1,
    verbose: bool = False,
) -> TrainResult:
    """Levenberg–Marquardt training with early stopping, as MATLAB's ``trainlm``.

    Parameters
    ----------
    net : MLP
        Architecture.
    X_train, Y_train : array_like, shapes (N, n_in), (N, n_out)
        Training inputs and targets (normally min–max normalized). Finite.
    X_val, Y_val : array_like, optional
        Validation set for early stopping; without it, training stops on the other criteria and
        the last epoch is returned.
    X_test, Y_test : array_like, optional
        Test set, only monitored (recorded in :attr:`TrainResult.test_mse`).
    theta0 : array_like, shape (n_params,), optional
        Initial parameters; default ``net.init_params(seed)`` (Nguyen–Widrow).
    seed : int or None
        Seed of the initialization when ``theta0`` is None.
    mu : float
        Initial damping (> 0). MATLAB default 1e-3.
    mu_dec : float
        Factor applied to ``mu`` after an accepted step (0 < mu_dec < 1). Default 0.1.
    mu_inc : float
        Factor applied to ``mu`` after a rejected trial step (> 1). Default 10.
    mu_max : float
        Training stops when ``mu > mu_max`` (> mu). Default 1e10.
    epochs : int
        Maximum number of epochs (>= 0). Default 1000.
    min_grad : float
        Stop when ``||J^T e|| < min_grad`` (>= 0). Default 1e-7.
    max_fail : int
        Stop after ``max_fail`` consecutive epochs without a new best validation MSE (>= 1).
        Default 6.
    goal : float
        Stop when the training MSE is ``<= goal`` (>= 0). Default 0.
    max_time : float
        Stop after this many seconds (> 0). Default: no limit.
    jacobian : {"layerwise", "jacrev", "jacfwd"}
        How ``J^T J`` and ``J^T e`` are computed, see :func:`gauss_newton`. All are exact; the
        default ``"layerwise"`` is about 6x faster than forming ``J`` with :mod:`torch.func`
        and multiplying.
    record_params : bool
        Keep the parameters of every epoch in :attr:`TrainResult.theta_history`.
    target_scale : array_like, shape (n_out,), optional
        Positive per-output factors; if given, the MSE of the residual times these factors is
        also recorded (``*_mse_orig``): with ``target_scale = data_max - data_min`` of min–max
        normalized targets this is the MSE in the targets' original units. Training itself always
        minimizes the SSE of the targets as given.
    num_threads : int, "auto" or None
        Torch intra-op threads during the call (restored afterwards); None leaves them as is.
        Default 1: the same seed then gives bit-identical weights on any load, because with two
        threads BLAS orders its floating-point sums differently (the trajectories differ at the
        1e-8 level after a few epochs and then diverge). ``"auto"``: 2 threads for large problems
        (``N * n_out * n_params >= 1e6``; the paper's is 3.8e6) on an idle machine, else 1 (see
        :func:`_resolve_threads`): faster, reproducible only per thread count. The number used is
        in ``options["num_threads"]``.
    verbose : bool
        Print one line per epoch.

    Returns
    -------
    TrainResult
        ``theta`` holds the parameters of the best validation epoch.

    Notes
    -----
    Each epoch, with ``G = J^T J`` and ``g = J^T e`` at the current parameters: solve
    ``(G + mu I) delta = -g`` (Cholesky; if it fails, an LU solve; a non-finite step counts as a
    rejection) and accept ``theta + delta`` if the training SSE decreases, then
    ``mu <- max(mu * mu_dec, 1e-20)``; otherwise ``mu <- mu * mu_inc`` and retry while
    ``mu <= mu_max``. Stopping criteria are checked at the start of each epoch in MATLAB's order:
    goal, ``mu > mu_max``, ``||g|| < min_grad``, ``epochs``, ``max_time``, validation failures.
    A validation failure is an epoch whose validation MSE is not strictly below the best so far;
    hence after a validation stop ``best_epoch == epochs - max_fail``.
    """
    t0 = time.perf_counter()
    data = _prep_data(net, X_train, Y_train, X_val, Y_val, X_test, Y_test)
    theta = _prep_theta(net, theta0, seed)
    scale = _prep_scale(net, target_scale)
    mu = _check_real("mu", mu, 0.0, lo_open=True)
    mu_dec = _check_real("mu_dec", mu_dec, 0.0, 1.0, lo_open=True, hi_open=True)
    mu_inc = _check_real("mu_inc", mu_inc, 1.0, lo_open=True)
    mu_max = _check_real("mu_max", mu_max, mu, lo_open=True)
    epochs = _as_positive_int("epochs", epochs, 0)
    min_grad = _check_real("min_grad", min_grad, 0.0)
    max_fail = _as_positive_int("max_fail", max_fail, 1)
    goal = _check_real("goal", goal, 0.0)
    max_time = _check_real("max_time", max_time, 0.0, lo_open=True)
    gn = _gn_function(net, jacobian)
    # the layer-wise Gauss-Newton matrix is solved in its own parameter order (no 500x500 gather)
    inv_perm = gn.inv_perm if isinstance(gn, _LayerwiseGN) else None
    options = dict(mu=mu, mu_dec=mu_dec, mu_inc=mu_inc, mu_max=mu_max, epochs=epochs, min_grad=min_grad,
                   max_fail=max_fail, goal=goal, max_time=max_time, jacobian=jacobian, seed=seed)
    train, val, test = data
    X, Y = train
    n_res = Y.numel()

    n_threads = _resolve_threads(num_threads, net, X.shape[0])
    options["num_threads"] = n_threads if n_threads is not None else torch.get_num_threads()
    with _torch_threads(n_threads):
        tracker = _Tracker(net, theta, train, val, test, record_params, scale)
        mu_hist, rej_hist, acc_hist = [mu], [0], [True]
        epoch = 0
        reason = None
        while True:
            with torch.no_grad():
                if inv_perm is None:
                    G, g, e = gn(theta, X, Y)
                else:
                    G, g, e = gn(theta, X, Y, permute=False)
            sse = float(e @ e)
            gnorm = float(torch.linalg.vector_norm(g))
            if epoch == 0:
                tracker.log(0, theta, sse / n_res, gnorm)
            else:
                tracker.grad[-1] = gnorm  # gradient at this epoch's parameters
            if verbose:
                v = tracker.val_mse[-1]
                print(f"epoch {epoch:5d}  mse {sse / n_res:.4e}  val {v if v is None else f'{v:.4e}'}  "
                      f"grad {gnorm:.3e}  mu {mu:.1e}")
            perf = sse / n_res
            if perf <= goal:
                reason = "goal"
            elif mu > mu_max:
                reason = "mu_max"
            elif gnorm < min_grad:
                reason = "min_grad"
            elif epoch >= epochs:
                reason = "epochs"
            elif time.perf_counter() - t0 > max_time:
                reason = "time"
            elif val is not None and tracker.val_fail >= max_fail:
                reason = "validation"
            if reason is not None:
                break
            # --- Levenberg-Marquardt step
            rejected = 0
            accepted = False
            neg_g = -g
            with torch.no_grad():
                while mu <= mu_max:
                    A = G.clone()
                    A.diagonal().add_(mu)
                    L, info = torch.linalg.cholesky_ex(A)
                    if int(info) == 0:
                        delta = torch.cholesky_solve(neg_g[:, None], L)[:, 0]
                    else:
                        try:
                            delta = torch.linalg.solve(A, neg_g)
                        except RuntimeError:
                            delta = None
                    if delta is not None and bool(torch.all(torch.isfinite(delta))):
                        theta2 = theta + (delta if inv_perm is None else delta[inv_perm])
                        r2 = (net.forward(theta2, X) - Y).reshape(-1)
                        sse2 = float(r2 @ r2)  # computed exactly as the next epoch's e @ e
                        if sse2 < sse:
                            theta, sse = theta2, sse2
                            mu = max(mu * mu_dec, MU_MIN)
                            accepted = True
                            break
                    mu = mu * mu_inc
                    rejected += 1
            epoch += 1
            mu_hist.append(mu)
            rej_hist.append(rejected)
            acc_hist.append(accepted)
            tracker.log(epoch, theta, sse / n_res, math.nan)
    return tracker.result(
        theta, epoch, reason, t0, "lm", options,
        mu=np.asarray(mu_hist), n_rejected=np.asarray(rej_hist, dtype=np.int64),
        accepted=np.asarray(acc_hist, dtype=bool),
    )


# -------------------------------------------------------------------------------- Adam
def train_adam(
    net: MLP,
    X_train,
    Y_train,
    X_val=None,
    Y_val=None,
    X_test=None,
    Y_test=None,
    *,
    theta0=None,
    seed=0,
    lr: float = 1e-2,
    betas: tuple[float, float] = (0.9, 0.999),
    eps: float = 1e-8,
    epochs: int = 1000,
    min_grad: float = 1e-7,
    max_fail: int = 50,
    goal: float = 0.0,
    max_time: float = math.inf,
    record_params: bool = False,
    target_scale=None,
    num_threads: int | str | None = 1,
    verbose: bool = False,
) -> TrainResult:
    """Full-batch Adam on the training MSE, with the same stopping and best-validation logic as
    :func:`train_lm`.

    The update is that of ``torch.optim.Adam`` (bias-corrected first and second moments),
    written out so that no optimizer object is needed (constructing the first
    ``torch.optim`` optimizer of a process costs about 1.5 s of imports).

    Parameters
    ----------
    net, X_train, Y_train, X_val, Y_val, X_test, Y_test, theta0, seed
        As in :func:`train_lm`.
    lr : float
        Learning rate (> 0). Default 1e-2.
    betas : (float, float)
        Adam moment coefficients, each in [0, 1).
    eps : float
        Denominator offset (> 0). Default 1e-8.
    epochs : int
        Maximum number of epochs (one full-batch step each, >= 0). Default 1000.
    min_grad : float
        Stop when ``||grad(SSE/2)|| < min_grad`` (same scale as LM's ``||J^T e||``).
    max_fail : int
        Consecutive epochs without a new best validation MSE before stopping (>= 1).
        Default 50: Adam's small steps make single-epoch stalls common, where LM's default is 6.
    goal, max_time, record_params, target_scale, num_threads, verbose
        As in :func:`train_lm`.

    Returns
    -------
    TrainResult
        ``mu``, ``n_rejected`` and ``accepted`` are None.
    """
    t0 = time.perf_counter()
    data = _prep_data(net, X_train, Y_train, X_val, Y_val, X_test, Y_test)
    theta = _prep_theta(net, theta0, seed)
    scale = _prep_scale(net, target_scale)
    lr = _check_real("lr", lr, 0.0, lo_open=True)
    try:
        b1, b2 = (float(b) for b in betas)
    except (TypeError, ValueError):
        raise ValueError(f"betas = {betas!r} is invalid; allowed: two numbers in [0, 1)") from None
    _check_real("betas[0]", b1, 0.0, 1.0, hi_open=True)
    _check_real("betas[1]", b2, 0.0, 1.0, hi_open=True)
    eps = _check_real("eps", eps, 0.0, lo_open=True)
    epochs = _as_positive_int("epochs", epochs, 0)
    min_grad = _check_real("min_grad", min_grad, 0.0)
    max_fail = _as_positive_int("max_fail", max_fail, 1)
    goal = _check_real("goal", goal, 0.0)
    max_time = _check_real("max_time", max_time, 0.0, lo_open=True)
    options = dict(lr=lr, betas=(b1, b2), eps=eps, epochs=epochs, min_grad=min_grad, max_fail=max_fail, goal=goal,
                   max_time=max_time, seed=seed)
    train, val, test = data
    X, Y = train
    n_res = Y.numel()

    n_threads = _resolve_threads(num_threads, net, X.shape[0])
    options["num_threads"] = n_threads if n_threads is not None else torch.get_num_threads()
    with _torch_threads(n_threads):
        param = theta.clone()
        m1 = torch.zeros_like(param)
        m2 = torch.zeros_like(param)
        tracker = _Tracker(net, theta, train, val, test, record_params, scale)
        epoch = 0
        reason = None
        while True:
            p_ = param.detach().requires_grad_(True)
            r = net.forward(p_, X) - Y
            loss = torch.mean(r * r)
            (grad,) = torch.autograd.grad(loss, p_)
            perf = float(loss.detach())
            gnorm = float(torch.linalg.vector_norm(grad)) * n_res / 2.0
            if epoch == 0:
                tracker.log(0, param, perf, gnorm)
            else:
                tracker.train_mse[-1] = perf
                tracker.grad[-1] = gnorm
            if verbose:
                print(f"epoch {epoch:5d}  mse {perf:.4e}  grad {gnorm:.3e}")
            if perf <= goal:
                reason = "goal"
            elif gnorm < min_grad:
                reason = "min_grad"
            elif epoch >= epochs:
                reason = "epochs"
            elif time.perf_counter() - t0 > max_time:
                reason = "time"
            elif val is not None and tracker.val_fail >= max_fail:
                reason = "validation"
            if reason is not None:
                break
            # Adam step (Kingma & Ba 2015, as torch.optim.Adam with default eps, no weight decay)
            epoch += 1
            with torch.no_grad():
                m1.mul_(b1).add_(grad, alpha=1.0 - b1)
                m2.mul_(b2).addcmul_(grad, grad, value=1.0 - b2)
                denom = (m2.sqrt() / math.sqrt(1.0 - b2 ** epoch)).add_(eps)
                param = param - (lr / (1.0 - b1 ** epoch)) * m1 / denom
            tracker.log(epoch, param, math.nan, math.nan)
    return tracker.result(param.detach(), epoch, reason, t0, "adam", options)
