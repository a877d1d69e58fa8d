"""Checks made before a value crosses into Rust (JSON has no NaN or infinity)."""

from __future__ import annotations

import math
from typing import Any


def finite(name: str, value: Any, unit: str) -> float:
    """``value`` as a float, or a ValueError naming the parameter, unit and valid range."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in {unit}, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} = {x} {unit} is out of range: valid is a finite number")
    return x
