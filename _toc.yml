# Only the files listed here are executed and built (book/build.py reads this file too).
format: jb-book
root: book/00_intro
chapters:
  - file: book/learned
  - file: book/01_model
  - file: book/02_simulation
  - file: book/03_kl_convergence
  - file: book/04_eigenfunctions
  - file: book/05_training
  - file: book/06_prediction
  - file: book/07_verification
  - file: book/08_scorecard
  - file: book/09_beyond
  - file: book/10_surrogates
  - file: book/11_uq
  - file: book/12_scale
  - file: book/13_design
  - file: book/14_fe
  - file: book/explorer
  - file: book/get_code
  - file: book/glossary
  - file: book/api
    sections:
      - file: book/api_physics
      - file: book/api_inputs
      - file: book/api_kl
      - file: book/api_nn
      - file: book/api_surrogate
      - file: book/api_uq
      - file: book/api_reliability
      - file: book/api_sweep
  - file: book/execution
  - file: book/references
  - file: book/cite
