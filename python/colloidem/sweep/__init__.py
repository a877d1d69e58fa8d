"""Parameter sweeps: cases as functions of their parameters, run point by point as tasks
on ``dask.distributed``, collected into one pandas table.

A case script defines ``PARAMETERS = {name: Parameter(default, unit, doc, valid=(lo, hi))}``
and ``run(out, quick=False, **params) -> dict``; :func:`run_case` runs one point,
:func:`run_sweep` a grid or a list of points (resumable, retried, atomic per point),
:func:`collect` makes the table and :func:`plot_sweep` the standard figures. Dask and
pandas are only imported by the functions that need them (``pip install
'colloidem[sweep]'``).
"""

from __future__ import annotations

from .case import (
    POINT_FILE,
    SUMMARY_FILE,
    Case,
    case_main,
    format_table,
    load_case,
    read_record,
    run_case,
)
from .parameters import Parameter, expand_grid, parse_grid, point_name
from .runner import SweepError, SweepReport, run_sweep
from .table import collect, flatten, plot, plot_sweep

__all__ = [
    "POINT_FILE",
    "SUMMARY_FILE",
    "Case",
    "Parameter",
    "SweepError",
    "SweepReport",
    "case_main",
    "collect",
    "expand_grid",
    "flatten",
    "format_table",
    "load_case",
    "parse_grid",
    "plot",
    "plot_sweep",
    "point_name",
    "read_record",
    "run_case",
    "run_sweep",
]
