"""Rough and patchy walls: a sphere's interaction with a wall carrying hemispherical
asperities or a measured height map, by surface element integration over the wall's
heights (``crates/core/src/colloid/rough.rs``), or patches of a second surface potential
(charge heterogeneity, ``crates/core/src/colloid/patchy.rs``), over many placements of the
sphere.

The interaction depends on where the sphere sits over the texture, so a rough profile is
a distribution: its mean and spread, and per placement the barrier and the bond force.
Separations are measured from first contact: the gap between the sphere and the highest
point of the wall under it (``touch`` gives, per placement, that point's height above the
base plane; for a height map the base plane is its mean).

>>> import colloidem as cd
>>> bumps = cd.roughness.Asperities(radius=20e-9, density=2e13, seed=1)
>>> p = cd.roughness.profile("aps", "pdms", cd.Water(celsius=20, millimolar=100),
...                          radius=2.1e-6, surface=bumps, placements=8, points=64)
>>> p.energy.shape
(8, 64)
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._validate import finite
from .interactions import XDLVO
from .materials import Material
from .medium import Water

__all__ = ["Asperities", "HeightMap", "Patches", "RoughProfile", "profile"]


@dataclass(frozen=True)
class Asperities:
    """Hemispherical asperities of ``radius`` b (m) at surface ``density`` (per m²),
    centred on the base plane: protrusions, or depressions with ``protrusions=False``;
    placed at random with ``seed``, or on a square lattice with ``seed=None``."""

    radius: float
    density: float
    protrusions: bool = True
    seed: int | None = 0

    def to_config(self) -> dict[str, Any]:
        if self.seed is not None and (isinstance(self.seed, bool) or self.seed < 0):
            raise ValueError(f"seed = {self.seed!r}: a non-negative int, or None for a lattice")
        return {
            "asperities": {
                "radius": finite("radius", self.radius, "m"),
                "density": finite("density", self.density, "1/m^2"),
                "protrusions": bool(self.protrusions),
                "seed": None if self.seed is None else int(self.seed),
            }
        }


@dataclass(frozen=True)
class Patches:
    """Disc-shaped patches of surface potential ``zeta`` (V) and ``radius`` (m) covering
    the area ``fraction`` of a flat wall (whose own potential is the wall material's):
    placed at random with ``seed`` (overlapping; fraction < 0.95), or on a square lattice
    with ``seed=None`` (fraction ≤ π/4). Only the double layer sees them."""

    radius: float
    fraction: float
    zeta: float
    seed: int | None = 0

    def to_config(self) -> dict[str, Any]:
        if self.seed is not None and (isinstance(self.seed, bool) or self.seed < 0):
            raise ValueError(f"seed = {self.seed!r}: a non-negative int, or None for a lattice")
        return {
            "patches": {
                "radius": finite("radius", self.radius, "m"),
                "fraction": finite("fraction", self.fraction, "1"),
                "zeta": finite("zeta", self.zeta, "V"),
                "seed": None if self.seed is None else int(self.seed),
            }
        }


@dataclass(frozen=True)
class HeightMap:
    """A measured square height map (m; an (n, n) array, e.g. from an AFM scan, rows
    along y) at ``spacing`` (m), taken as periodic; its mean is the base plane."""

    heights: ArrayLike
    spacing: float

    def to_config(self) -> dict[str, Any]:
        h = np.asarray(self.heights, dtype=np.float64)
        if h.ndim != 2 or h.shape[0] != h.shape[1]:
            raise ValueError(f"heights: a square (n, n) array, got shape {h.shape}")
        return {
            "height_map": {
                "spacing": finite("spacing", self.spacing, "m"),
                "nx": int(h.shape[0]),
                "heights": h.ravel().tolist(),
            }
        }

    @classmethod
    def from_text(cls, path: str, spacing: float, *, scale: float = 1.0) -> HeightMap:
        """A height map from a whitespace or comma separated text file of n rows of n
        heights (``#`` comments skipped), multiplied by ``scale`` (m per file unit)."""
        with open(path, encoding="utf-8") as f:
            first = next((line for line in f if line.strip() and not line.startswith("#")), "")
        delimiter = "," if "," in first else None
        return cls(np.loadtxt(path, delimiter=delimiter, comments="#") * scale, spacing)


class RoughProfile:
    """Energies (J) and forces (N, positive repels) of a sphere over a rough wall:
    ``energy`` and ``force`` (placements × separations), ``distance`` (m, the gap from
    first contact), ``placements`` (m, where the sphere's axis sat), and per placement
    ``touch`` (m, the height of first contact above the base plane), ``barrier_kT`` (NaN
    without a barrier) and ``bond_force`` (the largest attractive force, N)."""

    def __init__(self, request: dict[str, Any], raw: dict[str, Any]) -> None:
        self.request = request
        self.distance: NDArray[np.float64] = raw["distance"]
        self.placements: NDArray[np.float64] = raw["placements"]
        self.energy: NDArray[np.float64] = raw["energy"]
        self.force: NDArray[np.float64] = raw["force"]
        self.thermal_energy = float(raw["thermal_energy"])
        self.barrier_kT = np.array(  # noqa: N815 - kT is the unit's symbol
            [np.nan if b is None else b["energy_kT"] for b in raw["barrier"]]
        )
        self.barrier_distance = np.array(
            [np.nan if b is None else b["distance"] for b in raw["barrier"]]
        )
        self.bond_force: NDArray[np.float64] = raw["max_attractive_force"]
        self.touch: NDArray[np.float64] = raw["touch"]

    @property
    def mean_energy(self) -> NDArray[np.float64]:
        """The energy averaged over the placements, J."""
        return np.asarray(self.energy.mean(axis=0))

    def summary(self) -> dict[str, float]:
        """Mean, standard deviation, smallest and largest of the barrier (kT, over the
        placements that have one; the fraction that has none) and of the bond force (N)."""
        b = self.barrier_kT[np.isfinite(self.barrier_kT)]
        out = {"no_barrier_fraction": float(1 - len(b) / len(self.barrier_kT))}
        for name, v in (("barrier_kT", b), ("bond_force", self.bond_force)):
            if len(v):
                out |= {
                    f"{name}_mean": float(v.mean()),
                    f"{name}_sd": float(v.std(ddof=1)) if len(v) > 1 else 0.0,
                    f"{name}_min": float(v.min()),
                    f"{name}_max": float(v.max()),
                }
        return out

    def __repr__(self) -> str:
        s = self.summary()
        barrier = (
            f"barrier {s['barrier_kT_mean']:.4g} ± {s['barrier_kT_sd']:.2g} kT"
            if "barrier_kT_mean" in s
            else "no barrier"
        )
        return f"RoughProfile({len(self.placements)} placements, {barrier})"


def profile(
    particle: Material | str,
    wall: Material | str,
    medium: Water,
    *,
    radius: float,
    surface: Asperities | HeightMap | Patches,
    interactions: XDLVO | None = None,
    placements: int = 24,
    seed: int = 0,
    d_max: float = 100e-9,
    points: int = 200,
) -> RoughProfile:
    """The profile of ``particle`` (``radius`` m) against a ``wall`` whose surface is
    ``surface`` (asperities, a height map, or charge patches), over ``placements`` seeded
    positions of the sphere. ``interactions``
    gives the families (default :class:`XDLVO`; steric has no plate law and is refused).
    Separations are log-spaced from the closest approach to ``d_max`` (m)."""
    from .profile import _material

    if not finite("radius", radius, "m") > 0:
        raise ValueError(f"radius = {radius!r} m is out of range: valid is > 0 m")
    for name, v in (("placements", placements), ("points", points), ("seed", seed)):
        if isinstance(v, bool) or not isinstance(v, int):
            raise TypeError(f"{name}: an int, not {type(v).__name__}")
    request = {
        "profile": {
            "particle": _material(particle).to_config(),
            "radius": float(radius),
            "other": _material(wall).to_config(),
            "other_radius": None,
            "medium": medium.to_config(),
            "interactions": (interactions or XDLVO()).to_config(),
            "d_max": finite("d_max", d_max, "m"),
            "points": points,
        },
        "surface": surface.to_config(),
        "placements": placements,
        "seed": seed,
    }
    return RoughProfile(request, _core.rough_profile(json.dumps(request)))
