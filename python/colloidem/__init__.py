"""colloidem: CFD-DEM engine for colloidal fouling and backwashing of membranes.

SI units everywhere; °C and mM only through explicitly named keywords
(``Water(celsius=..., millimolar=...)``).
"""

from __future__ import annotations

from . import analysis, bc, flows, materials, walls
from ._core import __version__
from .analysis import Events
from .fluid import Coupling, Fluid, FluidGrid, PorousZone
from .interactions import DLVO, XDLVO
from .materials import Material, ZetaModel
from .medium import Water
from .profile import Extremum, Profile, hamaker_constant, profile
from .simulation import Domain, Lubrication, Microgel, Output, Simulation, Species

__all__ = [
    "DLVO",
    "Coupling",
    "Fluid",
    "FluidGrid",
    "PorousZone",
    "bc",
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
