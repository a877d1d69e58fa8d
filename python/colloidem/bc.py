"""Fluid boundary conditions (SPEC §5): velocity inlet and pressure inlet with time
schedules, fixed-pressure outlet. Faces: "x-", "x+", "y-", "y+", "z-", "z+". Faces that are
neither inlet, outlet nor periodic are no-slip walls."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from . import _repr
from ._validate import finite

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")


def _face(face: str) -> str:
    if face not in FACES:
        raise ValueError(f"face {face!r}: valid are {', '.join(FACES)}")
    return face


def schedule(value: float | Sequence[tuple[float, float]], name: str, unit: str) -> dict[str, Any]:
    """A constant, or a piecewise-linear schedule given as [(time s, value), ...]."""
    if isinstance(value, (int, float)):
        return {"times": [0.0], "values": [finite(name, value, unit)]}
    pts = list(value)
    if not pts:
        raise ValueError(f"{name} schedule is empty")
    times = [finite(f"{name} time", t, "s") for t, _ in pts]
    if any(b <= a for a, b in zip(times, times[1:], strict=False)):
        raise ValueError(f"{name} schedule times (s) must be strictly increasing, got {times}")
    return {"times": times, "values": [finite(name, v, unit) for _, v in pts]}


class VelocityInlet:
    """Mean normal velocity into the domain (m/s; negative = backwash reversal), constant
    or a schedule [(t, u), ...]."""

    def __init__(self, face: str, velocity: float | Sequence[tuple[float, float]]) -> None:
        self.face = _face(face)
        self.velocity = schedule(velocity, "velocity", "m/s")

    def __repr__(self) -> str:
        return f"VelocityInlet({self.face!r}, {_repr.schedule(self.velocity, 'm/s')})"

    def to_config(self) -> dict[str, Any]:
        return {"VelocityInlet": {"face": self.face, "velocity": self.velocity}}


class PressureInlet:
    """Prescribed pressure (Pa), constant or a schedule [(t, p), ...] (e.g. constant TMP)."""

    def __init__(self, face: str, pressure: float | Sequence[tuple[float, float]]) -> None:
        self.face = _face(face)
        self.pressure = schedule(pressure, "pressure", "Pa")

    def __repr__(self) -> str:
        return f"PressureInlet({self.face!r}, {_repr.schedule(self.pressure, 'Pa')})"

    def to_config(self) -> dict[str, Any]:
        return {"PressureInlet": {"face": self.face, "pressure": self.pressure}}


class PressureOutlet:
    """Fixed pressure (Pa) on a face."""

    def __init__(self, face: str, pressure: float = 0.0) -> None:
        self.face = _face(face)
        self.pressure = finite("pressure", pressure, "Pa")

    def __repr__(self) -> str:
        return f"PressureOutlet({self.face!r}, {self.pressure:.4g} Pa)"

    def to_config(self) -> dict[str, Any]:
        return {"PressureOutlet": {"face": self.face, "pressure": self.pressure}}
