# The paper's sizes (Trinh 2023): `make book` (PROFILE=paper).
# A top-level key goes to every chapter that declares it; a key named after a chapter
# (e.g. "05_training:") holds values for that chapter only. Unknown keys stop the build.
n_samples: 1000
seed: 2023
dt: 0.01
n_modes: 10
scheme: implicit
p: 10
hidden: [10, 10, 10, 10]
activation: sigmoid
max_epochs: 1000
restarts: 3
n_holdout: 50
