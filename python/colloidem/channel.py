"""Convective–diffusive deposition onto the walls of a plane channel: Brownian
trajectories of non-interacting particles in plane Poiseuille flow between two perfectly
absorbing plates (:func:`deposit`), the deposition flux and local Sherwood number along
the wall, and the Lévêque solution Sh(x) = (S x²/9D)^{1/3}/Γ(4/3), S = 6ū/H, that holds
where the concentration boundary layer is thin against the channel. SI units; the run
is ``colloidem_core::analysis::channel``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import _core

if TYPE_CHECKING:
    from ._core import _ChannelDeposit as ChannelDeposit


@dataclass(frozen=True)
class Channel:
    """Plate separation ``height`` and absorbing ``length`` (m), mean velocity (m/s),
    particle diameter (m) and density (kg/m³), viscosity (Pa s), temperature (K)."""

    height: float
    length: float
    mean_velocity: float
    particle_diameter: float
    particle_density: float = 1050.0
    viscosity: float = 8.9e-4
    temperature: float = 298.15


def deposit(
    channel: Channel,
    *,
    released: int,
    dt: float,
    edges: Sequence[float] | None = None,
    max_time: float | None = None,
    seed: int = 0,
) -> ChannelDeposit:
    """Releases ``released`` particles through the inlet as a feed of uniform
    concentration and follows them (step ``dt``, s) until they deposit on a plate or
    leave at x = L, for at most ``max_time`` (s; default 20 L/ū). Returns the counts, the
    x of every deposit, and per bin of ``edges`` (m; default ten bins over 0.1 L–L) the
    local Sherwood number ``sherwood`` with its Poisson ``sherwood_error`` beside the
    Lévêque value ``leveque``."""
    if edges is None:
        edges = list(np.linspace(0.1 * channel.length, channel.length, 11))
    if max_time is None:
        max_time = 20 * channel.length / channel.mean_velocity
    return _core.channel_deposit(
        channel.height,
        channel.length,
        channel.mean_velocity,
        0.5 * channel.particle_diameter,
        channel.particle_density,
        channel.viscosity,
        channel.temperature,
        int(released),
        dt,
        max_time,
        int(seed),
        [float(e) for e in edges],
    )
