"""The results of a sweep as one table (parameters × summary metrics) and its standard
plots (a metric against a parameter, one line per combination of the other swept
parameters)."""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .case import read_record, read_units

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes

Scalar = float | int | str | bool | None


def flatten(summary: Any, prefix: str = "") -> dict[str, Scalar]:
    """Nested summaries as flat columns: dict keys joined by ``.``, list items as
    ``[i]`` (``{"a": {"b": [1, 2]}}`` → ``{"a.b[0]": 1, "a.b[1]": 2}``)."""
    out: dict[str, Scalar] = {}
    if isinstance(summary, dict):
        for k, v in summary.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
    elif isinstance(summary, (list, tuple)):
        for i, v in enumerate(summary):
            out.update(flatten(v, f"{prefix}[{i}]"))
    else:
        out[prefix] = summary
    return out


def collect(folder: str | os.PathLike[str], *, names: Sequence[str] | None = None) -> pd.DataFrame:
    """One row per finished point under ``folder`` (every sub-folder with a ``point.h5``
    record, or only ``names``): columns ``point`` (folder name), ``case``, ``quick``, the
    parameters (in their declared units), then the flattened summary metrics. Rows are
    sorted by the parameters, so the table does not depend on the order points finished.
    ``table.attrs["parameters"]`` and ``["metrics"]`` list the two groups of columns,
    ``table.attrs["units"]`` the parameters' units (from the points' records)."""
    import pandas as pd

    root = Path(folder)
    if not root.is_dir():
        raise ValueError(f"{folder}: no such folder")
    chosen = (
        sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
        if names is None
        else list(names)
    )
    rows: list[dict[str, Scalar]] = []
    params: list[str] = []
    metrics: list[str] = []
    units: dict[str, str] = {}
    for name in chosen:
        record = read_record(root / name)
        if record is None:
            continue
        config, summary = record
        units |= read_units(root / name)
        row: dict[str, Scalar] = {"point": name, "case": config["case"], "quick": config["quick"]}
        for k, v in config["parameters"].items():
            if k not in params:
                params.append(k)
            row[k] = v
        for k, v in flatten(summary).items():
            col = k if k not in row or k in metrics else f"summary.{k}"
            if col not in metrics:
                metrics.append(col)
            row[col] = v
        rows.append(row)
    table = pd.DataFrame(rows, columns=["point", "case", "quick", *params, *metrics])
    if params:
        table = table.sort_values(params, kind="mergesort").reset_index(drop=True)
    table.attrs["parameters"] = params
    table.attrs["metrics"] = metrics
    table.attrs["units"] = {p: units[p] for p in params if p in units}
    return table


#: Units of the summary entries the cases write, by the entry's own name (the last part
#: of a flattened column, without a list index); names ending in ``_kT`` or ``_mM`` carry
#: theirs.
METRIC_UNITS = {
    "barrier_distance": "m",
    "secondary_minimum_distance": "m",
    "max_attractive_force": "N",
    "secondary_max_attractive_force": "N",
    "stokes_velocity": "m/s",
    "hamaker": "J",
    "potential_1": "V",
    "potential_2": "V",
    "debye_length": "m",
    "decay_length": "m",
    "delta_g_ab": "J/m^2",
    "pressure_drop_final": "Pa",
    "pressure_drop_initial": "Pa",
    "flux": "m/s",
    "cake_resistance": "1/m",
    "membrane_resistance": "1/m",
    "cake_height": "m",
    "solid_fraction": "1",
    "clog_solid_fraction": "1",
    "efficiency": "1",
    "velocity": "m/s",
    "duration": "s",
}


def metric_unit(metric: str) -> str | None:
    """The unit of a flattened summary column (``"APS-PDMS.pw.barrier_kT"`` → ``"kT"``;
    None when not known)."""
    name = re.sub(r"\[\d+\]$", "", metric.rsplit(".", 1)[-1])
    for suffix in ("kT", "mM"):
        if name.endswith(f"_{suffix}"):
            return suffix
    return METRIC_UNITS.get(name)


def label(name: str, unit: str | None) -> str:
    """An axis label: the column's name and its unit (``(–)`` for "1")."""
    if unit is None:
        return name
    return f"{name} ({'–' if unit in ('1', '') else unit})"


def swept(table: pd.DataFrame) -> list[str]:
    """The parameters that take more than one value in ``table``."""
    return [p for p in table.attrs.get("parameters", []) if table[p].nunique() > 1]


def plot(table: pd.DataFrame, metric: str, against: str, *, ax: Axes | None = None) -> Axes:
    """``metric`` against the parameter ``against``, one line per combination of the
    other swept parameters (legend ``name=value unit``); the axes carry the parameter's
    unit (``table.attrs["units"]``) and the metric's (:func:`metric_unit`)."""
    from .. import plots

    for col in (metric, against):
        if col not in table.columns:
            raise ValueError(f"{col!r} is not a column of the table: valid are {list(table)}")
    if ax is None:
        _, ax = plots.figure()
    units = table.attrs.get("units", {})
    others = [p for p in swept(table) if p != against]
    groups = table.groupby(others, sort=True) if others else [((), table)]
    with plots.style():
        for key, rows in groups:
            values = key if isinstance(key, tuple) else (key,)
            rows = rows.sort_values(against)
            text = ", ".join(
                f"{p}={v:g}{' ' + units[p] if p in units else ''}"
                for p, v in zip(others, values, strict=True)
            )
            ax.plot(rows[against], rows[metric], marker="o", label=text or None)
        ax.set_xlabel(label(against, units.get(against)))
        ax.set_ylabel(label(metric, metric_unit(metric)))
        if others:
            ax.legend()
    return ax


def numeric_metrics(table: pd.DataFrame) -> list[str]:
    """Metrics with numbers that vary across the table (candidates for plots)."""
    import pandas as pd

    out = []
    for m in table.attrs.get("metrics", []):
        col = table[m]
        if pd.api.types.is_numeric_dtype(col) and not pd.api.types.is_bool_dtype(col):
            if col.nunique(dropna=True) > 1:
                out.append(m)
    return out


def plot_sweep(
    table: pd.DataFrame,
    folder: str | os.PathLike[str],
    metrics: Sequence[str] | None = None,
    *,
    max_panels: int = 12,
) -> list[Path]:
    """The standard plots: per swept parameter, one figure ``vs_<parameter>.png`` in
    ``folder`` with a panel per metric (``metrics``, default: the varying numeric
    metrics, at most ``max_panels``). Returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import plots

    chosen = list(metrics) if metrics else numeric_metrics(table)[:max_panels]
    missing = [m for m in chosen if m not in table.columns]
    if missing:
        raise ValueError(f"metrics {missing} are not columns of the table")
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for param in swept(table):
        if not chosen:
            break
        cols = min(3, len(chosen))
        rows = math.ceil(len(chosen) / cols)
        fig, axes = plots.figure(rows, cols, figsize=(4.2 * cols, 3.3 * rows), squeeze=False)
        for ax, metric in zip(axes.flat, chosen, strict=False):
            plot(table, metric, param, ax=ax)
            ax.set_title(metric, fontsize=8)
            unit = metric_unit(metric)  # the title names the metric; the axis its unit
            ax.set_ylabel(label("", unit).strip() if unit else "")
        for ax in list(axes.flat)[len(chosen) :]:
            ax.set_visible(False)
        path = out / f"vs_{re.sub(r'[^A-Za-z0-9_.-]', '_', param)}.png"
        with plots.style():
            fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
