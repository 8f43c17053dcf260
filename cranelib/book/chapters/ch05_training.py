"""Chapter 5 (training the network): the trainer's defaults the chapter states, the regressions of the network's
outputs, the glued details of the fit, the labels of the testing rows and the "In short" verdict."""

from __future__ import annotations

import numpy as np

from ...kl.metrics import r2_columns, regression_line
from ...nn import trainer_defaults
from ...paper.numbers import PAPER
from ..glue import fmt_sci, glue_all, glue_text
from ..wording import dominance_phrase, worst_coordinate_phrase

__all__ = ["LM_STATED", "lm_defaults", "n_meeting", "sets_phrase", "row_labels", "verdict", "regressions", "glue_fit_details"]

#: The Levenberg–Marquardt settings the chapter states (defaults of :func:`cranelib.nn.train_lm`).
LM_STATED = ("mu", "mu_inc", "max_fail")


def lm_defaults() -> dict:
    """``{name: default}`` of the paper's training (:func:`cranelib.nn.train_lm`, MATLAB ``trainlm``) for the
    settings in :data:`LM_STATED`."""
    defaults = trainer_defaults("lm")
    return {k: defaults[k] for k in LM_STATED}


def n_meeting(mse: dict) -> int:
    """How many of the sets (``{set: MSE}``) meet the paper's bound ``MSE < PAPER["mse_max"]``."""
    return sum(v < PAPER["mse_max"] for v in mse.values())


#: How the sets are named in the sentences, in their order.
SET_NAMES = {"train": "training", "val": "validation", "test": "testing"}


def sets_phrase(mse: dict) -> str:
    """Which of the sets (``{set: MSE}``) meet the paper's bound, by name, so that a reader can check the count against
    the three MSEs the page states: ``"none of the 3 sets"``, ``"the validation set alone"``, ``"the training and
    testing sets"``, ``"all 3 sets"``."""
    ok = [SET_NAMES.get(k, k) for k, v in mse.items() if v < PAPER["mse_max"]]
    n = len(mse)
    if not ok:
        return f"none of the {n} sets"
    if len(ok) == n:
        return f"all {n} sets"
    if len(ok) == 1:
        return f"the {ok[0]} set alone"
    return f"the {', '.join(ok[:-1])} and {ok[-1]} sets"


def row_labels(rows: dict) -> list:
    """``"configuration 412 (3.6 σ from the mean in m_c)"`` for each row of
    :meth:`~cranelib.studies.reproduce.PipelineResult.network_row_errors` (``index``, ``z_max``, ``z_input``)."""
    return [f"configuration {i} ({z:.1f} σ from the mean in {n})" for i, z, n in zip(rows["index"], rows["z_max"], rows["z_input"])]


def verdict(mse_eta: dict, mse_norm: dict, best_epoch: int) -> str:
    """The "In short" verdict: on how many sets the paper's MSE bound holds, on both scales, and the best epoch."""
    return (f"The paper's MSE < {fmt_sci(PAPER['mse_max'], 0)} holds on {sets_phrase(mse_eta)} in KL-coordinate units "
            f"and on {sets_phrase(mse_norm)} on the normalized scale the training minimizes; best epoch {best_epoch} "
            f"(the paper: {PAPER['best_epoch']}), a property of one run.")


def regressions(res) -> tuple[dict, dict]:
    """``(network data, R)``: the (targets, outputs) of each split of the trained network of ``res`` (a
    :class:`~cranelib.studies.reproduce.PipelineResult`) and the regression R of each."""
    reg = res.network_data()
    return reg, {k: regression_line(*v).r for k, v in reg.items()}


def glue_fit_details(res, reg: dict, R_split: dict, mse_eta: dict, mse_norm: dict) -> None:
    """Glue the details of the fit: each split's R to the decimals that show its distance from 1, how many sets
    meet the paper's MSE bound (``mse_eta``, ``mse_norm``: ``{set: MSE}``), the worst coordinate errors (m of a KL
    coordinate) and the testing R² per coordinate, and which configuration carries the testing error."""
    for k in ("train", "val", "test"):  # R near 1: enough decimals for its distance from 1
        glue_text(f"R_{k}_txt", fmt_sci(R_split[k], near_one=True))
    glue_all(n_meet_eta=n_meeting(mse_eta), n_meet_norm=n_meeting(mse_norm))
    r2c = r2_columns(*reg["test"])
    glue_all(r2_first=r2c[0], worst_val=np.abs(reg["val"][0] - reg["val"][1]).max(),
             worst_train=np.abs(reg["train"][0] - reg["train"][1]).max())
    glue_text("worst_coord", worst_coordinate_phrase(r2c))
    rows = res.network_row_errors("test")   # which configuration carries the testing error, and how far out it lies
    glue_text("test_dominance", dominance_phrase(rows["mse"], row_labels(rows), "testing"))
