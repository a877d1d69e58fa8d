"""colloidem: CFD-DEM engine for colloidal fouling and backwashing of membranes.

SI units everywhere; °C and mM only through explicitly named keywords
(``Water(celsius=..., millimolar=...)``).

``from colloidem import *`` takes the names of :data:`__all__`; :func:`colloidem.open`
(a run file) is left out of it, so that it does not shadow the builtin ``open``.
"""

from __future__ import annotations

from . import (
    analysis,
    bc,
    cli,
    flows,
    geometry,
    materials,
    packings,
    plan,
    plots,
    reports,
    roughness,
    sweep,
    walls,
)
from ._core import __version__
from .analysis import Events
from .fluid import Coupling, Fluid, FluidGrid, PorousZone
from .interactions import DLVO, XDLVO
from .materials import Material, ZetaModel
from .medium import Water
from .preflight import preflight
from .profile import Extremum, Profile, hamaker_constant, profile
from .protocols import Backwash, Filtration, PressureSteps
from .results import Run
from .results import open as open  # not in __all__: the builtin's name
from .simulation import Domain, Lubrication, Microgel, Output, Simulation, Species
from .timestep import suggest_timestep

__all__ = [
    "DLVO",
    "Backwash",
    "Filtration",
    "PressureSteps",
    "Run",
    "geometry",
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
    "packings",
    "plan",
    "roughness",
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
    "reports",
    "suggest_timestep",
]
