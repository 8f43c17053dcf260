"""Chapter 6 (prediction): the fluctuation view of the held-out predictions (against no model and against the
KL truncation alone, and which KL coordinate carries the error) and the "In short" verdict."""

from __future__ import annotations

import numpy as np

from ...kl.metrics import r2_fluctuation, r2_score
from ...paper.numbers import PAPER
from ..glue import glue_all, glue_text
from ..wording import largest_share_phrase, verdict_word

__all__ = ["glue_fluctuation", "verdict"]


def glue_fluctuation(sur, Yh, proj, ev: dict) -> None:
    """Glue the fluctuation R² of the surrogate ``sur`` on the held-out curves ``Yh`` (m), that of no model at all
    (the training-mean curve) and of the KL projection ``proj`` alone, and the KL coordinate carrying the largest
    share of the error (``ev``: ``sur.evaluate`` on the held-out curves)."""
    baseline = np.broadcast_to(sur.kl.mean, Yh.shape)       # no model at all: the training-mean curve
    share = ev["mode_error_share"]
    glue_all(r2_fl=ev["r2_fluctuation"], r2_base=r2_score(Yh, baseline), r2_fl_kl=r2_fluctuation(Yh, proj),
             top_mode=int(np.argmax(share)) + 1, top_share=share.max(), mode1_share=share[0])
    glue_text("share_phrase", largest_share_phrase(share))


def verdict(ev: dict) -> str:
    """The chapter's verdict: the held-out R² against the paper's and the stricter fluctuation R²."""
    return (f"R² = {ev['r2']:.5f}, which {verdict_word(ev['r2'], PAPER['r2'])} the "
            f"paper's {PAPER['r2']}; the stricter fluctuation R² is {ev['r2_fluctuation']:.4f}.")
