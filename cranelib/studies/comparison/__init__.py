"""Surrogates side by side (chapter 10): seeded studies, their paired statistics and their records on disk.

- :mod:`.study`: replicates, learning curves, training designs, the velocity study and their summaries;
- :mod:`.stats`: paired comparisons of the records (Student t intervals over the replicates);
- :mod:`.records`: a study's records in one ``.npz`` with the key of its inputs (reused while they match).
"""

from .records import NUMERIC_PACKAGES, RECORDS_FORMAT, load_records, package_digest, save_records, study_key
from .stats import (MAX_REPLICATES_NEEDED, PairedInterval, paired_difference, paired_interval, paired_ratio,
                    paired_values)
from .study import (REGRESSOR_IDS, TAIL_DISTANCE, ComparisonSetup, bands, design_comparison, failing_configurations,
                    learning_curves, percentile_of, regressor_options, replicate_study, reusable_sizes, score,
                    size_to_reach, summarize, velocity_study, with_reused)

__all__ = ["REGRESSOR_IDS", "TAIL_DISTANCE", "ComparisonSetup", "regressor_options", "score", "replicate_study",
           "velocity_study", "learning_curves", "reusable_sizes", "with_reused", "design_comparison", "summarize",
           "failing_configurations", "percentile_of", "bands", "size_to_reach",
           "PairedInterval", "paired_values", "paired_interval", "paired_difference", "paired_ratio",
           "MAX_REPLICATES_NEEDED",
           "RECORDS_FORMAT", "NUMERIC_PACKAGES", "package_digest", "study_key", "save_records", "load_records"]
