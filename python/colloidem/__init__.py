"""colloidem: CFD-DEM engine for colloidal fouling and backwashing of membranes.

SI units everywhere; °C and mM only through explicitly named keywords
(``Water(celsius=..., millimolar=...)``).
"""

from __future__ import annotations

from . import analysis, bc, cli, flows, geometry, materials, plots, sweep, walls
from ._core import __version__
from .analysis import Events
from .fluid import Coupling, Fluid, FluidGrid, PorousZone
from .interactions import DLVO, XDLVO
from .materials import Material, ZetaModel
from .medium import Water
from .preflight import preflight
from .profile import Extremum, Profile, hamaker_constant, profile
from .protocols import Backwash, Filtration, PressureSteps
from .results import Run, open
from .simulation import Domain, Lubrication, Microgel, Output, Simulation, Species

__all__ = [
    "DLVO",
    "Backwash",
    "Filtration",
    "PressureSteps",
    "Run",
    "geometry",
    "open",
    "plots",
    "preflight",
    "Coupling",
    "Fluid",
    "FluidGrid",
    "PorousZone",
    "bc",
    "cli",
    "sweep",
    "Domain",
    "Events",
    "analysis",
    "Lubrication",
    "Microgel",
    "Output",
    "Simulation",
    "Species",
    "flows",
    "walls",
    "XDLVO",
    "Extremum",
    "Material",
    "Profile",
    "Water",
    "ZetaModel",
    "__version__",
    "hamaker_constant",
    "materials",
    "profile",
]
