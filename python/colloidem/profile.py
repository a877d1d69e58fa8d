"""Potential profiles (SPEC §8): W(D), F(D) per family and in total, and what they mean
for deposition — barrier, minima, the force that breaks a bond."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from . import _core
from ._validate import finite
from .interactions import XDLVO
from .materials import Material
from .medium import Water
from .reports import ProfileSummary

if TYPE_CHECKING:
    from matplotlib.axes import Axes

GEOMETRIES = ("sphere-plate", "sphere-sphere")
_FAMILY_LABEL = {
    "vdw": "van der Waals",
    "edl": "double layer",
    "ab": "acid–base",
    "steric": "steric",
}
#: Colour of each family's curve in :meth:`Profile.plot` (the totals take the axes'
#: colour cycle, which begins with other colours).
FAMILY_COLOURS = {
    "vdw": "tab:purple",
    "edl": "tab:cyan",
    "ab": "tab:olive",
    "steric": "tab:brown",
}
#: A primary minimum deeper than this many times the barrier's (or the secondary
#: minimum's) scale is marked at the lower edge of an energy plot instead of setting its
#: range.
PRIMARY_IN_VIEW = 3.0


@dataclass(frozen=True)
class Extremum:
    """A point of a profile: separation (m), energy (J) and energy in kT."""

    distance: float
    energy: float
    energy_kT: float


def _kt(value: float) -> str:
    """An energy in kT for a label: four figures, powers of ten from 1e4 kT."""
    return f"{value:.3g}" if abs(value) >= 1e4 else f"{value:.4g}"


def _extremum(d: dict[str, float] | None) -> Extremum | None:
    return None if d is None else Extremum(d["distance"], d["energy"], d["energy_kT"])


class Profile:
    """A computed potential profile. Arrays are numpy (m, J, N); force > 0 is repulsive.

    Without a barrier ``barrier``, ``barrier_kT`` and ``barrier_distance`` are None (the
    HDF5 file of :meth:`save` holds NaN); minima are None when absent.
    ``primary_minimum_kT`` and ``secondary_minimum_kT`` are energies (negative for an
    attractive well) in kT.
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
    def barrier_kT(self) -> float | None:  # noqa: N802 - kT is the unit's symbol
        """Energy barrier height in kT, None if there is no barrier."""
        return None if self.barrier is None else self.barrier.energy_kT

    @property
    def barrier_distance(self) -> float | None:
        """Separation of the barrier, m, None if there is no barrier."""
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

    def summary(self) -> ProfileSummary:
        """The derived quantities as a plain dict (JSON-friendly; None where an extremum
        does not exist)."""
        # with the law's parameters, whose keys ProfileSummary lists
        summary = {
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
        return cast(ProfileSummary, summary)

    def __repr__(self) -> str:
        r = self.request
        pair = "sphere-sphere" if r.get("other_radius") is not None else "sphere-plate"
        medium = r["medium"]
        head = (
            f"{r['particle'].get('name', '?')}–{r['other'].get('name', '?')} {pair}, "
            f"a = {r['radius'] * 1e6:.3g} µm, {medium['temperature'] - 273.15:.4g} °C, "
            f"{medium['salt']:g} mM"
        )
        parts = [
            f"{name} {e.energy_kT:.4g} kT at {e.distance * 1e9:.3g} nm"
            for name, e in self.extrema()
        ]
        return f"Profile({head}: {', '.join(parts) or 'no extremum'})"

    def extrema(self) -> list[tuple[str, Extremum]]:
        """The profile's barrier, secondary and primary minimum that exist, named."""
        named = (
            ("barrier", self.barrier),
            ("secondary minimum", self.secondary_minimum),
            ("primary minimum", self.primary_minimum),
        )
        return [(name, e) for name, e in named if e is not None]

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the profile to HDF5 (``/profile``, request in ``/config``)."""
        _core.save_profile(json.dumps(self.request), os.fspath(path))

    def marked(self, what: str = "energy") -> list[tuple[str, float, float]]:
        """The points :meth:`plot` marks, as (label, D nm, value): barrier and minima in
        kT (``what="energy"``) or the largest attractive force in nN (``"force"``)."""
        if what == "force":
            if self.max_attractive_force <= 0:
                return []
            return [
                (
                    f"F_max {self.max_attractive_force * 1e9:.3g} nN",
                    self.max_attractive_force_distance * 1e9,
                    -self.max_attractive_force * 1e9,
                )
            ]
        return [
            (f"{name} {_kt(e.energy_kT)} kT", e.distance * 1e9, e.energy_kT)
            for name, e in self.extrema()
        ]

    def view(self, what: str = "energy") -> tuple[float, float]:
        """The y range (kT or nN) :meth:`plot` shows: every marked point with room for its
        label, except a primary minimum more than :data:`PRIMARY_IN_VIEW` times deeper
        than the barrier or secondary minimum (marked at the lower edge instead)."""
        if what == "force":
            f = self.force * 1e9
            span = max(float(np.max(np.abs(f))), 1e-6)
            return float(min(f.min(), 0.0)) - 0.12 * span, float(max(f.max(), 0.0)) + 0.12 * span
        wells = [e.energy_kT for e in (self.barrier, self.secondary_minimum) if e is not None]
        scale = max([abs(w) for w in wells] + [1.0])
        hi = 1.3 * self.barrier.energy_kT if self.barrier is not None else 0.25 * scale
        lo = 1.3 * self.secondary_minimum.energy_kT if self.secondary_minimum else -0.3 * scale
        primary = self.primary_minimum
        if primary is not None and (not wells or -primary.energy_kT <= PRIMARY_IN_VIEW * scale):
            lo = min(lo, 1.15 * primary.energy_kT)
            if self.barrier is None:
                hi = max(hi, -0.15 * primary.energy_kT)
        return min(lo, -1.0), max(hi, 1.0)

    def plot(
        self,
        ax: Axes | None = None,
        *,
        what: str = "energy",
        log_distance: bool = True,
        components: bool = True,
        label: str | None = None,
        annotate: bool = True,
    ) -> Axes:
        """Plots W in kT (``what="energy"``) or F in nN (``what="force"``, > 0 repulsive)
        against D in nm: the total in the axes' next colour and, with ``components``,
        each family dashed in its colour (:data:`FAMILY_COLOURS`), with a legend.
        ``annotate`` marks and labels the points of :meth:`marked`. The y range is
        :meth:`view` (the union of the views of every profile plotted on ``ax``; a primary
        minimum below it is marked at the lower edge, pointing down). Without ``ax`` a
        figure in the style of :mod:`colloidem.plots` is made (constrained layout: its
        labels stay inside a plain ``savefig``)."""
        from . import plots

        if what not in ("energy", "force"):
            raise ValueError(f"what = {what!r}: valid are 'energy', 'force'")
        if ax is None:
            _, ax = plots.figure(figsize=(6, 4.2))
        with plots.style():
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
                        color=FAMILY_COLOURS.get(name, "0.4"),
                        label=f"{label + ': ' if label else ''}{_FAMILY_LABEL.get(name, name)}",
                    )
            if log_distance:
                ax.set_xscale("log")
            lo, hi = self.view(what)
            shown = getattr(ax, "_colloidem_view", None)
            if shown is not None:
                lo, hi = min(lo, shown[0]), max(hi, shown[1])
            setattr(ax, "_colloidem_view", (lo, hi))  # noqa: B010 - the union with later calls
            ax.set_ylim(lo, hi)
            if annotate:
                x0, x1 = ax.get_xlim()
                scale = np.log if log_distance else (lambda x: x)
                for text, d, v in self.marked(what):
                    below = v < lo
                    y = lo + 0.04 * (hi - lo) if below else v
                    ax.plot(d, y, "v" if below else "o", color=line.get_color(), ms=5, zorder=4)
                    # labels stay inside the axes: left of points in the right third,
                    # below wells and points near the top, above points near the bottom
                    left = (scale(d) - scale(x0)) / (scale(x1) - scale(x0)) > 0.66
                    height = (y - lo) / (hi - lo)
                    under = height > 0.9 or (v < 0 and not below and height > 0.12)
                    ax.annotate(
                        f"{text}{' (below)' if below else ''}",
                        xy=(d, y),
                        xytext=(-6 if left else 6, -10 if under else 6),
                        textcoords="offset points",
                        ha="right" if left else "left",
                        fontsize=7,
                        color=line.get_color(),
                    )
            ax.axhline(0.0, color="0.5", lw=0.5)
            ax.set_xlabel("separation D (nm)")
            ax.set_ylabel(
                "interaction energy W (kT)" if what == "energy" else "force F (nN), > 0 repulsive"
            )
            if components or label:
                ax.legend()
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
        integration=base.integration,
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
