"""Chapter 12 (the Monte Carlo as a Dask sweep): the words chosen from the numbers of
:func:`cranelib.studies.sweep.kl_study.summarize`, each with its threshold (tested on both sides in
``tests/book/test_wording.py``)."""

from __future__ import annotations

import numpy as np

from ..glue import fmt_sci, fmt_time, glue, glue_text, table
from .ch03_kl_convergence import err_change, order_word, orders_change, orders_text

__all__ = ["glue_words", "slope_wording", "scatter_wording", "phi_wording", "comparison_wording", "texts", "verdict",
           "scale_sentence", "PHASE_NAMES", "time_table", "time_parts", "time_words", "wall_split"]


def slope_wording(slope: float) -> str:
    """``"consistent with"`` the Monte Carlo rate -1/2 when ``|slope + 1/2| <= 0.25``, else ``"unlike"``
    (``"so not comparable with"`` for NaN)."""
    if not np.isfinite(slope):
        return "so not comparable with"
    return "consistent with" if abs(slope + 0.5) <= 0.25 else "unlike"


def scatter_wording(eig_rel_max: float, scatter: float) -> str:
    """``"within"`` when the largest eigenvalue deviation is at most twice the Monte Carlo scatter, else ``"beyond"``."""
    return "within" if eig_rel_max <= 2.0 * scatter else "beyond"


def phi_wording(phi_dist_max: float) -> str:
    """``"agree closely with"`` when the largest eigenfunction distance (unit-norm functions) is at most 0.1,
    else ``"differ visibly from"`` (typically a pair of nearly equal eigenvalues whose functions mix)."""
    return "agree closely with" if phi_dist_max <= 0.1 else "differ visibly from"


def comparison_wording(value: float, reference: float, rtol: float = 0.1) -> str:
    """``"smaller than"``, ``"close to"`` (within ``rtol`` relative) or ``"larger than"`` ``reference``."""
    if abs(value - reference) <= rtol * abs(reference):
        return "close to"
    return "smaller than" if value < reference else "larger than"


def texts(numbers: dict) -> dict:
    """The chapter's words for the numbers of :func:`~cranelib.studies.sweep.kl_study.summarize`: ``slope``
    (two decimals, or why it is missing), ``slope_words``, ``scatter_words``, ``phi_words``, ``err_words``,
    ``err_note``, and ``err_small``/``err_large`` in the book's number style."""
    slope = numbers["slope"]
    words = comparison_wording(numbers["err_small"], numbers["err_large"])
    return dict(slope=f"{slope:.2f}" if np.isfinite(slope) else "not measurable (too few sizes)",
                slope_words=slope_wording(slope), scatter_words=scatter_wording(numbers["eig_rel_max"], numbers["scatter"]),
                phi_words=phi_wording(numbers["phi_max"]), err_words=words,
                err_note="holds" if words == "close to" else "is best checked on more curves",
                err_small=fmt_sci(numbers["err_small"]), err_large=fmt_sci(numbers["err_large"]))


def scale_sentence(numbers: dict, n_small: int, n_large: int, orders_small, orders_large) -> str:
    """How ``Err(p)`` and the truncation orders change from the ``n_small`` curves to the sweep's ``n_large``
    (``orders_*``: one per tolerance, ``None`` unreachable), the words chosen from the numbers."""
    err = err_change(numbers["err_small"], numbers["err_large"])
    move = orders_change(orders_small, orders_large)
    return (f"from {n_small} to {n_large} curves, Err({numbers['p']}) {err} ({fmt_sci(numbers['err_small'])} to "
            f"{fmt_sci(numbers['err_large'])}) and the smallest orders {move} ({orders_text(orders_small)} to "
            f"{orders_text(orders_large)})")


def verdict(numbers: dict, n_small: int, n_large: int, orders_small, orders_large) -> str:
    """The "In short" verdict: :func:`scale_sentence`, and the first ``k`` eigenvalues of the ``n_small``
    curves against the Monte Carlo scatter."""
    scatter = scatter_wording(numbers["eig_rel_max"], numbers["scatter"])
    first = scale_sentence(numbers, n_small, n_large, orders_small, orders_large)
    return (f"{first[0].upper()}{first[1:]}; the first {numbers['k']} eigenvalues from {n_small} curves are "
            f"{scatter} twice the Monte Carlo scatter of the sweep's.")


#: The timed phases of a sweep (:data:`cranelib.studies.sweep.timers.PHASES`) in the chapter's words.
PHASE_NAMES = {"simulate_s": "simulation (inputs and simulate_batch)",
               "accumulate_s": "covariance accumulation (moment updates and merges)",
               "qoi_s": "quantities of interest", "store_s": "storage (Zarr rows and moment nodes)"}


def _share(part: float, whole: float) -> str:
    """``"40%"``; ``"< 1%"`` for a share that rounds to zero but is not; ``"–"`` without a whole."""
    if whole <= 0:
        return "–"
    return "< 1%" if 0 < part / whole < 0.005 else f"{part / whole:.0%}"


def time_table(timings: dict) -> str:
    """Markdown table of a sweep's measured time (``SweepResult.timings``): each phase summed over the tasks
    (worker seconds; the chapter's prose says they are summed) with its share of their sum, the eigen-solve on the driver and the sweep's wall time."""
    work = sum(timings[k] for k in PHASE_NAMES)
    secs = lambda x: fmt_time(x).replace(" ", "\u00a0")  # noqa: E731  (a time never breaks across lines)
    rows = [[name, "workers", secs(timings[k]), _share(timings[k], work)]
            for k, name in PHASE_NAMES.items()]
    rows.append(["eigen-solve (Eq. 10, the sweep's KL)", "driver", secs(timings["kl_s"]), "–"])
    rows.append(["the sweep on the cluster, wall time", "–", secs(timings["compute_s"]), "–"])
    return table(["phase", "where", "time", "share of the workers' time"], rows, ["l", "l", "r", "r"])


def time_parts(timings: dict) -> tuple[str, str, float]:
    """``(phase, how, share)``: the phase with the most worker seconds (its :data:`PHASE_NAMES` words), ``"takes
    most of"`` (a share above one half) or ``"is the largest share of"``, and its share of the phases' sum."""
    work = {k: float(timings[k]) for k in PHASE_NAMES}
    top = max(work, key=work.get)
    total = sum(work.values())
    if total <= 0:
        raise ValueError(f"timings = {timings!r} is invalid; allowed: phases with some measured time")
    share = work[top] / total
    return PHASE_NAMES[top], "takes most of" if share > 0.5 else "is the largest share of", share


def time_words(timings: dict) -> str:
    """``"simulation ... takes most of the workers' time (60%)"`` or ``"... is the largest share of the workers'
    time (35%)"`` (:func:`time_parts`)."""
    phase, how, share = time_parts(timings)
    return f"{phase} {how} the workers' time ({share:.0%})"


def wall_split(total_s: float, timings: dict) -> str:
    """The chapter's one wall time of the sweep call (``total_s``, around ``sweep()``) split into the parts the
    time table gives, so that its two wall times read as one: ``"34.5 s in all: 16.9 s on the cluster, 2.91 s for
    the eigen-solve on the driver and 14.7 s starting and stopping the LocalCluster"``; a rest under 5 % of the
    total is not named."""
    c, k = float(timings["compute_s"]), float(timings["kl_s"])
    if not (total_s > 0 and c >= 0 and k >= 0):
        raise ValueError(f"total_s = {total_s!r} and timings = {timings!r} are invalid; allowed: positive times")
    rest = total_s - c - k
    head = f"{fmt_time(total_s)} in all: {fmt_time(c)} on the cluster"
    if rest < 0.05 * total_s:
        return f"{head} and {fmt_time(k)} for the eigen-solve on the driver"
    return (f"{head}, {fmt_time(k)} for the eigen-solve on the driver and {fmt_time(rest)} starting and stopping the "
            "LocalCluster and its store")


def glue_words(numbers: dict, orders_small, orders_large, wall_s: float, timings: dict) -> None:
    """Glue the chapter's words: those of :func:`texts`, how the error and the orders move from the small sample to
    the sweep, how its wall time ``wall_s`` (s) splits (``timings``: the sweep's phases), and its time's parts."""
    for name, text in texts(numbers).items():
        glue_text(name, text)
    glue_text("err_move", err_change(numbers["err_small"], numbers["err_large"]))  # the words of scale_sentence
    glue_text("orders_move", orders_change(orders_small, orders_large))
    glue_text("wall_split", wall_split(wall_s, timings))
    glue_text("orders_small", orders_text(orders_small))
    glue_text("orders_large", orders_text(orders_large))
    time_phase, time_how, time_share = time_parts(timings)
    glue_text("time_phase", time_phase)
    glue_text("time_how", time_how)
    glue("time_share", time_share)
