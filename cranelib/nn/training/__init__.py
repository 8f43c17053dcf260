"""Training of the MLP: the trainers, their stopping rule, records, data splits and thread helpers."""

from .loop import (AUTO_THREADS_MIN_SIZE, STOP_REASONS, DampingLog, StopRule, TrainResult, divide_rows, run_restarts,
                   split_sizes, torch_threads, usable_cores)
from .lm import train_adam, train_lm
from .lm_fast import ChunkedGaussNewton, train_lm_fast
from .gauss_newton import gauss_newton, jacobian
