"""Neural networks and their training; knows nothing of the crane.

- :mod:`.network`: :class:`MLP` (torch), :class:`MinMaxScaler`, Nguyen–Widrow initialization;
- :mod:`.training`: the trainers (:func:`train_lm`, MATLAB ``trainlm``; :func:`train_adam`; the faster
  :func:`train_lm_fast`), their :class:`TrainingData`, :class:`StopRule`, settings and :class:`TrainResult`,
  the row division, restart and thread helpers, and the Gauss–Newton algebra.
"""

from .._common.validation import require

require("torch", "surrogates", "cranelib.nn")

from .network import ACTIVATIONS, MLP, MinMaxScaler, nguyen_widrow_layer
from .training import (ADAM_STOP, FAST_LM_STOP, LM_STOP, STOP_REASONS, TRAINERS, AdamSettings, DampingLog,
                       FastLMSettings, LMSettings, StopRule, TrainingData, TrainResult, divide_rows, run_restarts,
                       split_sizes, torch_threads, train_adam, train_lm, train_lm_fast, trainer_config,
                       trainer_defaults, usable_cores)

__all__ = ["ACTIVATIONS", "MLP", "MinMaxScaler", "nguyen_widrow_layer", "TrainingData", "StopRule", "TrainResult",
           "STOP_REASONS", "train_lm", "LMSettings", "LM_STOP", "train_adam", "AdamSettings", "ADAM_STOP",
           "train_lm_fast", "FastLMSettings", "FAST_LM_STOP", "DampingLog", "TRAINERS", "trainer_defaults",
           "trainer_config", "usable_cores", "torch_threads", "split_sizes", "divide_rows", "run_restarts"]
