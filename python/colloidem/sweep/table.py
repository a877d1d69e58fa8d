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

from .case import read_record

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
    ``table.attrs["parameters"]`` and ``["metrics"]`` list the two groups of columns."""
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
    for name in chosen:
        record = read_record(root / name)
        if record is None:
            continue
        config, summary = record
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
    return table


def swept(table: pd.DataFrame) -> list[str]:
    """The parameters that take more than one value in ``table``."""
    return [p for p in table.attrs.get("parameters", []) if table[p].nunique() > 1]


def plot(table: pd.DataFrame, metric: str, against: str, *, ax: Axes | None = None) -> Axes:
    """``metric`` against the parameter ``against``, one line per combination of the
    other swept parameters (legend ``name=value``)."""
    import matplotlib.pyplot as plt

    for col in (metric, against):
        if col not in table.columns:
            raise ValueError(f"{col!r} is not a column of the table: valid are {list(table)}")
    if ax is None:
        _, ax = plt.subplots()
    others = [p for p in swept(table) if p != against]
    groups = table.groupby(others, sort=True) if others else [((), table)]
    for key, rows in groups:
        values = key if isinstance(key, tuple) else (key,)
        rows = rows.sort_values(against)
        label = ", ".join(f"{p}={v:g}" for p, v in zip(others, values, strict=True))
        ax.plot(rows[against], rows[metric], marker="o", label=label or None)
    ax.set_xlabel(against)
    ax.set_ylabel(metric)
    if others:
        ax.legend(fontsize=7)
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
        fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.3 * rows), squeeze=False)
        for ax, metric in zip(axes.flat, chosen, strict=False):
            plot(table, metric, param, ax=ax)
            ax.set_title(metric, fontsize=8)
            ax.set_ylabel("")
        for ax in list(axes.flat)[len(chosen) :]:
            ax.set_visible(False)
        fig.tight_layout()
        path = out / f"vs_{re.sub(r'[^A-Za-z0-9_.-]', '_', param)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
