"""The finite-volume fluid (SPEC §5): grid, boundary conditions, porous zones, and the
coupling settings of a CFD-DEM run. SI units."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _core, _repr
from ._validate import finite
from .bc import PressureInlet, PressureOutlet, VelocityInlet
from .medium import Water
from .walls import Wall

DRAG_LAWS = ("stokes", "schiller_naumann", "gidaspow", "gidaspow_blended", "di_felice", "beetstra")


def _cells(k: int, n: Any) -> int:
    """A cell count: a whole number (4.5 cells was silently 4)."""
    try:
        whole = int(n)
        exact = whole == n
    except (TypeError, ValueError, OverflowError):
        exact = False
    if not exact:
        raise ValueError(f"cells[{k}] = {n!r} is out of range: valid is a whole number >= 1")
    return whole


@dataclass(frozen=True)
class FluidGrid:
    """A uniform Cartesian grid from ``lo`` to ``hi`` (m) with ``cells`` per axis."""

    lo: Sequence[float]
    hi: Sequence[float]
    cells: Sequence[int]
    periodic: Sequence[bool] = (False, False, False)

    def __repr__(self) -> str:
        cell = [(b - a) / n for a, b, n in zip(self.lo, self.hi, self.cells, strict=False)]
        periodic = "".join(a for a, p in zip("xyz", self.periodic, strict=False) if p)
        return (
            f"FluidGrid(lo={_repr.um(self.lo)}, hi={_repr.um(self.hi)}, "
            f"cells={tuple(self.cells)}, cell={_repr.um(cell)}"
            f"{f', periodic in {periodic}' if periodic else ''})"
        )

    def to_config(self) -> dict[str, Any]:
        return {
            "lo": [finite("grid.lo", x, "m") for x in self.lo],
            "hi": [finite("grid.hi", x, "m") for x in self.hi],
            "cells": [_cells(k, n) for k, n in enumerate(self.cells)],
            "periodic": [bool(p) for p in self.periodic],
        }


@dataclass(frozen=True)
class PorousZone:
    """A Darcy zone (e.g. the membrane) over the box [lo, hi] (m) with total hydraulic
    resistance ``resistance`` (1/m) across its thickness: Δp = η R u_s."""

    lo: Sequence[float]
    hi: Sequence[float]
    resistance: float

    def __repr__(self) -> str:
        return (
            f"PorousZone(lo={_repr.um(self.lo)}, hi={_repr.um(self.hi)}, "
            f"resistance={self.resistance:.4g} 1/m)"
        )

    def to_config(self) -> dict[str, Any]:
        return {
            "lo": [finite("porous.lo", x, "m") for x in self.lo],
            "hi": [finite("porous.hi", x, "m") for x in self.hi],
            "resistance": finite("resistance", self.resistance, "1/m"),
        }


@dataclass(frozen=True)
class Coupling:
    """CFD-DEM coupling: a fluid step every ``every`` DEM steps (None: from the time
    scales, a tenth of the shorter of the cell's viscous time ρh²/η and the inlet's
    convective time h/U; see :meth:`interval`), the ``drag`` law, the
    ``voidage`` method ("divided" or "centre"), the cells' ``min_voidage``, an optional
    conservative ``smoothing_length`` (m) with its ``smoothing_scheme`` ("implicit": one
    implicit diffusion step, SPEC §5; "explicit": the same diffusion in explicit steps
    with positive weights, a near-Gaussian kernel of the same spread 2λ² per axis at a
    quarter of the passes), and the self-induced velocity correction (the
    drag law sees the fluid velocity without the particle's own disturbance: right for
    suspensions in cells ≥ d; dense beds in cells of about d are outside its range and
    refused, so it is off by default). ``follow_inlet=(cfl, max_interval)``: the fluid
    steps by the largest multiple of ``every`` DEM steps, at most ``max_interval`` (s),
    over which the fastest velocity-inlet speed crosses at most ``cfl`` of the smallest
    cell, so a stepped schedule takes long fluid steps while its inlet is slow (the
    exchanges due inside are skipped; None: every ``every``)."""

    every: int | None = 100
    drag: str = "gidaspow"
    voidage: str = "divided"
    min_voidage: float = 0.1
    smoothing_length: float | None = None
    smoothing_scheme: str = "implicit"
    markers: int = 29
    self_induced_correction: bool = False
    follow_inlet: tuple[float, float] | None = None

    def __repr__(self) -> str:
        every = "automatic" if self.every is None else f"{self.every} DEM steps"
        smoothing = (
            "off"
            if self.smoothing_length is None
            else f"{_repr.um(self.smoothing_length)} ({self.smoothing_scheme})"
        )
        return (
            f"Coupling(every={every}, drag={self.drag!r}, voidage={self.voidage!r}, "
            f"min_voidage={self.min_voidage:g}, smoothing={smoothing}, "
            f"self_induced_correction={self.self_induced_correction}"
            + ("" if self.follow_inlet is None else f", follow_inlet={self.follow_inlet}")
            + ")"
        )

    def interval(self, fluid_config: dict[str, Any], dt: float) -> int:
        """DEM steps per fluid step for a fluid (its configuration) at DEM step ``dt`` (s):
        ``every``, or the automatic interval of the Rust coupling (``every=None``)."""
        if self.every is not None:
            return int(self.every)
        return int(_core.automatic_interval(json.dumps(fluid_config), float(dt)))

    def to_config(self) -> dict[str, Any]:
        if self.drag not in DRAG_LAWS:
            raise ValueError(f"drag = {self.drag!r}: valid are {', '.join(DRAG_LAWS)}")
        if self.voidage not in ("divided", "centre"):
            raise ValueError(f"voidage = {self.voidage!r}: valid are 'divided', 'centre'")
        if self.smoothing_scheme not in ("implicit", "explicit"):
            raise ValueError(
                f"smoothing_scheme = {self.smoothing_scheme!r}: valid are 'implicit', 'explicit'"
            )
        if self.every is not None and int(self.every) < 1:
            raise ValueError(
                f"every = {self.every} DEM steps is out of range: valid is >= 1 (None: automatic)"
            )
        method: Any = (
            "centre" if self.voidage == "centre" else {"divided": {"markers": int(self.markers)}}
        )
        out: dict[str, Any] = {
            "every": 0 if self.every is None else int(self.every),
            "drag": self.drag,
            "voidage": method,
            "min_voidage": finite("min_voidage", self.min_voidage, "1"),
            "smoothing_length": None
            if self.smoothing_length is None
            else finite("smoothing_length", self.smoothing_length, "m"),
            "smoothing_scheme": self.smoothing_scheme,
            "self_induced_correction": bool(self.self_induced_correction),
        }
        if self.follow_inlet is not None:
            cfl, longest = self.follow_inlet
            out["follow_inlet"] = {
                "cfl": finite("follow_inlet cfl", cfl, "1"),
                "max_interval": finite("follow_inlet max_interval", longest, "s"),
            }
        return out


class Fluid:
    """The fluid solver on ``grid`` for ``medium`` with walls (solid cells), an inlet, an
    outlet and porous zones. Use it alone (``solve_steady``, ``step``) or pass it to
    :class:`colloidem.Simulation` with a :class:`Coupling`."""

    def __init__(
        self,
        grid: FluidGrid,
        medium: Water,
        *,
        walls: Sequence[Wall] = (),
        inlet: VelocityInlet | PressureInlet | None = None,
        outlet: PressureOutlet | None = None,
        porous: Sequence[PorousZone] = (),
        body_force: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        if inlet is not None and not isinstance(inlet, (VelocityInlet, PressureInlet)):
            raise ValueError(
                f"inlet = {type(inlet).__name__} on {getattr(inlet, 'face', '?')}: valid are "
                "VelocityInlet (m/s) or PressureInlet (Pa); an outlet goes in outlet="
            )
        if outlet is not None and not isinstance(outlet, PressureOutlet):
            raise ValueError(
                f"outlet = {type(outlet).__name__} on {getattr(outlet, 'face', '?')}: valid is "
                "PressureOutlet (Pa); an inlet goes in inlet="
            )
        boundaries = [b.to_config() for b in (inlet, outlet) if b is not None]
        self.grid = grid
        self.config: dict[str, Any] = {
            "grid": grid.to_config(),
            "viscosity": medium.viscosity,
            "density": medium.density,
            "boundaries": boundaries,
            "porous": [z.to_config() for z in porous],
            "body_force": [finite("body_force", f, "N/m^3") for f in body_force],
        }
        self.walls_config = [w.to_config() for w in walls]
        self._fluid = _core.Fluid(json.dumps(self.config), json.dumps(self.walls_config))

    def __repr__(self) -> str:
        parts = []
        for b in self.config["boundaries"]:
            kind, spec = next(iter(b.items()))
            if kind == "VelocityInlet":
                parts.append(
                    f"velocity inlet {spec['face']} {_repr.schedule(spec['velocity'], 'm/s')}"
                )
            elif kind == "PressureInlet":
                parts.append(
                    f"pressure inlet {spec['face']} {_repr.schedule(spec['pressure'], 'Pa')}"
                )
            else:
                parts.append(f"outlet {spec['face']} {spec['pressure']:.4g} Pa")
        if self.config["porous"]:
            parts.append(f"{len(self.config['porous'])} porous zone(s)")
        if self.walls_config:
            parts.append(f"{len(self.walls_config)} wall(s)")
        return (
            f"Fluid({self.grid!r}, viscosity={self.config['viscosity']:.4g} Pa s, "
            f"density={self.config['density']:.4g} kg/m^3"
            f"{', ' + ', '.join(parts) if parts else ''})"
        )

    def solve_steady(self, tol: float = 1e-8, max_iterations: int = 10_000) -> dict[str, Any]:
        """Iterates to the steady state; returns the solver's report."""
        report: dict[str, Any] = json.loads(
            self._fluid.solve_steady(float(tol), int(max_iterations))
        )
        return report

    def step(self, dt: float, time: float = 0.0) -> dict[str, Any]:
        """One transient step of ``dt`` (s) at ``time`` (s, for the schedules)."""
        report: dict[str, Any] = json.loads(self._fluid.step(finite("dt", dt, "s"), float(time)))
        return report

    @property
    def velocity(self) -> NDArray[np.float64]:
        """Cell-centred interstitial velocity (nx, ny, nz, 3), m/s."""
        return self._fluid.velocity()

    @property
    def pressure(self) -> NDArray[np.float64]:
        """Cell-centred pressure (nx, ny, nz), Pa."""
        return self._fluid.pressure()

    @property
    def voidage(self) -> NDArray[np.float64]:
        """Void fraction (nx, ny, nz)."""
        return self._fluid.voidage()

    @property
    def solid(self) -> NDArray[np.bool_]:
        """Solid (wall) cells (nx, ny, nz)."""
        return self._fluid.solid()

    def pressure_drop(self) -> float:
        """Mean inlet-face minus mean outlet-face pressure, Pa."""
        return float(self._fluid.pressure_drop())

    def superficial_velocity(self) -> float:
        """Flow rate through the outlet face over its area, m/s."""
        return float(self._fluid.superficial_velocity())
