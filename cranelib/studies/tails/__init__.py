"""Is the surrogate right in the tails? (issue 19, chapter 11)

- :mod:`.study`: the surrogate variants (:class:`Variant`, :data:`VARIANTS`) measured against the direct solver
  (:func:`tail_study`, :func:`summarize`, :func:`targets_met`) and the training designs they use;
- :mod:`.bands`: does a model's stated band hold on fresh inputs and out to 5 sigma (:func:`band_check`)?
"""

from .bands import BandCheck, band_check
from .study import (FULL, QUICK, VARIANTS, TailRecord, TailSettings, TailStudy, Variant, ball_design,
                    physical_features, summarize, tail_study, targets_met)

__all__ = ["Variant", "VARIANTS", "TailSettings", "QUICK", "FULL", "TailRecord", "TailStudy", "tail_study",
           "ball_design", "physical_features", "targets_met", "summarize", "BandCheck", "band_check"]
