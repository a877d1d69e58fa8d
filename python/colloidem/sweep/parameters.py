"""Case parameters: declaration (:class:`Parameter`), conversion of user values with units,
grids (cartesian products) and the folder name of a point.

Every check runs in the submitting process, so a bad grid fails before anything reaches
a scheduler.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .units import UNITS, convert, same_quantity, split_number, unit

Value = float | int


def _sentence(text: str) -> str:
    """``text`` with a capital first letter and a final full stop."""
    text = text.strip()
    return text[:1].upper() + text[1:] + ("" if text.endswith(".") else ".")


def _number(x: float) -> str:
    """Shortest text that reads back to the same float (``20.0`` → ``"20"``)."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


@dataclass(frozen=True)
class Parameter:
    """A numeric parameter of a case, in ``unit``, within ``valid`` (inclusive bounds).

    ``integer=True`` makes values ints (e.g. a clog-state index). Values given to a sweep
    or ``--set`` may carry any unit of the same quantity (``"0.01M"`` for a ``mM``
    parameter); plain numbers are in ``unit``.
    """

    default: Value
    unit: str
    doc: str = ""
    valid: tuple[float, float] = (-math.inf, math.inf)
    integer: bool = False

    def __post_init__(self) -> None:
        unit(self.unit)
        lo, hi = self.valid
        if not lo <= hi:
            raise ValueError(f"Parameter valid = {self.valid}: give (low, high) with low <= high")
        self.value("default", self.default)

    def range_text(self) -> str:
        """``"valid is 0.01 to 1000 mM"`` and the like, for error messages."""
        lo, hi = self.valid
        kind = "an integer" if self.integer else "a number"
        if math.isinf(lo) and math.isinf(hi):
            return f"valid is {kind} in {self.unit}"
        if math.isinf(hi):
            return f"valid is {kind} >= {_number(lo)} {self.unit}"
        if math.isinf(lo):
            return f"valid is {kind} <= {_number(hi)} {self.unit}"
        return f"valid is {kind} from {_number(lo)} to {_number(hi)} {self.unit}"

    def short(self, name: str) -> str:
        """``"salt_mM (mM, 0.01 to 1000)"``, for lists of parameters."""
        lo, hi = self.valid
        bounds = f"{_number(lo)} to {_number(hi)}".replace("inf", "∞")
        return f"{name} ({self.unit}, {bounds})"

    def describe(self, name: str) -> str:
        """One line for ``--help``: name, default and unit, then the doc and the range as
        sentences."""
        doc = f" {_sentence(self.doc)}" if self.doc else ""
        return f"{name} = {_number(self.default)} {self.unit}:{doc} {_sentence(self.range_text())}"

    def value(self, name: str, raw: Any) -> Value:
        """``raw`` (a number in ``unit``, or text with an optional unit) as a checked value."""
        where = f"{name} is in {self.unit}, {self.range_text()}"
        if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
            raise ValueError(f"{name} = {raw!r} is not a number: {self.range_text()}")
        if isinstance(raw, str):
            parsed = split_number(raw)
            if parsed is None:
                raise ValueError(f"{name} = {raw!r} is not a number: {self.range_text()}")
            x, suffix = parsed
            if suffix:
                if suffix not in UNITS:
                    raise ValueError(
                        f"{name} = {raw!r}: unknown unit {suffix!r} ({where}; units "
                        f"accepted: {', '.join(same_quantity(unit(self.unit).quantity))})"
                    )
                try:
                    x = convert(x, suffix, self.unit)
                except ValueError as e:
                    raise ValueError(
                        f"{name} = {raw!r}: {e} ({where}; units accepted: "
                        f"{', '.join(same_quantity(unit(self.unit).quantity))})"
                    ) from None
        else:
            x = float(raw)
        if not math.isfinite(x):
            raise ValueError(f"{name} = {raw!r} is out of range: {self.range_text()}")
        lo, hi = self.valid
        if not lo <= x <= hi:
            raise ValueError(
                f"{name} = {_number(x)} {self.unit} is out of range: {self.range_text()}"
            )
        if self.integer:
            if x != int(x):
                raise ValueError(f"{name} = {raw!r} is not an integer: {self.range_text()}")
            return int(x)
        return x


def check_name(name: str, parameters: Mapping[str, Parameter], case: str) -> Parameter:
    """The parameter called ``name``, or a ValueError listing the case's parameters."""
    try:
        return parameters[name]
    except KeyError:
        listing = ", ".join(p.short(n) for n, p in parameters.items()) or "none"
        raise ValueError(
            f"unknown parameter {name!r} for case {case}: valid are {listing}"
        ) from None


def resolve(
    parameters: Mapping[str, Parameter], given: Mapping[str, Any], case: str
) -> dict[str, Value]:
    """Every parameter of the case: ``given`` values converted and checked, defaults for
    the rest (in the order the case declares them)."""
    for name in given:
        check_name(name, parameters, case)
    return {
        name: p.value(name, given[name]) if name in given else p.value(name, p.default)
        for name, p in parameters.items()
    }


def expand_grid(
    grid: Mapping[str, Sequence[Any] | Any], parameters: Mapping[str, Parameter], case: str
) -> list[dict[str, Value]]:
    """The cartesian product of ``grid`` (parameter → values) as checked points, in the
    order of the grid's keys (the last key varies fastest). Only the grid's parameters are
    in each point; :func:`resolve` adds the defaults."""
    if not grid:
        raise ValueError(f"the grid of case {case} is empty: give at least one parameter")
    axes: list[list[Value]] = []
    for name, values in grid.items():
        p = check_name(name, parameters, case)
        seq = [values] if isinstance(values, (str, int, float)) else list(values)
        if not seq:
            raise ValueError(
                f"grid {name} has no values: give at least one ({p.unit}, {p.range_text()})"
            )
        axes.append([p.value(name, v) for v in seq])
    points = [dict(zip(grid.keys(), combo, strict=True)) for combo in itertools.product(*axes)]
    return unique(points)


def check_points(
    points: Sequence[Mapping[str, Any]], parameters: Mapping[str, Parameter], case: str
) -> list[dict[str, Value]]:
    """An explicit list of points (each a mapping parameter → value), checked."""
    if not points:
        raise ValueError(f"the point list of case {case} is empty: give at least one point")
    checked = []
    for point in points:
        for name in point:
            check_name(name, parameters, case)
        checked.append({n: parameters[n].value(n, v) for n, v in point.items()})
    return unique(checked)


def unique(points: list[dict[str, Value]]) -> list[dict[str, Value]]:
    """``points`` without repeats (``20`` and ``"20degC"`` are one point), order kept."""
    seen: set[tuple[tuple[str, Value], ...]] = set()
    out = []
    for p in points:
        key = tuple(sorted(p.items()))
        if key not in seen:
            seen.add(key)
            out.append(p)
    return out


def point_name(point: Mapping[str, Value], keys: Sequence[str]) -> str:
    """Folder name of a point: ``celsius=20_salt_mM=50`` over ``keys`` (the swept
    parameters); values are written so that they read back exactly, so distinct points
    have distinct names."""
    parts = [f"{k}={_number(point[k]) if isinstance(point[k], float) else point[k]}" for k in keys]
    return "_".join(parts) or "default"


def parse_grid(options: Sequence[str]) -> dict[str, list[str]]:
    """``["salt_mM=10,50,100", "celsius=20,80"]`` → ``{"salt_mM": ["10", "50", "100"],
    "celsius": ["20", "80"]}``; the values are checked later against the case
    (:func:`expand_grid`), which also rejects a parameter given without values."""
    grid: dict[str, list[str]] = {}
    for text in options:
        name, sep, values = text.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"--grid {text!r}: write NAME=V1,V2,... (e.g. salt_mM=10,50,100)")
        if name in grid:
            raise ValueError(f"grid {name} is given twice: list all its values in one --grid")
        items = [v.strip() for v in values.split(",")] if values.strip() else []
        if any(v == "" for v in items):
            raise ValueError(f"grid {name} = {values!r} has an empty value between commas")
        grid[name] = items
    return grid
