"""Training of the MLP: three trainers, their data, stopping rule, settings, records and threads.

A trainer is called as ``train(net, data, stop, settings, *, theta0, seed, record_params, num_threads,
verbose)`` and returns a :class:`TrainResult`:

- :mod:`.data`: :class:`TrainingData` (training / validation / test sets, target scale),
  :func:`split_sizes` and :func:`divide_rows` (MATLAB ``dividerand``);
- :mod:`.stop`: :class:`StopRule` (epochs, ``min_grad``, ``max_fail``, goal, time; MATLAB's order);
- :mod:`.records`: :class:`TrainResult`, :data:`STOP_REASONS`;
- :mod:`.threads`: :func:`usable_cores`, :func:`torch_threads`, :func:`resolve_threads`;
- :mod:`.restarts`: :func:`run_restarts`, the restart runner of both surrogate MLPs;
- :mod:`.loop`: the epoch loop shared by the trainers;
- :mod:`.lm`: :func:`train_lm`, MATLAB ``trainlm`` (:class:`LMSettings`, :data:`LM_STOP`, :class:`DampingLog`);
- :mod:`.adam`: :func:`train_adam` (:class:`AdamSettings`, :data:`ADAM_STOP`);
- :mod:`.lm_fast`: :func:`train_lm_fast`, the faster LM (:class:`FastLMSettings`, :data:`FAST_LM_STOP`);
- :mod:`.gauss_newton`: the Jacobian and ``J^T J`` of the MLP residual;
- :mod:`.trainers`: :data:`TRAINERS` by id, :func:`trainer_defaults`, :func:`trainer_config` (flat option names).
"""

from .adam import ADAM_STOP, AdamSettings, train_adam
from .data import TrainingData, divide_rows, split_sizes
from .gauss_newton import jacobian  # not gauss_newton: the name stays the module's
from .lm import LM_STOP, MU_MIN, DampingLog, LMSettings, train_lm
from .lm_fast import FAST_LM_STOP, ChunkedGaussNewton, FastLMSettings, solve_output_layer, train_lm_fast
from .records import STOP_REASONS, TrainResult
from .restarts import run_restarts
from .stop import StopRule
from .threads import AUTO_THREADS_MIN_SIZE, resolve_threads, torch_threads, usable_cores
from .trainers import RUN_OPTIONS, TRAINERS, Trainer, trainer_config, trainer_defaults

__all__ = ["TrainingData", "StopRule", "TrainResult", "STOP_REASONS", "train_lm", "LMSettings", "LM_STOP", "MU_MIN",
           "DampingLog", "train_adam", "AdamSettings", "ADAM_STOP", "train_lm_fast", "FastLMSettings", "FAST_LM_STOP",
           "ChunkedGaussNewton", "solve_output_layer", "jacobian", "split_sizes", "divide_rows",
           "run_restarts", "usable_cores", "torch_threads", "resolve_threads", "AUTO_THREADS_MIN_SIZE", "Trainer",
           "TRAINERS", "RUN_OPTIONS", "trainer_defaults", "trainer_config"]
