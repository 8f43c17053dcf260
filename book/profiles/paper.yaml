# The paper's sizes (Trinh 2023): `make book` (PROFILE=paper).
# The pipeline sizes (n_samples, seed-independent settings, p, network, epochs, restarts, n_heldout)
# come from cranelib.reproduce.PROFILES["paper"], their one source; this file adds chapter-only values.
# A top-level key goes to every chapter that declares it; a key named after a chapter
# (e.g. "05_training:") holds values for that chapter only. Unknown keys stop the build.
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
14_fe:
  fe_speeds: [0.4, 1.5, 3.0]   # issue 34 (the chapter's defaults: 6 elements, chapter 13's route sizes)
