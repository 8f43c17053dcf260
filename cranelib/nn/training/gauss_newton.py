"""Gauss–Newton algebra of the MLP residual: the Jacobian ``J``, ``J^T J`` and ``J^T e``.

The residual vector ``e`` stacks ``net(theta, X) - Y`` over all samples and outputs (length
``N * n_out``, sample-major); ``J`` is its Jacobian with respect to the flat parameter vector
``theta`` (shape ``(N * n_out, n_params)``). :func:`gauss_newton` returns ``(J^T J, J^T e, e)``,
by default computed layer-wise without forming ``J`` (:class:`_LayerwiseGN`, exact);
``method="jacrev"`` / ``"jacfwd"`` form ``J`` with :mod:`torch.func` (:func:`jacobian`) and
multiply ``J.T @ J``, which costs ``n_out`` times more flops. All agree to rounding (see
``tests/nn/test_lm.py``). :mod:`cranelib.nn.training.lm` builds the Levenberg–Marquardt trainer on these.
"""

from __future__ import annotations

import warnings

import numpy as np
import torch
from torch.func import jacfwd, jacrev, vmap

from ..network import MLP

__all__ = ["jacobian", "gauss_newton"]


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
        (much faster than with respect to the flat vector); ``"jacfwd"``: forward mode over the whole batch with respect to the flat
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

    def __call__(self, theta: torch.Tensor, X: torch.Tensor, Y: torch.Tensor, permute: bool = True,
                 upper: bool = False):
        """Return ``(JtJ, Jte, e)`` at ``theta`` for the residual ``net(theta, X) - Y``.

        With ``permute=False`` ``JtJ`` and ``Jte`` are in the internal "augmented" parameter
        order (per layer and neuron: weights then bias); ``x_theta = x_aug[self.inv_perm]``.
        With ``upper=True`` (implies the augmented order) the first item is ``U``, the upper
        blocks with halved diagonal blocks, ``JtJ = U + U^T``: sums over row blocks can then add
        their ``U`` and symmetrize once.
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
        if upper:
            return Gu, g, e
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
    """A callable ``(theta, X, Y) -> (J^T J, J^T e, e)`` on float64 tensors, for ``method``."""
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
