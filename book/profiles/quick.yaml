# Small sizes for a fast check of the whole pipeline: `make book PROFILE=quick` (about a minute).
# The pipeline sizes come from cranelib.reproduce.PROFILES["quick"], their one source; this file
# adds chapter-only values.
seed: 2023
08_scorecard:
  reproduce_profile: quick
n_cov_points: 12
11_uq:
  n_uq_direct: 2000
  n_uq_surrogate: 20000
  sobol_n_base: 256
  sobol_n_times: 10
  n_speeds: 6
  speed_n_mc: 20
  rare_n_direct: 1000
  rare_n_surrogate: 4000
