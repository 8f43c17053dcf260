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

from ..paper.numbers import CLAIMS, PAPER, claim_spec, judge
from ..kl.expansion import KLExpansion, covariance_norm_curve
from ..physics.params import INPUT_NAMES, CraneParams
from ..inputs.sampling import sample_inputs
from ..physics.qoi import quantities
from ..physics.simulate import simulate, simulate_batch
from ..kl.metrics import r2_fluctuation, r2_score
from .._common.version import __version__
from ..inputs import CraneSpec

#: The two standard run profiles: the one source of the pipeline's sizes, for ``reproduce`` and for the
#: book (``book/build.py`` gives these to the chapters; ``book/profiles/*.yaml`` add chapter-only values).
#: ``paper`` uses the paper's sizes; ``quick`` runs in seconds.
PROFILES = {
    "paper": dict(n_samples=1000, n_heldout=50, p=10, hidden=(10, 10, 10, 10), activation="sigmoid",
                  epochs=1000, restarts=3, n_modes=10, dt=0.01, scheme="implicit", kl_weights="trapezoid"),
    "quick": dict(n_samples=200, n_heldout=20, p=10, hidden=(10, 10, 10, 10), activation="sigmoid",
                  epochs=150, restarts=1, n_modes=10, dt=0.01, scheme="implicit", kl_weights="trapezoid"),
}


def settings_from(values: dict) -> dict:
    """The entries of ``values`` (e.g. a chapter's parameters) that are pipeline settings (:data:`PROFILES`
    keys, and ``crane``, a crane block of :class:`~cranelib.inputs.CraneSpec`), ready for ``run_pipeline(**settings_from(values))``;
    ``hidden`` becomes a tuple."""
    out = {k: v for k, v in values.items() if k in PROFILES["paper"] or k == "crane"}
    if "hidden" in out:
        out["hidden"] = tuple(int(h) for h in out["hidden"])
    return out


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

    @property
    def spec(self) -> CraneSpec:
        """The crane the pipeline ran (its block in ``settings["crane"]``, at the settings' step and modes)."""
        return CraneSpec.from_mapping(self.settings.get("crane"), dt_max=self.settings["dt"],
                                      n_modes=self.settings["n_modes"])

    def network_data(self) -> dict:
        """``{split: (targets, outputs)}``: the network's KL coordinates against the projected ones, for
        the train / val / test rows of the surrogate's own division (Fig. 7b–d)."""
        sur = self.surrogate
        X, C = self.X[self.train_idx], self.curves[self.train_idx]
        return {split: (sur.kl.transform(C[rows], sur.p), sur.predict_eta(X[rows]))
                for split, rows in sur.split_indices.items() if len(rows)}

    def network_row_errors(self, split: str = "test") -> dict:
        """Per configuration of one split of the network's division: its index in the whole sample
        (``index``), its squared error in KL coordinates averaged over the ``p`` outputs (``mse``, eta
        units; their mean is the split's MSE), and how far its inputs lie from the mean (``z_max``, the
        largest ``|x_i / mean_i - 1| / sigma`` over the five inputs, in standard deviations, and
        ``z_input``, the name of that input)."""
        targets, outputs = self.network_data()[split]
        rows = self.train_idx[self.surrogate.split_indices[split]]
        z = np.abs(self.spec.inputs.z(self.X[rows]))
        return {"index": rows, "mse": np.mean((targets - outputs) ** 2, axis=1), "z_max": z.max(axis=1),
                "z_input": [INPUT_NAMES[j] for j in z.argmax(axis=1)]}


def best_time(fn, repeat: int = 5) -> float:
    """The shortest wall time of ``repeat`` calls of ``fn()``, s."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run_pipeline(profile: str = "paper", *, seed: int = 2023, crane: dict | None = None, progress: bool = False,
                 **overrides) -> PipelineResult:
    """Run simulate → KL → network → held-out check with the settings of ``profile`` (plus overrides).

    ``crane`` is a crane block (:meth:`cranelib.inputs.CraneSpec.from_mapping`: the mean configuration and the
    inputs' scatter ``sigma``; None or ``{}``: the paper's); it is recorded in the settings (``settings["crane"]``).
    The settings' ``dt`` is the largest time step: the step used divides the crossing (``CraneSpec.dt``)."""
    from ..surrogate.regressors import LMMLPRegressor
    from ..surrogate.surrogate import Surrogate

    if profile not in PROFILES:
        raise ValueError(f"profile = {profile!r} is invalid; allowed: {sorted(PROFILES)}")
    s = dict(PROFILES[profile])
    unknown = set(overrides) - set(s)
    if unknown:
        raise ValueError(f"unknown setting(s) {sorted(unknown)}; allowed: {sorted(s)}")
    s.update(overrides)
    s["seed"] = int(seed)
    check_heldout(s["n_samples"], s["n_heldout"])
    spec = CraneSpec.from_mapping(crane, dt_max=s["dt"], n_modes=s["n_modes"])
    base, sigma = spec.params, spec.sigma
    s["crane"] = dict(crane or {})
    X = sample_inputs(s["n_samples"], seed=seed, mean=base, sigma=sigma)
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
    net = LMMLPRegressor(hidden=tuple(s["hidden"]), activation=s["activation"], trainer="lm", epochs=s["epochs"],
                         restarts=s["restarts"])
    sur = Surrogate.fit(X[train_idx], curves[train_idx], t, p=s["p"], regressor=net, input_names=INPUT_NAMES,
                        seed=seed, kl={"weights": s["kl_weights"]})
    t_train = time.perf_counter() - t0
    X1000 = sample_inputs(1000, seed=seed + 2, mean=base, sigma=sigma)
    sur.predict(X1000, warn=False)  # timing only: the extrapolation warning is for the held-out check
    t_pred = best_time(lambda: sur.predict(X1000, warn=False))
    r0 = simulate(base, scheme=s["scheme"])  # the mean configuration on its own
    q0 = quantities(base.inputs()[None], r0.displacement[None], r0.t, base=base)
    mean_config = {"u_max_mean_config_m": float(q0.u_max[0]), "t_max_mean_config_s": float(q0.t_max[0]),
                   "u_static_mean_config_m": float(q0.u_static[0]), "daf_mean_config": float(q0.daf[0])}
    timings = {"simulation_s": t_sim, "simulation_per_1000_s": t_sim * 1000 / s["n_samples"],
               "train_s": t_train, "predict_1000_s": t_pred}
    return PipelineResult(settings=s, X=X, t=t, curves=curves, train_idx=train_idx, heldout_idx=heldout_idx,
                          surrogate=sur, kl_full=kl_full, timings=timings,
                          extra={"ns_values": ns_values, "cov_curve": cov_curve, "mean_config": mean_config,
                                 "t_half": base.L / (2 * base.v)})


#: Fewest curves left for the surrogate after the hold-out (its KL fit and the 80/10/10 division need them).
MIN_NETWORK_CURVES = 20


def check_heldout(n_samples: int, n_heldout: int) -> None:
    """The one check of the held-out size: ``2 <= n_heldout <= n_samples - MIN_NETWORK_CURVES``."""
    hi = int(n_samples) - MIN_NETWORK_CURVES
    if not 2 <= int(n_heldout) <= hi:
        raise ValueError(f"n_heldout = {n_heldout!r} is invalid; allowed range: 2 <= n_heldout <= "
                         f"n_samples - {MIN_NETWORK_CURVES} = {hi}")


def heldout_split(n_samples: int, n_heldout: int, seed: int):
    """``(train_idx, heldout_idx)``, sorted: ``default_rng(seed + 1).permutation(n_samples)``, the first
    ``n_heldout`` rows held out of everything the surrogate sees (KL fit and network)."""
    perm = np.random.default_rng(int(seed) + 1).permutation(int(n_samples))
    return np.sort(perm[int(n_heldout):]), np.sort(perm[: int(n_heldout)])


def _claim(claim_id: str, value, **context) -> dict:
    """One row of the claims table: the spec of ``claim_id`` (:data:`cranelib.paper.CLAIMS`) judged on ``value``."""
    spec = claim_spec(claim_id)
    if isinstance(value, (np.floating, np.integer)):
        value = value.item()
    return {"id": spec.id, "where": spec.where, "statement": spec.describe(**context), "paper": spec.paper,
            "value": value, "criterion": spec.criterion(), "holds": judge(spec, value)}


def measured_values(res: PipelineResult) -> tuple[dict, dict]:
    """``(values, context)``: our value of every claim of :data:`cranelib.paper.CLAIMS` for a pipeline
    run, and the run's sizes that the statements quote."""
    kl, sur, T = res.kl_full, res.surrogate, res.timings
    values = {f"kl_err_p{p}": float(kl.err(p)) for p in PAPER["p_tol"].values()}
    values.update({f"kl_order_{tol:g}": int(kl.truncation_order(tol)) for tol in PAPER["p_tol"]})
    cov = res.extra["cov_curve"]
    values["kl_cov_last_step"] = float(abs(cov[-1] - cov[-2]) / cov[-1])
    for scale, suffix in (("eta", ""), ("normalized", "_normalized")):
        mse = sur.best_mse(scale)  # train/val/test at the best epoch
        values.update({f"nn_mse_{split}{suffix}": float(mse[split]) for split in ("train", "val", "test")})
    values["nn_best_epoch"] = int(sur.best_epoch)
    Xh, Yh = res.X[res.heldout_idx], res.curves[res.heldout_idx]
    pred = sur.predict(Xh, warn=False)  # the extrapolation is reported as its own row instead
    values["heldout_outside_training_box"] = int(sur.outside_domain(Xh).any(axis=1).sum())
    values["r2_heldout"] = float(r2_score(Yh, pred))
    values["r2_heldout_fluctuation"] = float(r2_fluctuation(Yh, pred))
    values["r2_heldout_mean_curve_baseline"] = float(r2_score(Yh, np.broadcast_to(sur.kl.mean, Yh.shape)))
    values["r2_heldout_kl_projection"] = float(r2_score(Yh, sur.kl.project(Yh, sur.p)))
    values["sim_time_1000_s"] = T["simulation_per_1000_s"]
    values["nn_train_time_s"] = T["train_s"]
    values["nn_predict_time_1000_s"] = T["predict_1000_s"]
    values.update(res.extra["mean_config"])
    ns = res.extra["ns_values"]
    context = dict(t_half=res.extra["t_half"], n_samples=len(res.curves), n_last=int(ns[-1]), n_step=int(ns[-1] - ns[-2]),
                   epochs=res.settings["epochs"], n_heldout=len(Xh), n_points=Yh.size, p=sur.p)
    return values, context


def claims_from(res: PipelineResult) -> list[dict]:
    """The paper's quantitative claims (:data:`cranelib.paper.CLAIMS`, in order), each with our value."""
    values, context = measured_values(res)
    return claims_table(values, context)


def claims_table(values: dict, context: dict) -> list[dict]:
    """Judge ``values`` (``{claim id: value}``, every id of :data:`cranelib.paper.CLAIMS`) by the paper's criteria."""
    missing = [c.id for c in CLAIMS if c.id not in values]
    if missing:
        raise ValueError(f"claims without a measured value: {missing}")
    return [_claim(c.id, values[c.id], **context) for c in CLAIMS]


def results_from_pipeline(res: PipelineResult, profile: str) -> dict:
    """The results dict (``profile``, ``settings``, ``claims``, ``timings``, ``environment``) of a pipeline run."""
    import platform

    import numba
    import torch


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


def reproduce(profile: str = "paper", *, seed: int = 2023, crane: dict | None = None, progress: bool = False,
              **overrides) -> dict:
    """Run the pipeline with the settings of ``profile`` (plus ``overrides``) for the crane block ``crane``
    (:meth:`cranelib.inputs.CraneSpec.from_mapping`; None: the paper's) and return its results dict (``settings["crane"]`` records it)."""
    return results_from_pipeline(run_pipeline(profile, seed=seed, crane=crane, progress=progress, **overrides), profile)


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
