"""Chapter 14 (when the surrogate pays): the FE girder checked against the modal solver, the non-uniform girder's
reliability and design on the FE model, and the ledger of brute force against the surrogate route; the words
chosen from the numbers, each with its threshold (tested on both sides in ``tests/book/test_fe_wording.py``)."""

from __future__ import annotations

import glob
import json
import math
import os
import time
from dataclasses import dataclass

import numpy as np

from ...physics import ModalSimulator
from ...physics.simulate import simulate
from ..glue import fmt_sci, fmt_time

__all__ = ["overhead", "converged_from", "U_TOLERANCE", "RELIABILITY_TOLERANCE", "PAY_RATIO", "HOUR", "mesh_convergence", "random_agreement",
           "fe_costs", "reference", "LedgerRow", "break_even", "agreement_wording", "reliability_wording",
           "pays_wording", "break_even_wording", "verdict", "results_folder"]

#: issue 34: the FE girder's u_max within 0.2 % of the modal solver's (N = 20 modes)
U_TOLERANCE = 2e-3
#: issue 34: the active-learning estimate within 10 % of the direct importance-sampling reference
RELIABILITY_TOLERANCE = 0.10
#: issue 34: on the FE model the surrogate route takes at most a tenth of brute force's wall time
PAY_RATIO = 0.1
#: beyond this brute force is not run but extrapolated from measured runs, s
HOUR = 3600.0


def _cmp(a, b):
    return float(np.max(a) / np.max(b) - 1.0), float(np.linalg.norm(a - b) / np.linalg.norm(b))


def mesh_convergence(p, elements, simulate_fe) -> tuple:
    """``(elements, du_max, rel_l2)``: the FE girder (``simulate_fe`` of :mod:`cranelib.fe`) at configuration ``p``
    with each number of elements against the modal solver at N = 20 modes (u_max difference, relative L2 of the
    midspan curve)."""
    ref = simulate(p.replace(n_modes=20)).displacement
    rows = [_cmp(simulate_fe(p, n_elements=int(n)).displacement, ref) for n in elements]
    return np.asarray(elements, int), np.array([r[0] for r in rows]), np.array([r[1] for r in rows])


def random_agreement(X, p, fe_sim) -> tuple:
    """``(du_max, rel_l2)`` per row of ``X`` (random inputs on ``p``): the FE simulator against the modal one (N = 20)."""
    fe = fe_sim.run(X)
    modal = ModalSimulator(p.replace(n_modes=20)).run(X)
    rows = [_cmp(a, b) for a, b in zip(fe, modal)]
    return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])


def fe_costs(sim, family, s, speeds, repeat: int = 3) -> dict:
    """Seconds of one FE run (``sim`` moved to the mean girder ``s`` at each speed; the best of ``repeat``),
    ``{v: seconds}``."""
    out = {}
    for v in speeds:
        one = sim.with_base(family.params(s, v))
        best = math.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            one.run(one.base.inputs()[None])
            best = min(best, time.perf_counter() - t0)
        out[float(v)] = best
    return out


def converged_from(elements, du_max, tol: float = U_TOLERANCE):
    """The smallest mesh from which every finer one has ``|du_max| <= tol`` (None where the finest misses it)."""
    ok = np.abs(np.asarray(du_max, float)) <= tol
    n = np.asarray(elements, int)
    order = np.argsort(n)
    first = None
    for i in order[::-1]:
        if not ok[i]:
            break
        first = int(n[i])
    return first


def reference(folder, *, scale, speed, n_elements, seed):
    """The latest record of ``benchmarks/bench_fe_reliability.py`` in ``folder`` for this girder (scale, speed,
    elements, seed), as ``(record's reliability part, file name)``, or ``(None, None)``."""
    for path in sorted(glob.glob(os.path.join(folder, "bench_fe_reliability_*.json")), reverse=True):
        with open(path) as f:
            r = json.load(f).get("reliability", {})
        if (r.get("scale"), r.get("speed"), r.get("n_elements")) == (scale, speed, n_elements) and "is" in r:
            return r, os.path.basename(path)
    return None, None


@dataclass(frozen=True)
class LedgerRow:
    """One route on one model: ``runs`` solver runs, ``seconds`` wall time (``extrapolated``: not run, the runs
    times the measured cost of one), and ``cost`` the measured seconds of one solver run."""

    model: str
    route: str
    runs: int
    seconds: float
    cost: float
    extrapolated: bool = False


def overhead(row: LedgerRow) -> float:
    """A route's own work besides its solver runs, s: its wall time less its runs times the cost of one."""
    return row.seconds - row.runs * row.cost


def break_even(surrogate: LedgerRow, brute_runs: int, brute_overhead: float = 0.0) -> float:
    """The cost of one run (s) above which the surrogate route is faster than brute force: each route's wall time
    is its overhead (:func:`overhead`; brute force's, the bisection's bookkeeping, ``brute_overhead``) plus its
    runs times the cost, ``c* = (overhead_s - overhead_b) / (runs_b - runs_s)``; 0 where the route is faster at
    any cost, inf where never."""
    o_s = overhead(surrogate)
    if brute_runs <= surrogate.runs:
        return 0.0 if o_s <= brute_overhead else math.inf
    return max(0.0, (o_s - brute_overhead) / (brute_runs - surrogate.runs))


# ----------------------------------------------------------------------------------------------- words
def agreement_wording(max_du: float, tol: float = U_TOLERANCE) -> str:
    """The FE check in words: within the asked ``tol`` (relative) or beyond it."""
    if abs(max_du) <= tol:
        return f"within {100 * tol:g} % of the modal solver's (largest difference {fmt_sci(abs(max_du))})"
    return f"{fmt_sci(abs(max_du))} from the modal solver's, beyond the {100 * tol:g} % asked"


def reliability_wording(rel_diff, tol: float = RELIABILITY_TOLERANCE) -> str:
    """The active estimate against the reference: within ``tol`` or not; ``None``: no reference recorded."""
    if rel_diff is None or not math.isfinite(rel_diff):
        return "has no direct reference on record to compare with (run benchmarks/bench_fe_reliability.py)"
    if abs(rel_diff) <= tol:
        return f"is within {100 * tol:g} % of the direct importance-sampling reference ({100 * rel_diff:+.1f} %)"
    return f"misses the direct importance-sampling reference by {100 * rel_diff:+.1f} %, beyond the {100 * tol:g} % asked"


def pays_wording(ratio: float, tol: float = PAY_RATIO) -> str:
    """The surrogate route's wall time as a share of brute force's on the FE model."""
    if ratio <= tol:
        return f"{fmt_sci(ratio)} of brute force's wall time, within the tenth asked"
    return f"{fmt_sci(ratio)} of brute force's wall time, more than the tenth asked"


def break_even_wording(c_star: float, c_modal: float, c_fe: float) -> str:
    # c_modal, c_fe: the measured seconds of one modal run (in brute force's batches) and of one FE run
    """Where the break-even cost of one run lies against the two models' measured costs."""
    if not math.isfinite(c_star):
        return "the surrogate route does not pay at any cost of one run"
    where = ("below the modal run's: the route pays on both models" if c_star <= c_modal else
             "between the modal run's and the FE run's: the route pays on the FE model only" if c_star <= c_fe else
             "above the FE run's: the route pays on neither model")
    return f"{fmt_time(c_star)} per run, {where}"


def verdict(agreement: str, fe_ok: bool, reliability: str, rel_ok: bool, n_cert: int, n: int, pays: str,
            pays_ok: bool, break_even_words: str) -> str:
    """The chapter's verdict: every check, failures named first."""
    fails = [w for w, ok in ((f"the FE girder's u_max is {agreement}", fe_ok),
                             (f"the active-learning reliability {reliability}", rel_ok),
                             (f"{n - n_cert} of {n} FE designs are not certified", n_cert == n),
                             (f"the surrogate route took {pays}", pays_ok)) if not ok]
    head = ("Failures on this page: " + "; ".join(fails) + ". ") if fails else ""
    return (head + f"The OpenSees girder's u_max is {agreement}; on the non-uniform girder the active-learning "
            f"reliability {reliability}; {n_cert} of {n} designs are certified on the FE model itself; the surrogate "
            f"route took {pays}; break-even cost {break_even_words}")


def results_folder() -> str:
    """The repository's ``benchmarks/results`` (beside the ``cranelib`` package)."""
    return os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))),
                        "benchmarks", "results")
