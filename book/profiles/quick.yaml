# Small sizes for a fast check of the whole pipeline: `make book PROFILE=quick` (about a minute).
n_samples: 200
seed: 2023
dt: 0.01
n_modes: 10
scheme: implicit
p: 10
hidden: [10, 10, 10, 10]
activation: sigmoid
max_epochs: 150
restarts: 1
n_holdout: 20
08_scorecard:
  reproduce_profile: quick
n_cov_points: 12
n_modes_derivation: 1
