"""The trainers by id, their default stopping rules and settings, and flat option names.

A trainer is called as ``train(net, data, stop, settings, *, theta0, seed, record_params, num_threads,
verbose)``. Callers that take the options as flat keywords (e.g.
:class:`cranelib.surrogate.regressors.LMMLPRegressor`'s ``epochs=..., mu=...``) turn them into the
:class:`StopRule` and the settings object with :func:`trainer_config`; :func:`trainer_defaults` lists
the flat names with their defaults.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable

from .adam import ADAM_STOP, AdamSettings, train_adam
from .lm import LM_STOP, LMSettings, train_lm
from .lm_fast import FAST_LM_STOP, FastLMSettings, train_lm_fast
from .stop import StopRule

__all__ = ["Trainer", "TRAINERS", "RUN_OPTIONS", "trainer_defaults", "trainer_config"]

#: Keyword options of every trainer besides its data, stop rule and settings (``seed`` is the caller's).
RUN_OPTIONS = ("theta0", "record_params", "num_threads", "verbose")


@dataclass(frozen=True)
class Trainer:
    """A trainer function with its default stopping rule and the class of its settings."""

    train: Callable
    stop: StopRule
    settings: type


#: The trainers by id (the ``method`` of their :class:`TrainResult`).
TRAINERS: dict[str, Trainer] = {
    "lm": Trainer(train_lm, LM_STOP, LMSettings),
    "adam": Trainer(train_adam, ADAM_STOP, AdamSettings),
    "lm-fast": Trainer(train_lm_fast, FAST_LM_STOP, FastLMSettings),
}


def _trainer(method) -> Trainer:
    if method not in TRAINERS:
        raise ValueError(f"trainer = {method!r} is invalid; allowed: {', '.join(map(repr, TRAINERS))}")
    return TRAINERS[method]


def trainer_defaults(method: str) -> dict:
    """``{name: default}`` of trainer ``method``'s settings, then its stopping rule (flat names, e.g.
    ``trainer_defaults("lm")["max_fail"] == 6``, MATLAB ``trainlm``'s)."""
    t = _trainer(method)
    settings = {f.name: getattr(t.settings(), f.name) for f in dataclasses.fields(t.settings)}
    return {**settings, **{f.name: getattr(t.stop, f.name) for f in dataclasses.fields(StopRule)}}


def trainer_config(method: str, **options) -> tuple[StopRule, object]:
    """The ``(stop, settings)`` of trainer ``method`` with the flat ``options`` (names of
    :func:`trainer_defaults`) changed from its defaults; both checked (one-line ValueErrors)."""
    t = _trainer(method)
    stop_names = {f.name for f in dataclasses.fields(StopRule)}
    setting_names = {f.name for f in dataclasses.fields(t.settings)}
    for key in options:
        if key not in stop_names | setting_names:
            raise ValueError(f"option {key!r} is invalid for trainer {method!r}; allowed: "
                             f"{', '.join(trainer_defaults(method))}")
    stop = t.stop.replace(**{k: v for k, v in options.items() if k in stop_names})
    settings = t.settings(**{k: v for k, v in options.items() if k in setting_names})
    return stop, settings
