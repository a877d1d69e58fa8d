"""Text of the public objects' ``repr``: lengths in µm, other quantities with their unit."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def um(v: float | Sequence[float]) -> str:
    """A length or a vector of lengths (m) in µm: ``"2.1 µm"``, ``"(0, 40, 20) µm"``."""
    if isinstance(v, (int, float)):
        return f"{v * 1e6:.4g} µm"
    return "(" + ", ".join(f"{x * 1e6:.4g}" for x in v) + ") µm"


def vec(v: Sequence[float], unit: str = "") -> str:
    """A vector with an optional unit: ``"(0, 0, 1)"``, ``"(0.001, 0, 0) m/s"``."""
    text = "(" + ", ".join(f"{x:.4g}" for x in v) + ")"
    return f"{text} {unit}" if unit else text


def schedule(s: dict[str, Any], unit: str) -> str:
    """A boundary schedule (``{"times", "values"}``): ``"4.5e-3 m/s"`` when constant, else
    its values and times."""
    values, times = s["values"], s["times"]
    if len(values) == 1:
        return f"{values[0]:.4g} {unit}"
    span = f"{min(values):.4g} to {max(values):.4g} {unit}"
    return f"{len(values)} points, {span} over {times[-1]:.4g} s"
