"""The single-collector efficiency η₀ of a clean packed bed (issue 27 §3): Brownian
trajectories through Happel's sphere-in-cell flow (:func:`deposit`), the correlation of
Tufenkji & Elimelech (2004) (:func:`tufenkji_elimelech`) and the limit without
hydrodynamic retardation or van der Waals attraction that the trajectories model
(:func:`ideal_limit`). SI units.

The dimensionless groups (Tufenkji & Elimelech 2004, Table 1), with γ = (1 − ε)^{1/3}:

- A_s = 2(1 − γ⁵)/(2 − 3γ + 3γ⁵ − 2γ⁶), Happel's porosity parameter;
- N_R = d_p/d_c, aspect ratio;
- N_Pe = U d_c/D∞, D∞ = kT/(3πμ d_p), Péclet number;
- N_vdW = A/kT, van der Waals number;
- N_A = A/(12πμ a_p² U), attraction number;
- N_G = 2 a_p² (ρ_p − ρ_f) g/(9 μ U), gravity number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from . import _core
from ._validate import finite
from .analysis import collector_efficiency

BOLTZMANN = 1.380649e-23
"""J/K."""


def happel_parameter(porosity: float) -> float:
    """A_s = 2(1 − γ⁵)/(2 − 3γ + 3γ⁵ − 2γ⁶), γ = (1 − ε)^{1/3} (Happel 1958)."""
    eps = finite("porosity", porosity, "1")
    if not 0 < eps < 1:
        raise ValueError(f"porosity must be in (0, 1) (dimensionless), got {porosity}")
    g = (1 - eps) ** (1 / 3)
    return 2 * (1 - g**5) / (2 - 3 * g + 3 * g**5 - 2 * g**6)


@dataclass(frozen=True)
class Conditions:
    """One collector and one particle size: diameters (m), porosity, approach velocity
    (m/s), temperature (K), viscosity (Pa s), densities (kg/m³), Hamaker constant (J, the
    correlation's only), gravity (m/s², along the flow)."""

    particle_diameter: float
    collector_diameter: float = 0.3e-3
    porosity: float = 0.4
    approach_velocity: float = 4.0 / 86400.0
    temperature: float = 298.0
    viscosity: float = 8.9e-4
    particle_density: float = 1050.0
    fluid_density: float = 997.0
    hamaker: float = 1e-20
    gravity: float = 9.81

    def __post_init__(self) -> None:
        for name, unit in (
            ("particle_diameter", "m"),
            ("collector_diameter", "m"),
            ("approach_velocity", "m/s"),
            ("temperature", "K"),
            ("viscosity", "Pa s"),
            ("particle_density", "kg/m^3"),
            ("fluid_density", "kg/m^3"),
            ("hamaker", "J"),
        ):
            if finite(name, getattr(self, name), unit) <= 0:
                raise ValueError(f"{name} must be > 0 {unit}, got {getattr(self, name)}")
        finite("gravity", self.gravity, "m/s^2")
        happel_parameter(self.porosity)

    @property
    def diffusivity(self) -> float:
        """Stokes–Einstein D∞ = kT/(3πμ d_p), m²/s."""
        return (
            BOLTZMANN * self.temperature / (3 * math.pi * self.viscosity * self.particle_diameter)
        )

    @property
    def cell_radius(self) -> float:
        """b = a_c/(1 − ε)^{1/3}, m."""
        return 0.5 * self.collector_diameter / (1 - self.porosity) ** (1 / 3)

    def groups(self) -> dict[str, float]:
        """A_s, N_R, N_Pe, N_vdW, N_A, N_G (module docs)."""
        a_p = 0.5 * self.particle_diameter
        kt = BOLTZMANN * self.temperature
        mu, u = self.viscosity, self.approach_velocity
        return {
            "A_s": happel_parameter(self.porosity),
            "N_R": self.particle_diameter / self.collector_diameter,
            "N_Pe": u * self.collector_diameter / self.diffusivity,
            "N_vdW": self.hamaker / kt,
            "N_A": self.hamaker / (12 * math.pi * mu * a_p**2 * u),
            "N_G": 2
            * a_p**2
            * (self.particle_density - self.fluid_density)
            * self.gravity
            / (9 * mu * u),
        }


@dataclass(frozen=True)
class Efficiency:
    """The three transport terms of η₀ and their sum."""

    diffusion: float
    interception: float
    gravity: float

    @property
    def total(self) -> float:
        return self.diffusion + self.interception + self.gravity


def tufenkji_elimelech(c: Conditions) -> Efficiency:
    """Tufenkji & Elimelech (2004), eq. 17–19, fitted to numerical solutions of the
    convective–diffusion equation in Happel's cell with hydrodynamic retardation and van
    der Waals attraction:

    η_D = 2.4 A_s^{1/3} N_R^{−0.081} N_Pe^{−0.715} N_vdW^{0.052},
    η_I = 0.55 A_s N_R^{1.675} N_A^{0.125},
    η_G = 0.22 N_R^{−0.24} N_G^{1.11} N_vdW^{0.053}.
    """
    g = c.groups()
    settling = max(g["N_G"], 0.0)
    return Efficiency(
        diffusion=2.4
        * g["A_s"] ** (1 / 3)
        * g["N_R"] ** -0.081
        * g["N_Pe"] ** -0.715
        * g["N_vdW"] ** 0.052,
        interception=0.55 * g["A_s"] * g["N_R"] ** 1.675 * g["N_A"] ** 0.125,
        gravity=0.22 * g["N_R"] ** -0.24 * settling**1.11 * g["N_vdW"] ** 0.053,
    )


def ideal_limit(c: Conditions) -> Efficiency:
    """The same three terms without retardation or van der Waals attraction, the
    physics :func:`deposit` models: Levich's boundary layer in Happel's cell, η_D =
    4.04 A_s^{1/3} N_Pe^{−2/3} (Pfeffer & Happel 1964), interception by the streamline one
    particle radius off the collector, η_I = (3/2) A_s N_R² (Yao, Habibian & O'Melia
    1971), and settling, η_G = N_G."""
    g = c.groups()
    return Efficiency(
        diffusion=4.04 * g["A_s"] ** (1 / 3) * g["N_Pe"] ** (-2 / 3),
        interception=1.5 * g["A_s"] * g["N_R"] ** 2,
        gravity=max(g["N_G"], 0.0),
    )


def time_step(c: Conditions, resolution: float = 0.1) -> float:
    """A step that resolves the approach to the collector: at one particle radius off
    its surface the flow, (3/2) A_s U a_p/a_c, moves a particle ``resolution`` radii per
    step at most, and the diffusive step √(2DΔt) is at most ``resolution`` times the
    larger of a_p and the Levich boundary-layer scale a_c N_Pe^{−1/3}, s."""
    g = c.groups()
    a_c, a_p = 0.5 * c.collector_diameter, 0.5 * c.particle_diameter
    shear = 1.5 * g["A_s"] * c.approach_velocity / a_c
    advective = resolution / shear
    length = resolution * max(a_p, a_c * g["N_Pe"] ** (-1 / 3))
    return min(advective, length**2 / (2 * c.diffusivity))


@dataclass(frozen=True)
class Deposit:
    """A deposition run's counts and η₀ with its Wilson interval (95 %)."""

    conditions: Conditions
    wall_mobility: str
    hamaker: float
    released: int
    reached: int
    passed: int
    remaining: int
    steps: int
    dt: float
    area_ratio: float
    eta: float
    lower: float
    upper: float
    reached_from: list[float] = field(repr=False)
    """The projected release radius (m) of each particle that reached the collector."""


def deposit(
    c: Conditions,
    released: int,
    release_radius: float | None = None,
    dt: float | None = None,
    max_time: float | None = None,
    seed: int = 1,
    wall_mobility: str = "off",
    hamaker: float = 0.0,
) -> Deposit:
    """Releases ``released`` particles on the upstream surface of Happel's cell
    uniformly over the projected disc of ``release_radius`` (m, default the cell radius
    b; a smaller one is unbiased only while no particle from beyond it could reach the
    collector: check ``reached_from``), follows them by the engine's Brownian integrator
    with settling (``colloidem_core::analysis::collector``) at step ``dt`` (default
    :func:`time_step`) for at most ``max_time`` (default 20 b/U), and counts those whose
    surface reaches the collector: η₀ = reached/released × R²/a_c². ``wall_mobility``
    ("off", "brenner", "bevan_prieve") retards the particle near the collector as near a
    wall, ``hamaker`` (J, ≥ 0) adds the van der Waals attraction to it; by default
    neither acts, the physics of :func:`ideal_limit`."""
    b = c.cell_radius
    r = b if release_radius is None else finite("release_radius", release_radius, "m")
    step = time_step(c) if dt is None else finite("dt", dt, "s")
    t_max = 20 * b / c.approach_velocity if max_time is None else max_time
    out = _core.collector_deposit(
        0.5 * c.collector_diameter,
        c.porosity,
        c.approach_velocity,
        0.5 * c.particle_diameter,
        c.particle_density,
        c.fluid_density,
        c.viscosity,
        c.temperature,
        c.gravity,
        int(released),
        r,
        step,
        finite("max_time", t_max, "s"),
        int(seed),
        str(wall_mobility),
        finite("hamaker", hamaker, "J"),
    )
    eta, lo, hi = collector_efficiency(out["reached"], out["released"], out["area_ratio"])
    return Deposit(
        conditions=c,
        wall_mobility=str(wall_mobility),
        hamaker=float(hamaker),
        released=out["released"],
        reached=out["reached"],
        passed=out["passed"],
        remaining=out["remaining"],
        steps=out["steps"],
        dt=step,
        area_ratio=out["area_ratio"],
        eta=eta,
        lower=lo,
        upper=hi,
        reached_from=list(out["reached_from"]),
    )


__all__ = [
    "Conditions",
    "Deposit",
    "Efficiency",
    "deposit",
    "happel_parameter",
    "ideal_limit",
    "time_step",
    "tufenkji_elimelech",
]
