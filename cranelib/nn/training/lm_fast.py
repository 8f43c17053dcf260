"""A faster Levenberg–Marquardt for the surrogate network: the default trainer of ``"lm-mlp-fast"``.

:func:`cranelib.nn.training.lm.train_lm` reproduces MATLAB's ``trainlm`` (the paper's trainer) step for step.
:func:`train_lm_fast` keeps its Gauss–Newton matrix (``J^T J`` computed layer-wise, exact) and its
stopping rule, and changes three things that cost epochs or seconds:

* **Damping** (Nielsen 1999; Madsen, Nielsen & Tingleff 2004, Sec. 3.2): after a step with gain
  ratio ``rho = (actual SSE decrease) / (decrease predicted by the linear model) > 0``,
  ``mu <- mu * max(1/3, 1 - (2 rho - 1)^3)`` and ``nu <- 2``; after a rejected step
  ``mu <- mu * nu``, ``nu <- 2 nu``. ``trainlm``'s fixed factors 0.1 / 10 reject about one trial
  step in every epoch on this problem (each rejection costs a Cholesky solve and a forward pass); this
  rule rejects a few per run.
* **The linear output layer solved exactly**: after every accepted step, the output layer's weights
  and biases are replaced by the (slightly ridge-regularized) linear least-squares solution for the
  current hidden layers (a ``(n_hidden + 1)``-square solve; the replacement is kept only if it lowers
  the SSE). This is the cheap part of variable projection (Golub & Pereyra 1973): the outer weights
  are always near-optimal for the inner ones.
* **The Gauss–Newton matrix in row chunks on all cores**: ``J^T J`` and ``J^T e`` are sums over the
  training rows, so they are computed on ``n_chunks`` fixed, contiguous blocks of rows and summed in
  block order. With ``FastLMSettings(num_workers="auto")`` the blocks run in threads on the usable cores (torch
  releases the GIL in its kernels; each thread runs its kernels single-threaded). The result is the
  same to the bit with any number of threads: the summation order is fixed by the blocks.

Training minimizes the SSE of the targets as given; :class:`cranelib.surrogate.regressors.FastLMMLPRegressor`
scales the KL coordinates so that this SSE is proportional to the squared error of the reconstructed
curves (each coordinate weighted by its eigenvalue). Early stopping and the best-validation epoch work as in
:func:`cranelib.nn.training.lm.train_lm` (shared in :mod:`cranelib.nn.training.loop`), with a longer default patience.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import torch

from ..._common.validation import as_positive_int, check_real
from ..network import MLP
from .data import TrainingData
from .gauss_newton import _LayerwiseGN
from .lm import DampingLog
from .loop import _Session, check_type, run_epochs
from .records import TrainResult
from .stop import StopRule
from .threads import usable_cores

__all__ = ["FastLMSettings", "FAST_LM_STOP", "ChunkedGaussNewton", "solve_output_layer", "train_lm_fast"]

#: Bounds on the damping of :func:`train_lm_fast`.
MU_MIN, MU_MAX = 1e-20, 1e10

#: The stopping rule of :func:`train_lm_fast`: 150 epochs and a patience of 50 (the validation MSE of a
#: small set is noisy, and ``trainlm``'s patience of 6 stops many runs that would still improve).
FAST_LM_STOP = StopRule(epochs=150, max_fail=50)


@dataclass(frozen=True)
class FastLMSettings:
    """Damping, output-layer solve and row blocks of :func:`train_lm_fast`; checked on construction.

    Parameters
    ----------
    mu : float
        Initial damping, in ``(0, 1e10]``. Default 1e-3. Nielsen's rule changes it afterwards.
    output_lstsq : bool
        Solve the linear output layer by least squares after every accepted step. Default True.
    output_ridge : float
        Ridge penalty of that solve, per training row (>= 0): ``min |Z W - Y|² + output_ridge N |W|²``
        (biases not penalized). Default 1e-3. Without it the exact solve can give large output weights
        on nearly collinear hidden units, and the network then swings in the sparsely sampled corners
        of the input box; the ridge damps that. The surrogate's held-out accuracy with the default is
        measured by ``benchmarks/bench_surrogates.py`` (records: ``benchmarks/results/bench_surrogates_*.json``).
    matrix_precision : {"double", "single"}
        Precision of the products in ``J^T J`` (default ``"double"``). With ``"single"`` the gradient
        ``J^T e``, the errors, the damped solve and the acceptance test stay in double: the matrix is
        only LM's model of the curvature, and a step is accepted only if the double-precision SSE
        falls. Single makes the matrix products cheaper but rounds the curvature model, which can cost
        accuracy; double is the default, whose held-out accuracy and time the surrogate benchmark records
        (``benchmarks/results/bench_surrogates_*.json``, by ``benchmarks/bench_surrogates.py``).
    n_chunks : int
        Row blocks of the Gauss–Newton sums (>= 1). Default 2 (smaller temporaries: faster even on one
        thread). The weights depend on it (rounding), not on ``num_workers``.
    num_workers : int or "auto"
        Threads for the row blocks (>= 1). ``"auto"`` (default): the usable cores
        (:func:`cranelib.nn.training.usable_cores`), at most ``n_chunks``.
        :class:`cranelib.surrogate.regressors.FastLMMLPRegressor` passes 1 when it trains several
        restarts in threads at once.
    """

    mu: float = 1e-3
    output_lstsq: bool = True
    output_ridge: float = 1e-3
    matrix_precision: str = "double"
    n_chunks: int = 2
    num_workers: int | str = "auto"

    def __post_init__(self):
        object.__setattr__(self, "mu", check_real("mu", self.mu, 0.0, MU_MAX, lo_open=True))
        object.__setattr__(self, "n_chunks", as_positive_int("n_chunks", self.n_chunks))
        if isinstance(self.num_workers, str):
            if self.num_workers != "auto":
                raise ValueError(f"num_workers = {self.num_workers!r} is invalid; allowed: 'auto' or an integer >= 1")
        else:
            object.__setattr__(self, "num_workers", as_positive_int("num_workers", self.num_workers))
        if not isinstance(self.output_lstsq, (bool, np.bool_)):
            raise ValueError(f"output_lstsq = {self.output_lstsq!r} is invalid; allowed: True or False")
        object.__setattr__(self, "output_lstsq", bool(self.output_lstsq))
        object.__setattr__(self, "output_ridge", check_real("output_ridge", self.output_ridge, 0.0))
        if self.matrix_precision not in ("single", "double"):
            raise ValueError(f"matrix_precision = {self.matrix_precision!r} is invalid; allowed: 'single', 'double'")

    def workers(self) -> int:
        """The threads of the row blocks: ``num_workers`` (``"auto"``: the usable cores), at most ``n_chunks``."""
        n = usable_cores() if self.num_workers == "auto" else self.num_workers
        return min(n, self.n_chunks)

    def options(self) -> dict:
        return dict(mu=self.mu, output_lstsq=self.output_lstsq, output_ridge=self.output_ridge,
                    matrix_precision=self.matrix_precision, n_chunks=self.n_chunks, num_workers=self.num_workers)


class ChunkedGaussNewton:
    """``(J^T J, J^T e, e)`` of an :class:`MLP` as a fixed-order sum over blocks of training rows.

    Parameters
    ----------
    net : MLP
    X, Y : torch.Tensor, shapes (N, n_in), (N, n_out)
        Training rows (float64).
    n_chunks : int
        Number of contiguous row blocks (>= 1; at most N). The result depends on it (by rounding
        only), never on ``num_workers``.
    num_workers : int
        Threads computing the blocks (1: one after the other in the calling thread).
    matrix_dtype : torch.dtype
        Precision of the ``J^T J`` products (``torch.float64`` or ``torch.float32``; summed over the
        blocks and returned in float64). With float32, ``J^T e`` and ``e`` do not come from the blocks
        but from one float64 forward and backward pass over all rows (exact to float64 rounding): only
        the curvature model is rounded to single precision, never the gradient or the error.

    Notes
    -----
    The matrices are in the internal order of :class:`cranelib.nn.training.gauss_newton._LayerwiseGN`
    (``permute=False``); :attr:`inv_perm` maps them to the ``theta`` layout.
    """

    def __init__(self, net: MLP, X: torch.Tensor, Y: torch.Tensor, n_chunks: int = 2, num_workers: int = 1,
                 matrix_dtype=torch.float64):
        if matrix_dtype not in (torch.float64, torch.float32):
            raise ValueError(f"matrix_dtype = {matrix_dtype!r} is invalid; allowed: torch.float64, torch.float32")
        self.net, self.X, self.Y = net, X, Y
        self.gn = _LayerwiseGN(net)
        self.inv_perm = self.gn.inv_perm
        self.single = matrix_dtype == torch.float32
        N = X.shape[0]
        n_chunks = max(1, min(int(n_chunks), N))
        bounds = np.linspace(0, N, n_chunks + 1).round().astype(int)
        self.blocks = [(X[a:b].to(matrix_dtype).contiguous(), Y[a:b].to(matrix_dtype).contiguous())
                       for a, b in zip(bounds[:-1], bounds[1:])]
        self.num_workers = max(1, min(int(num_workers), n_chunks))
        self._pool = ThreadPoolExecutor(self.num_workers) if self.num_workers > 1 else None

    def _gradient(self, theta: torch.Tensor):
        """``(J^T e, e)`` in float64 from one forward and backward pass (augmented order)."""
        with torch.enable_grad():
            th = theta.detach().requires_grad_(True)
            r = (self.net.forward(th, self.X) - self.Y).reshape(-1)
            (g_theta,) = torch.autograd.grad(0.5 * (r @ r), th)
        g = torch.empty_like(g_theta)
        g[self.inv_perm] = g_theta
        return g, r.detach()

    def __call__(self, theta: torch.Tensor):
        th = theta.to(torch.float32) if self.single else theta
        f = lambda blk: self.gn(th, blk[0], blk[1], upper=True)  # noqa: E731
        parts = list(self._pool.map(f, self.blocks)) if self._pool is not None else [f(b) for b in self.blocks]
        U, g, e = parts[0]
        U = U.double()
        for U2, g2, _ in parts[1:]:  # in block order: the same sums whatever the threads
            U = U + U2.double()
            g = g + g2
        if self.single:
            g, e = self._gradient(theta)
        elif len(parts) > 1:
            e = torch.cat([p[2] for p in parts])
        return U + U.T, g, e

    def close(self):
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None


def solve_output_layer(net: MLP, theta: torch.Tensor, X: torch.Tensor, Y: torch.Tensor, ridge: float) -> torch.Tensor:
    """``theta`` with the linear output layer replaced by its (ridge) least-squares fit to ``Y``:
    ``min |Z W - Y|² + ridge N |W_weights|²`` over the last hidden layer's outputs ``Z`` (bias not penalized)."""
    layers = net.unflatten(theta)
    z = X
    act = torch.sigmoid if net.activation == "sigmoid" else torch.tanh
    for W, b in layers[:-1]:
        z = act(z @ W.T + b)
    Z = torch.cat([z, torch.ones((z.shape[0], 1), dtype=z.dtype)], dim=1)
    if ridge > 0:
        A = Z.T @ Z
        A.diagonal()[:-1].add_(ridge * Z.shape[0])
        sol = torch.linalg.solve(A, Z.T @ Y)
    else:
        sol = torch.linalg.lstsq(Z, Y, driver="gelsd").solution  # (n_hidden + 1, n_out)
    ws, bs, _ = net.layer_slices()[-1]
    out = theta.clone()
    out[ws] = sol[:-1].T.reshape(-1)
    out[bs] = sol[-1]
    return out


class _FastLMStepper:
    """Nielsen-damped LM with the output layer solved by least squares (a stepper of :func:`run_epochs`;
    its damping record, stop rule, verbose line and records are a :class:`cranelib.nn.training.lm.DampingLog`)."""

    def __init__(self, net: MLP, session: _Session, settings: FastLMSettings, num_workers: int):
        self.net, self.X, self.Y, self.n_res = net, session.X, session.Y, session.n_res
        dtype = torch.float32 if settings.matrix_precision == "single" else torch.float64
        self.gn = ChunkedGaussNewton(net, self.X, self.Y, settings.n_chunks, num_workers, dtype)
        self.inv_perm = self.gn.inv_perm
        self.output_lstsq, self.output_ridge = settings.output_lstsq, settings.output_ridge
        self.nu = 2.0
        self.damping = DampingLog(settings.mu, MU_MAX)
        self.stop_reason, self.describe, self.records = (self.damping.stop_reason, self.damping.describe,
                                                         self.damping.records)

    def evaluate(self, theta):
        with torch.no_grad():
            self.G, self.g, e = self.gn(theta)
        self.sse = float(e @ e)
        return self.sse / self.n_res, float(torch.linalg.vector_norm(self.g))

    def _sse(self, theta):
        r = (self.net.forward(theta, self.X) - self.Y).reshape(-1)
        return float(r @ r)

    def step(self, theta, epoch):
        mu, nu, sse, g = self.damping.mu, self.nu, self.sse, self.g
        rejected, accepted = 0, False
        with torch.no_grad():
            while mu <= MU_MAX:
                A = self.G.clone()
                A.diagonal().add_(mu)
                L, info = torch.linalg.cholesky_ex(A)
                if int(info) == 0:
                    delta = torch.cholesky_solve((-g)[:, None], L)[:, 0]
                    if bool(torch.all(torch.isfinite(delta))):
                        theta2 = theta + delta[self.inv_perm]
                        sse2 = self._sse(theta2)
                        # decrease of the SSE predicted by the linear model, -2 g.delta - delta.G.delta,
                        # equals delta.(mu delta - g) because (G + mu I) delta = -g
                        predicted = float(delta @ (mu * delta - g))
                        rho = (sse - sse2) / predicted if predicted > 0 else -1.0
                        if rho > 0 and math.isfinite(sse2):
                            mu = max(mu * max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3), MU_MIN)
                            nu = 2.0
                            theta, sse, accepted = theta2, sse2, True
                            break
                mu, nu = mu * nu, nu * 2.0
                rejected += 1
            if accepted and self.output_lstsq:
                theta_ls = solve_output_layer(self.net, theta, self.X, self.Y, self.output_ridge)
                sse_ls = self._sse(theta_ls)
                if sse_ls < sse:
                    theta, sse = theta_ls, sse_ls
        self.nu = nu
        self.damping.log(mu, rejected, accepted)
        return theta, sse / self.n_res


def train_lm_fast(net: MLP, data: TrainingData, stop: StopRule = FAST_LM_STOP,
                  settings: FastLMSettings = FastLMSettings(), *, theta0=None, seed=0, record_params: bool = False,
                  num_threads: int | None = 1, verbose: bool = False) -> TrainResult:
    """Levenberg–Marquardt with Nielsen damping, the output layer solved exactly, on all cores.

    Parameters
    ----------
    net, data, theta0, seed, record_params, verbose
        As in :func:`cranelib.nn.training.lm.train_lm`.
    stop : StopRule
        Default :data:`FAST_LM_STOP` (150 epochs, patience 50).
    settings : FastLMSettings
        Initial damping, the output-layer solve and its ridge, the precision of ``J^T J``, the row blocks
        and their threads.
    num_threads : int or None
        Torch intra-op threads during the call (default 1, restored afterwards); None leaves the setting
        alone (for callers that already set it, e.g. restarts trained in threads).

    Returns
    -------
    TrainResult
        ``method = "lm-fast"``; ``mu``, ``n_rejected`` and ``accepted`` per epoch as for ``train_lm``;
        ``options["num_workers"]`` holds the threads used.
    """
    session = _Session(net, data, theta0, seed)
    check_type("stop", stop, StopRule)
    check_type("settings", settings, FastLMSettings)
    workers = settings.workers()
    stepper = _FastLMStepper(net, session, settings, workers)
    options = dict(mu=settings.mu, **stop.options(), output_lstsq=settings.output_lstsq,
                   output_ridge=settings.output_ridge, matrix_precision=settings.matrix_precision,
                   n_chunks=settings.n_chunks, num_workers=workers, seed=seed)
    try:
        return run_epochs(session, stepper, stop, options, method="lm-fast", num_threads=num_threads,
                          record_params=record_params, verbose=verbose)
    finally:
        stepper.gn.close()
