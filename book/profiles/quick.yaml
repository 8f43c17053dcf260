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
  rel_limits: [0.35]
  tail_directions: 6
12_scale:
  n_sweep: 2000
  sweep_chunk: 400
  sweep_block: 100
10_surrogates:
  n_samples: 80
  n_heldout: 20
  p: 4
  cmp_replicates: 2
  cmp_sizes: [30, 60]
  cmp_lc_replicates: 1
  cmp_design_n: 40
  cmp_design_heldout: 30
  cmp_design_replicates: 1
  cmp_settings: quick
  cmp_jobs: 1   # the quick replicates take seconds: starting worker processes would cost more
13_design:
  design_speeds: [0.4, 3.0]
  design_population: 5000
  design_max_train: 120
  design_peer_speeds: [0.4]
  design_peer_samples: 1000
  design_n_heldout: 40
