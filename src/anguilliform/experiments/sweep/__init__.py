"""Parameter sweeps and sensitivity analysis (local processes, or a Dask cluster).

The specification format (every key, its type, default and allowed values) is in docs/sweeps.md;
:class:`SweepFile` validates it. In short::

    base = "control"                   # preset or TOML file every point starts from
    design = "grid"                    # grid | points | random | lhs | sobol
    seed = 12345                       # used by random, lhs and sobol
    samples = 64                       # random/lhs: points; sobol: base samples N (N (D + 2) runs)
    [fixed]                            # overrides applied to every point
    "simulation.t_end" = 8.0
    [parameters]                       # any configuration key
    "body.young_modulus" = { values = [500.0, 1000.0, 2000.0] }         # grid
    "body.damping" = { low = 10.0, high = 100.0, scale = "log" }        # random / lhs / sobol
    [[points]]                         # design = "points"
    "body.damping" = 25.0

**Identity.** A point is identified by its fully resolved configuration (the base preset with
``[fixed]`` and the point applied, as the TOML stored in every result file) and the package version:
its key is a hash of both. A directory records the ordered list of its points' keys in ``spec.json``;
a specification whose points differ from it (another base, ``[fixed]``, design, version, ...) is
refused unless ``overwrite=True`` starts the directory afresh.

Every finished run (ok or failed) is appended to ``DIR/journal.jsonl`` (flushed and fsynced: a
crash or Ctrl-C loses no finished run) and the table ``DIR/results.nc`` (one row per run: the varied
values, every metric, status, error, wall time) is rewritten atomically from it. Rerunning the same
command computes only the points not yet in the journal.

Modules: :mod:`.spec` (the specification and its points), :mod:`.run` (the engine),
:mod:`.journal` (the record of finished runs and the results table), :mod:`.table` (the
labelled dataset of a sweep directory), :mod:`.report`.
"""

from .journal import Journal
from .report import DEFAULT_METRICS, sobol_indices, steady_mask, sweep_report, unsteady_count
from .run import CONNECT_TIMEOUT_S, GRACE_S, run_point, run_sweep
from .spec import (
    DESIGNS,
    RANGED,
    SweepDirectoryError,
    SweepFile,
    SweepParameter,
    SweepSpec,
    load_sweep,
    point_key,
    sweep_spec,
)
from .table import open_sweep, read_sweep

__all__ = [
    "CONNECT_TIMEOUT_S",
    "DEFAULT_METRICS",
    "DESIGNS",
    "GRACE_S",
    "RANGED",
    "Journal",
    "SweepDirectoryError",
    "SweepFile",
    "SweepParameter",
    "SweepSpec",
    "load_sweep",
    "open_sweep",
    "point_key",
    "read_sweep",
    "run_point",
    "run_sweep",
    "sobol_indices",
    "steady_mask",
    "sweep_report",
    "sweep_spec",
    "unsteady_count",
]
