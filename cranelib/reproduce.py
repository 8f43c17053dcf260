"""Reproduce the paper in one call: simulate, KL, network, held-out check, and the claims table.

``reproduce(profile="paper")`` runs the whole pipeline of Trinh (2023) and returns a JSON-serialisable
dict ``{"profile", "settings", "claims": [{"id", "statement", "paper", "value", "holds"}, ...],
"timings": {...}}``. ``python -m cranelib reproduce --profile paper --json results.json`` writes it.
The book's scorecard chapter is built from this.

Only measured values enter the claims; ``holds`` is the comparison stated in ``statement``. Where a
paper number is a property of one training run rather than of the method (the best epoch) the
statement says what is checked instead.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

#: The two standard profiles. ``paper`` uses the paper's sizes; ``quick`` runs in seconds.
PROFILES = {
    "paper": dict(n_samples=1000, n_heldout=50, p=10, hidden=(10, 10, 10, 10), activation="sigmoid",
                  epochs=1000, restarts=3, n_modes=10, dt=0.01, scheme="implicit", kl_weights="trapezoid"),
    "quick": dict(n_samples=200, n_heldout=20, p=10, hidden=(10, 10, 10, 10), activation="sigmoid",
                  epochs=150, restarts=1, n_modes=10, dt=0.01, scheme="implicit", kl_weights="trapezoid"),
}


@dataclass
class PipelineResult:
    """Everything the pipeline produced (arrays included); :func:`reproduce` summarises it as claims."""

    settings: dict
    X: np.ndarray
    t: np.ndarray
    curves: np.ndarray
    train_idx: np.ndarray
    heldout_idx: np.ndarray
    surrogate: object
    kl_full: object
    timings: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)


def _best_time(fn, repeat=5):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run_pipeline(profile: str = "paper", *, seed: int = 2023, progress: bool = False, **overrides) -> PipelineResult:
    """Run simulate → KL → network → held-out check with the settings of ``profile`` (plus overrides)."""
    from .kl import KLExpansion, covariance_norm_curve
    from .params import CraneParams
    from .sampling import sample_inputs
    from .simulate import simulate_batch
    from .surrogate import Surrogate

    if profile not in PROFILES:
        raise ValueError(f"profile = {profile!r} is invalid; allowed: {sorted(PROFILES)}")
    s = dict(PROFILES[profile])
    unknown = set(overrides) - set(s)
    if unknown:
        raise ValueError(f"unknown setting(s) {sorted(unknown)}; allowed: {sorted(s)}")
    s.update(overrides)
    s["seed"] = int(seed)
    if not (2 <= s["n_heldout"] < s["n_samples"]):
        raise ValueError(f"n_heldout = {s['n_heldout']!r} is invalid; allowed range: 2 <= n_heldout < n_samples")
    base = CraneParams(dt=s["dt"], n_modes=s["n_modes"])
    X = sample_inputs(s["n_samples"], seed=seed, mean=base)
    simulate_batch(X[:2], base=base, scheme=s["scheme"])  # compile/load the jitted code outside the timing
    t0 = time.perf_counter()
    R = simulate_batch(X, base=base, scheme=s["scheme"], progress=progress)
    t_sim = time.perf_counter() - t0
    curves, t = R.displacement, R.t

    # KL convergence on all Ns curves (the paper's Fig. 4 uses the full reference set)
    kl_full = KLExpansion.fit(curves, t, weights=s["kl_weights"])
    ns_values = np.unique(np.linspace(10, s["n_samples"], 12).astype(int))
    cov_curve = covariance_norm_curve(curves, ns_values)

    # hold out n_heldout configurations entirely; the surrogate (KL + network) sees only the rest
    train_idx, heldout_idx = heldout_split(s["n_samples"], s["n_heldout"], seed)
    t0 = time.perf_counter()
    sur = Surrogate.fit(X[train_idx], curves[train_idx], t, p=s["p"], hidden=tuple(s["hidden"]),
                        activation=s["activation"], trainer="lm", seed=seed, epochs=s["epochs"],
                        restarts=s["restarts"], kl_weights=s["kl_weights"])
    t_train = time.perf_counter() - t0
    X1000 = sample_inputs(1000, seed=seed + 2, mean=base)
    sur.predict(X1000)
    t_pred = _best_time(lambda: sur.predict(X1000))
    timings = {"simulation_s": t_sim, "simulation_per_1000_s": t_sim * 1000 / s["n_samples"],
               "train_s": t_train, "predict_1000_s": t_pred}
    return PipelineResult(settings=s, X=X, t=t, curves=curves, train_idx=train_idx, heldout_idx=heldout_idx,
                          surrogate=sur, kl_full=kl_full, timings=timings,
                          extra={"ns_values": ns_values, "cov_curve": cov_curve})


def heldout_split(n_samples: int, n_heldout: int, seed: int):
    """``(train_idx, heldout_idx)``, sorted: ``default_rng(seed + 1).permutation(n_samples)``, the first
    ``n_heldout`` rows held out of everything the surrogate sees (KL fit and network)."""
    perm = np.random.default_rng(int(seed) + 1).permutation(int(n_samples))
    return np.sort(perm[int(n_heldout):]), np.sort(perm[: int(n_heldout)])


def _claim(id, statement, paper, value, holds):
    v = value
    if isinstance(v, (np.floating, np.integer)):
        v = v.item()
    return {"id": id, "statement": statement, "paper": paper, "value": v,
            "holds": None if holds is None else bool(holds)}


def claims_from(res: PipelineResult) -> list[dict]:
    """The paper's quantitative claims, each with our measured value."""
    from .metrics import r2_score

    kl = res.kl_full
    sur = res.surrogate
    out = []
    for p, tol in ((10, 1e-3), (12, 1e-4), (15, 1e-5)):
        e = float(kl.err(p))
        out.append(_claim(f"kl_err_p{p}", f"Err({p}) < {tol:g} (Eq. 15, displacement, Ns = {len(res.curves)})",
                          f"< {tol:g}", e, e < tol))
    for tol, p_paper in ((1e-3, 10), (1e-4, 12), (1e-5, 15)):
        p = kl.truncation_order(tol)
        out.append(_claim(f"kl_order_{tol:g}", f"smallest p with Err(p) < {tol:g} equals the paper's {p_paper}",
                          p_paper, int(p), p == p_paper))
    cov = res.extra["cov_curve"]
    rel = abs(cov[-1] - cov[-2]) / cov[-1]
    out.append(_claim("kl_cov_converged",
                      f"Cov(Ns) has converged at Ns = {res.extra['ns_values'][-1]}: relative change over the last "
                      f"{res.extra['ns_values'][-1] - res.extra['ns_values'][-2]} curves below 1%",
                      "reasonable convergence at Ns = 1000", float(rel), rel < 1e-2))
    mse = sur.best_mse()  # dict train/val/test, in the units of eta (unit-variance KL coordinates)
    for split in ("train", "val", "test"):
        out.append(_claim(f"nn_mse_{split}", f"network MSE on the {split} set at the best epoch < 1e-4 "
                          "(KL coordinates eta, unit variance)", "< 1e-4", float(mse[split]), mse[split] < 1e-4))
    # the paper does not say on which scale its MSE is; the other candidate is the [0, 1] scale of Eq. 19
    mse_n = sur.best_mse("normalized")
    for split in ("train", "val", "test"):
        out.append(_claim(f"nn_mse_{split}_normalized", f"network MSE on the {split} set at the best epoch < 1e-4 "
                          "(min-max normalized coordinates, Eq. 19: the scale the training minimizes)", "< 1e-4",
                          float(mse_n[split]), mse_n[split] < 1e-4))
    be = int(sur.best_epoch)
    n_ep = int(sur.n_epochs)
    out.append(_claim("nn_best_epoch", "best validation epoch (paper: 130); checked: training stopped early, "
                      f"before the cap of {res.settings['epochs']} epochs", 130, be,
                      n_ep < res.settings["epochs"]))
    Xh, Yh = res.X[res.heldout_idx], res.curves[res.heldout_idx]
    r2 = r2_score(Yh, sur.predict(Xh))
    out.append(_claim("r2_heldout", f"R² of the surrogate on the {len(Xh)} held-out configurations "
                      f"({Yh.size} points) >= 0.9997", 0.9997, float(r2), r2 >= 0.9997))
    r2kl = r2_score(Yh, sur.kl.project(Yh, sur.p))
    out.append(_claim("r2_heldout_kl_projection", f"R² of the {sur.p}-term KL projection of the held-out curves "
                      "(the ceiling for any network)", None, float(r2kl), None))
    T = res.timings
    out.append(_claim("sim_time_1000_s", "time for 1000 simulations, s (paper ~800 s)", 800.0,
                      T["simulation_per_1000_s"], T["simulation_per_1000_s"] <= 800.0))
    out.append(_claim("nn_train_time_s", "network training time, s (paper ~160 s)", 160.0, T["train_s"],
                      T["train_s"] <= 160.0))
    out.append(_claim("nn_predict_time_1000_s", "surrogate prediction time for 1000 configurations, s (< 0.3 s)",
                      0.3, T["predict_1000_s"], T["predict_1000_s"] < 0.3))
    return out


def results_from_pipeline(res: PipelineResult, profile: str) -> dict:
    """The results dict (``profile``, ``settings``, ``claims``, ``timings``, ``environment``) of a pipeline run."""
    import platform

    import numba
    import torch

    from . import __version__

    settings = {k: (list(v) if isinstance(v, tuple) else v) for k, v in res.settings.items()}
    return {
        "profile": profile,
        "settings": settings,
        "claims": claims_from(res),
        "timings": res.timings,
        "environment": {"cranelib": __version__, "python": platform.python_version(), "numba": numba.__version__,
                        "torch": torch.__version__, "numba_threads": numba.get_num_threads(),
                        "machine": platform.machine()},
    }


def reproduce(profile: str = "paper", *, seed: int = 2023, progress: bool = False, **overrides) -> dict:
    """Run the pipeline with the settings of ``profile`` (plus ``overrides``) and return its results dict."""
    return results_from_pipeline(run_pipeline(profile, seed=seed, progress=progress, **overrides), profile)


def format_table(results: dict) -> str:
    """A readable text table of the claims."""
    rows = [("id", "paper", "ours", "holds")]
    for c in results["claims"]:
        v = c["value"]
        vs = f"{v:.6g}" if isinstance(v, float) else str(v)
        h = {True: "yes", False: "NO", None: "-"}[c["holds"]]
        rows.append((c["id"], str(c["paper"]), vs, h))
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = [f"profile: {results['profile']}"]
    for i, r in enumerate(rows):
        lines.append("  ".join(x.ljust(w[j]) for j, x in enumerate(r)))
        if i == 0:
            lines.append("  ".join("-" * n for n in w))
    return "\n".join(lines)


def load_results(path) -> dict:
    """Read a results JSON written by ``python -m cranelib reproduce --json`` and check its shape."""
    with open(path) as f:
        res = json.load(f)
    for key in ("profile", "claims", "timings"):
        if key not in res:
            raise ValueError(f"{path} is not a cranelib results file: missing key {key!r}")
    for c in res["claims"]:
        missing = {"id", "statement", "paper", "value", "holds"} - set(c)
        if missing:
            raise ValueError(f"{path}: claim {c.get('id')!r} lacks {sorted(missing)}")
    return res
