"""Everything about Trinh (2023) itself: its numbers, its equations and where they are misprinted.

- :mod:`.numbers`: the paper's reported values and each claim's criterion (:data:`PAPER`, :data:`CLAIMS`);
- :mod:`.derivation`: the equations of motion derived symbolically from the energies;
- :mod:`.errata`: printed against derived, block by block;
- :mod:`.printed`: the printed equations integrated as printed;
- :mod:`.verification`: the solver's checks against closed forms (chapter 7).
"""

from .numbers import CLAIMS, PAPER, ClaimSpec, claim_spec, judge

__all__ = ["PAPER", "CLAIMS", "ClaimSpec", "judge", "claim_spec"]
