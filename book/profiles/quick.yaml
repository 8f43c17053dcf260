# Small sizes for a fast check of the whole pipeline: `make book PROFILE=quick` (about a minute).
# The pipeline sizes come from cranelib.reproduce.PROFILES["quick"], their one source; this file
# adds chapter-only values.
seed: 2023
# The crane: every physical input (Trinh 2023, Sec. 4.1, the paper's values). A `--params` file
# (`make book PARAMS=my-crane.yaml`) with its own `crane:` block replaces this one whole; the keys it leaves out
# keep the paper's values. Span L (m), trolley speed v (m/s; L/v must be a whole number of steps dt), the means
# of EI (N·m²), m_b (kg/m), m_c, m_p (kg), l (m), their relative scatter sigma, the payload's initial swing
# theta0 (rad) and dtheta0 (rad/s). On another crane the comparisons with the paper's numbers become context.
crane:
  L: 6.0
  v: 0.4
  EI: 45000.0
  m_b: 163.2
  m_c: 97.9
  m_p: 97.9
  l: 2.0
  sigma: 0.1
  theta0: -0.01
  dtheta0: 0.0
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
14_fe:
  fe_check_elements: [4, 6]
  fe_check_n: 2
  fe_speeds: [3.0]
  fe_population: 5000
  fe_max_train: 40
  fe_peer_samples: 1000
