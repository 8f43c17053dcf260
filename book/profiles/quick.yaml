# Small sizes for a fast check of the whole pipeline: `make book PROFILE=quick` (about a minute).
# The pipeline sizes come from cranelib.reproduce.PROFILES["quick"], their one source; this file
# adds chapter-only values.
seed: 2023
08_scorecard:
  reproduce_profile: quick
n_cov_points: 12
