"""Prescribed fluid fields for one-way coupling (the particles feel Stokes drag and
torque from them; the fluid does not feel the particles). SI units."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from . import _repr
from ._validate import finite


class Flow:
    """Base of the prescribed fields."""

    def to_config(self) -> Any:
        raise NotImplementedError


class Quiescent(Flow):
    """Fluid at rest: particles feel Stokes drag against their own motion."""

    def __repr__(self) -> str:
        return "Quiescent()"

    def to_config(self) -> Any:
        return "Quiescent"


class Uniform(Flow):
    """Uniform velocity (m/s)."""

    def __init__(self, velocity: Sequence[float]) -> None:
        self.velocity = [finite(f"velocity[{k}]", v, "m/s") for k, v in enumerate(velocity)]
        if len(self.velocity) != 3:
            raise ValueError("velocity must have 3 components (m/s)")

    def __repr__(self) -> str:
        return f"Uniform(velocity={_repr.vec(self.velocity, 'm/s')})"

    def to_config(self) -> Any:
        return {"Uniform": {"velocity": self.velocity}}


class Poiseuille(Flow):
    """Plane Poiseuille flow along ``axis`` between plates at ``lo`` and ``hi`` (m) on
    ``normal_axis``, mean velocity ``mean`` (m/s): u = 6 ū s (1 − s)."""

    def __init__(
        self, mean: float, lo: float, hi: float, axis: int = 0, normal_axis: int = 2
    ) -> None:
        self.mean = finite("mean", mean, "m/s")
        self.lo = finite("lo", lo, "m")
        self.hi = finite("hi", hi, "m")
        self.axis = axis
        self.normal_axis = normal_axis

    def __repr__(self) -> str:
        return (
            f"Poiseuille(mean={self.mean:.4g} m/s along {'xyz'[self.axis]}, plates at "
            f"{'xyz'[self.normal_axis]} = {_repr.um(self.lo)} and {_repr.um(self.hi)})"
        )

    def to_config(self) -> Any:
        return {
            "PlanePoiseuille": {
                "flow_axis": self.axis,
                "normal_axis": self.normal_axis,
                "lo": self.lo,
                "hi": self.hi,
                "mean": self.mean,
            }
        }


class Grid(Flow):
    """A velocity field on a regular grid of nodes, interpolated trilinearly: ``velocity``
    of shape (nx, ny, nz, 3) in m/s, node (0, 0, 0) at ``lo`` (m), ``spacing`` (m) per
    axis. Sample a Python function on the grid to prescribe any field."""

    def __init__(self, lo: Sequence[float], spacing: Sequence[float], velocity: Any) -> None:
        import numpy as np

        v = np.asarray(velocity, dtype=float)
        if v.ndim != 4 or v.shape[3] != 3 or min(v.shape[:3]) < 2:
            raise ValueError(
                "velocity must have shape (nx, ny, nz, 3) with at least 2 nodes per axis"
            )
        if not np.isfinite(v).all():
            raise ValueError("velocity (m/s) must be finite")
        self.lo = [finite(f"lo[{k}]", x, "m") for k, x in enumerate(lo)]
        self.spacing = [finite(f"spacing[{k}]", x, "m") for k, x in enumerate(spacing)]
        self.velocity = v

    def __repr__(self) -> str:
        return (
            f"Grid({'×'.join(str(n) for n in self.velocity.shape[:3])} nodes from "
            f"{_repr.um(self.lo)}, spacing {_repr.um(self.spacing)})"
        )

    def to_config(self) -> Any:
        return {
            "Grid": {
                "lo": self.lo,
                "spacing": self.spacing,
                "dims": list(self.velocity.shape[:3]),
                "velocity": self.velocity.reshape(-1, 3).tolist(),
            }
        }


class Happel(Flow):
    """Happel's (1958) sphere-in-cell Stokes flow past a spherical collector of ``radius``
    a_c (m) centred at ``centre`` (m), standing for a bed of ``porosity`` ε: the fluid
    shell reaches b = a_c/(1 − ε)^{1/3}, the approach (superficial) velocity is
    ``velocity`` (m/s, a vector). Zero inside the collector, the approach flow beyond b.
    Stream function and coefficients: ``colloidem_core::flow::happel``."""

    def __init__(
        self,
        radius: float,
        porosity: float,
        velocity: Sequence[float],
        centre: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        self.radius = finite("radius", radius, "m")
        if self.radius <= 0:
            raise ValueError(f"radius must be > 0 m, got {radius}")
        self.porosity = finite("porosity", porosity, "1")
        if not 0 < self.porosity < 1:
            raise ValueError(f"porosity must be in (0, 1) (dimensionless), got {porosity}")
        self.velocity = [finite(f"velocity[{k}]", v, "m/s") for k, v in enumerate(velocity)]
        self.centre = [finite(f"centre[{k}]", x, "m") for k, x in enumerate(centre)]
        if len(self.velocity) != 3 or len(self.centre) != 3:
            raise ValueError("velocity (m/s) and centre (m) must have 3 components")
        if not any(self.velocity):
            raise ValueError("velocity (m/s) must be non-zero")

    @property
    def cell_radius(self) -> float:
        """b = a_c/(1 − ε)^{1/3}, m."""
        return self.radius / (1.0 - self.porosity) ** (1.0 / 3.0)

    def __repr__(self) -> str:
        return (
            f"Happel(collector radius {_repr.um(self.radius)} at {_repr.um(self.centre)}, "
            f"porosity {self.porosity:.3g}, approach {_repr.vec(self.velocity, 'm/s')})"
        )

    def to_config(self) -> Any:
        return {
            "Happel": {
                "centre": self.centre,
                "radius": self.radius,
                "porosity": self.porosity,
                "velocity": self.velocity,
            }
        }
