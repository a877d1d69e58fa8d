"""Potential profiles (SPEC §8): W(D), F(D) per family and in total, and what they mean
for deposition — barrier, minima, the force that breaks a bond."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from ._validate import finite
from .interactions import XDLVO
from .materials import Material
from .medium import Water

if TYPE_CHECKING:
    from matplotlib.axes import Axes

GEOMETRIES = ("sphere-plate", "sphere-sphere")
_FAMILY_LABEL = {
    "vdw": "van der Waals",
    "edl": "double layer",
    "ab": "acid–base",
    "steric": "steric",
}


@dataclass(frozen=True)
class Extremum:
    """A point of a profile: separation (m), energy (J) and energy in kT."""

    distance: float
    energy: float
    energy_kT: float


def _extremum(d: dict[str, float] | None) -> Extremum | None:
    return None if d is None else Extremum(d["distance"], d["energy"], d["energy_kT"])


class Profile:
    """A computed potential profile. Arrays are numpy (m, J, N); force > 0 is repulsive.

    ``barrier_kT`` is 0.0 when there is no barrier (``barrier_distance`` is then None);
    minima are None when absent. ``primary_minimum_kT`` and ``secondary_minimum_kT`` are
    energies (negative for an attractive well) in kT.
    """

    def __init__(self, request: dict[str, Any], data: dict[str, Any]) -> None:
        self.request = request
        self.distance: NDArray[np.float64] = data["distance"]
        self.energy: NDArray[np.float64] = data["energy"]
        self.force: NDArray[np.float64] = data["force"]
        self.components: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] = {
            _PUBLIC_NAME.get(k, k): v for k, v in data["components"].items()
        }
        self.thermal_energy: float = data["thermal_energy"]
        self.viscosity: float = data["viscosity"]
        self.barrier = _extremum(data["barrier"])
        self.secondary_minimum = _extremum(data["secondary_minimum"])
        self.primary_minimum = _extremum(data["primary_minimum"])
        self.max_attractive_force: float = data["max_attractive_force"]
        self.max_attractive_force_distance: float = data["max_attractive_force_distance"]
        self.secondary_max_attractive_force: float = data["secondary_max_attractive_force"]
        self.stokes_velocity: float = data["stokes_velocity"]
        self.parameters: dict[str, Any] = json.loads(data["parameters"])

    @property
    def barrier_kT(self) -> float:  # noqa: N802 - kT is the unit's symbol
        """Energy barrier height in kT (0.0 without barrier)."""
        return 0.0 if self.barrier is None else self.barrier.energy_kT

    @property
    def barrier_distance(self) -> float | None:
        """Separation of the barrier, m."""
        return None if self.barrier is None else self.barrier.distance

    @property
    def secondary_minimum_kT(self) -> float | None:  # noqa: N802
        """Energy of the secondary minimum in kT (negative), None if there is none."""
        return None if self.secondary_minimum is None else self.secondary_minimum.energy_kT

    @property
    def secondary_minimum_distance(self) -> float | None:
        """Separation of the secondary minimum, m."""
        return None if self.secondary_minimum is None else self.secondary_minimum.distance

    @property
    def primary_minimum_kT(self) -> float | None:  # noqa: N802
        """Energy of the primary minimum in kT, None if repulsion reaches contact."""
        return None if self.primary_minimum is None else self.primary_minimum.energy_kT

    @property
    def hamaker(self) -> float:
        """Hamaker constant used, J."""
        return float(self.parameters["hamaker"])

    @property
    def debye_length(self) -> float:
        """Debye length, m."""
        return float(self.parameters["debye_length"])

    def summary(self) -> dict[str, Any]:
        """The derived quantities as a plain dict (JSON-friendly)."""
        return {
            "barrier_kT": self.barrier_kT,
            "barrier_distance": self.barrier_distance,
            "secondary_minimum_kT": self.secondary_minimum_kT,
            "secondary_minimum_distance": self.secondary_minimum_distance,
            "primary_minimum_kT": self.primary_minimum_kT,
            "max_attractive_force": self.max_attractive_force,
            "secondary_max_attractive_force": self.secondary_max_attractive_force,
            "stokes_velocity": self.stokes_velocity,
            **self.parameters,
        }

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the profile to HDF5 (``/profile``, request in ``/config``)."""
        _core.save_profile(json.dumps(self.request), os.fspath(path))

    def plot(
        self,
        ax: Axes | None = None,
        *,
        what: str = "energy",
        log_distance: bool = True,
        components: bool = True,
        label: str | None = None,
    ) -> Axes:
        """Plots W/kT (``what="energy"``) or F in nN (``what="force"``) against D in nm."""
        import matplotlib.pyplot as plt

        if what not in ("energy", "force"):
            raise ValueError(f"what = {what!r}: valid are 'energy', 'force'")
        if ax is None:
            _, ax = plt.subplots()
        d_nm = self.distance * 1e9

        def scaled(y: NDArray[np.float64]) -> NDArray[np.float64]:
            return y / self.thermal_energy if what == "energy" else y * 1e9

        total = self.energy if what == "energy" else self.force
        (line,) = ax.plot(d_nm, scaled(total), lw=2, label=label or "total")
        if components:
            for name, (w, f) in self.components.items():
                ax.plot(
                    d_nm,
                    scaled(w if what == "energy" else f),
                    lw=1,
                    ls="--",
                    color=line.get_color(),
                    alpha=0.6,
                    label=f"{label + ': ' if label else ''}{_FAMILY_LABEL.get(name, name)}",
                )
        if log_distance:
            ax.set_xscale("log")
        ax.axhline(0.0, color="0.5", lw=0.5)
        ax.set_xlabel("separation D (nm)")
        ax.set_ylabel("W / kT" if what == "energy" else "F (nN), > 0 repulsive")
        return ax


_PUBLIC_NAME = {"acid_base": "ab"}


def _material(m: Material | str) -> Material:
    if isinstance(m, str):
        from .materials import get

        return get(m)
    return m


def profile(
    particle: Material | str,
    other: Material | str,
    medium: Water,
    *,
    radius: float,
    geometry: str = "sphere-plate",
    other_radius: float | None = None,
    interactions: XDLVO | None = None,
    hamaker: float | None = None,
    hamaker_form: str | None = None,
    closest_approach: float | None = None,
    decay_length: float | None = None,
    families: tuple[str, ...] | list[str] | None = None,
    d_max: float = 100e-9,
    points: int = 4000,
) -> Profile:
    """The interaction profile of ``particle`` (radius m) against ``other`` in ``medium``.

    geometry "sphere-plate" treats ``other`` as a flat wall; "sphere-sphere" as a second
    particle of ``other_radius`` (default: the same radius). ``interactions`` gives the
    families and their settings (default :class:`XDLVO`); ``hamaker``, ``hamaker_form``,
    ``closest_approach``, ``decay_length`` and ``families`` override single settings.
    Separations are log-spaced from the closest approach to ``d_max`` (m).
    """
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry = {geometry!r}: valid are {', '.join(GEOMETRIES)}")
    if not finite("radius", radius, "m") > 0:
        raise ValueError(f"radius = {radius!r} m is out of range: valid is > 0 m")
    if other_radius is not None and not finite("other_radius", other_radius, "m") > 0:
        raise ValueError(f"other_radius = {other_radius!r} m is out of range: valid is > 0 m")
    base = interactions or XDLVO()
    spec = XDLVO(
        closest_approach=closest_approach
        if closest_approach is not None
        else base.closest_approach,
        hamaker_pp=base.hamaker_pp,
        hamaker_pw=base.hamaker_pw,
        hamaker_form=hamaker_form or base.hamaker_form,
        decay_length=decay_length if decay_length is not None else base.decay_length,
        scale_pp=base.scale_pp,
        scale_pw=base.scale_pw,
        family_scale=base.family_scale,
        steric=base.steric,
        families=tuple(families) if families is not None else base.families,
    )
    if hamaker is not None:
        if geometry == "sphere-sphere":
            spec.hamaker_pp = finite("hamaker", hamaker, "J")
        else:
            spec.hamaker_pw = finite("hamaker", hamaker, "J")
    sphere = geometry == "sphere-sphere"
    request = {
        "particle": _material(particle).to_config(),
        "radius": float(radius),
        "other": _material(other).to_config(),
        "other_radius": (float(other_radius) if other_radius is not None else float(radius))
        if sphere
        else None,
        "medium": medium.to_config(),
        "interactions": spec.to_config(),
        "d_max": finite("d_max", d_max, "m"),
        "points": int(points),
    }
    return Profile(request, _core.profile(json.dumps(request)))


def hamaker_constant(m1: Material | str, m2: Material | str, medium: Water) -> float:
    """Lifshitz Hamaker constant (J) of two materials across water at its temperature."""
    return float(
        _core.hamaker_constant(
            json.dumps(_material(m1).to_config()),
            json.dumps(_material(m2).to_config()),
            json.dumps(medium.to_config()),
        )
    )
