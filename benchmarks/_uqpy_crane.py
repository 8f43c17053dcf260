"""The crane's limit state for UQpy's PythonModel (one sample per call): ``g = limit - u_max`` in m."""

import numpy as np

from cranelib.studies.reliability import u_max_model

_MODEL = u_max_model()


def g(sample, limit):
    return float(limit - _MODEL(np.atleast_2d(sample))[0])
