"""Neural networks and their training; knows nothing of the crane.

- :mod:`.network`: :class:`MLP` (torch), :class:`MinMaxScaler`, Nguyen–Widrow initialization;
- :mod:`.gauss_newton`: the layer-wise Jacobian and Gauss–Newton matrix;
- :mod:`.training`: the training record, the stopping rule, the epoch loop;
- :mod:`.lm`: MATLAB ``trainlm`` (Levenberg–Marquardt with early stopping) and Adam;
- :mod:`.lm_fast`: the faster LM (Nielsen damping, least-squares output layer, row-block sums).
"""

from .network import ACTIVATIONS, MLP, MinMaxScaler, nguyen_widrow_layer
from .training import StopRule, TrainResult
from .training import STOP_REASONS, train_adam, train_lm
from .training import train_lm_fast
from .training import divide_rows, run_restarts, split_sizes, torch_threads, usable_cores

from .training import DampingLog

__all__ = ["DampingLog", "ACTIVATIONS", "MLP", "MinMaxScaler", "nguyen_widrow_layer", "StopRule", "TrainResult", "STOP_REASONS",
           "train_adam", "train_lm", "train_lm_fast", "usable_cores", "torch_threads", "split_sizes", "divide_rows",
           "run_restarts"]
