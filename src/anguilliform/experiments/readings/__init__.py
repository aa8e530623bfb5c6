"""Readings of the source (spec §10), each recalibrated on its own, held to the published claims.

A *reading* is a set of configuration overrides applied to every experiment at once (never per
experiment). ``readings-search`` runs the §10 readings alone, every pair of them, and a
space-filling (Latin hypercube) design over the continuous axes; for each reading it root-finds
c_ζ so that its own control ratio is 0.78 (a failed calibration is recorded, not fatal), runs
every experiment the claims need, and scores the reading by the number of claims reproduced
(:mod:`anguilliform.experiments.claims`) and by the RMS distance of its ratios to the published ones.

The search runs on the sweep engine (:func:`anguilliform.experiments.sweep.run_sweep`: local processes or
Dask, resumable from its journal). The best readings ship as overlays ``readings/<name>.toml``
(the top one ``best_fit``), usable with every experiment (``--reading NAME``). They are **fitted
to the published ratios**: the defaults stay the spec's reading.
"""

from .design import (
    CATEGORICAL,
    CONTINUOUS,
    DISCRETE,
    EXPERIMENTS,
    FITTED_LABEL,
    LHS_AXES,
    calibrate_reading,
    describe,
    reading_overrides,
    reading_points,
    run_reading,
)
from .overlays import apply_reading, list_readings, load_reading, write_overlay
from .search import ranked_rows, readings_search, search_report

__all__ = [
    "CATEGORICAL",
    "CONTINUOUS",
    "DISCRETE",
    "EXPERIMENTS",
    "FITTED_LABEL",
    "LHS_AXES",
    "apply_reading",
    "calibrate_reading",
    "describe",
    "list_readings",
    "load_reading",
    "ranked_rows",
    "reading_overrides",
    "reading_points",
    "readings_search",
    "run_reading",
    "search_report",
    "write_overlay",
]
