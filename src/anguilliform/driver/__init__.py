"""The driver: a run of the swimmer from its configuration to its result.

:func:`simulate` (``simulation.py``) is the front door; it calls, each module only lower ones:
``plan.py`` (the segments, output grid and solver), ``loop.py`` (the integration loop) with
``batched.py`` (dopri5 and ark4, many segments per compiled call) and ``segments.py`` (one segment
per call, per family of methods), ``runstate.py`` (:class:`RunState`, the run's bookkeeping),
``guards.py`` (initial-state and stiffness checks, the failure diagnosis), ``signals.py``
(SIGINT/SIGTERM as a flag), ``errors.py`` (status codes and errors), ``result.py``
(:class:`Result`), ``dataset.py`` (its CF-1.10 dataset), ``netcdf.py`` (its file) and
``progress.py`` (the progress bar).
"""

from .dataset import build_dataset, cf_global_attributes
from .errors import (
    FAILED,
    FINISHED,
    INTERRUPTED,
    STEP_CAP,
    SimulationError,
    SimulationInterrupted,
)
from .netcdf import output_size
from .progress import ProgressBar
from .result import Result, open_result
from .simulation import simulate, simulate_metrics

__all__ = [
    "FAILED",
    "FINISHED",
    "INTERRUPTED",
    "STEP_CAP",
    "ProgressBar",
    "Result",
    "SimulationError",
    "SimulationInterrupted",
    "build_dataset",
    "cf_global_attributes",
    "open_result",
    "output_size",
    "simulate",
    "simulate_metrics",
]
