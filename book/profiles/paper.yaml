# The paper's sizes (Trinh 2023): `make book` (PROFILE=paper).
# The pipeline sizes (n_samples, seed-independent settings, p, network, epochs, restarts, n_heldout)
# come from cranelib.reproduce.PROFILES["paper"], their one source; this file adds chapter-only values.
# A top-level key goes to every chapter that declares it; a key named after a chapter
# (e.g. "05_training:") holds values for that chapter only. Unknown keys stop the build.
seed: 2023
