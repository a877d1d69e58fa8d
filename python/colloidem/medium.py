"""The medium: water at a temperature with a 1:1 salt (SPEC §3).

Every property comes from its temperature correlation in the Rust core and can be
overridden with :meth:`Water.with_`.
"""

from __future__ import annotations

import json
from typing import Any

from . import _core
from ._validate import finite

ZERO_CELSIUS = 273.15
_UNITS = {
    "viscosity": "Pa s",
    "permittivity": "1",
    "density": "kg/m^3",
    "refractive_index": "1",
    "absorption_frequency": "Hz",
    "surface_tension": "J/m^2",
    "acid_base_decay_length": "m",
}
_OVERRIDES = tuple(_UNITS)


def _one_of(a_name: str, a: float | None, b_name: str, b: float | None) -> None:
    if a is not None and b is not None:
        raise ValueError(f"give either {a_name} or {b_name}, not both")


class Water:
    """Water at one state point.

    Parameters (SI unless the keyword says otherwise):
        celsius / kelvin: temperature (°C or K), 0–100 °C; default 20 °C.
        salt_molar / millimolar / salt: 1:1 salt concentration in mol/L, mmol/L (= mol/m³)
            or mol/m³; must be > 0.
        viscosity (Pa s), permittivity (relative), density (kg/m³), refractive_index,
        absorption_frequency (Hz), surface_tension ((γ^LW, γ⁺, γ⁻) in J/m²),
        acid_base_decay_length (m): optional overrides of the correlations.

    Resolved properties: ``temperature`` (K), ``celsius``, ``salt`` (mol/m³),
    ``salt_molar``, ``viscosity``, ``permittivity``, ``density``, ``refractive_index``,
    ``absorption_frequency``, ``surface_tension``, ``acid_base_decay_length``,
    ``debye_length`` (m), ``thermal_energy`` (J).
    """

    def __init__(
        self,
        celsius: float | None = None,
        salt_molar: float | None = None,
        *,
        kelvin: float | None = None,
        millimolar: float | None = None,
        salt: float | None = None,
        **overrides: Any,
    ) -> None:
        _one_of("celsius", celsius, "kelvin", kelvin)
        if sum(x is not None for x in (salt_molar, millimolar, salt)) > 1:
            raise ValueError("give one of salt_molar (mol/L), millimolar (mM) or salt (mol/m^3)")
        if kelvin is None:
            c = 20.0 if celsius is None else finite("celsius", celsius, "°C")
            if not 0.0 <= c <= 100.0:
                raise ValueError(
                    f"celsius = {c} °C is out of range: valid is 0 to 100 °C "
                    "(range of the water correlations)"
                )
            kelvin = c + ZERO_CELSIUS
        if salt is None:
            if salt_molar is not None:
                salt = finite("salt_molar", salt_molar, "mol/L") * 1000.0
            elif millimolar is not None:
                salt = finite("millimolar", millimolar, "mM")
            else:
                raise ValueError(
                    "salt_molar (mol/L) is required: valid is > 0 mol/L (or give millimolar= in mM)"
                )
        unknown = set(overrides) - set(_OVERRIDES)
        if unknown:
            raise ValueError(
                f"unknown Water override(s) {sorted(unknown)}: valid are {', '.join(_OVERRIDES)}"
            )
        config: dict[str, Any] = {
            "temperature": finite("kelvin", kelvin, "K"),
            "salt": finite("salt", salt, "mol/m^3"),
        }
        for key, value in overrides.items():
            if value is None:
                continue
            if key == "surface_tension":
                lw, plus, minus = value
                value = {
                    "lw": finite("surface_tension.lw", lw, "J/m^2"),
                    "plus": finite("surface_tension.plus", plus, "J/m^2"),
                    "minus": finite("surface_tension.minus", minus, "J/m^2"),
                }
            else:
                value = finite(key, value, _UNITS[key])
            config[key] = value
        self._config = config
        self._overrides = {k: v for k, v in overrides.items() if v is not None}
        self._props: dict[str, Any] = json.loads(_core.water(json.dumps(config)))

    @classmethod
    def from_config(cls, config: dict[str, Any]) -> Water:
        """The water a stored configuration (:meth:`to_config`) describes."""
        args = {k: v for k, v in config.items() if k not in ("temperature", "salt")}
        if isinstance(args.get("surface_tension"), dict):
            st = args["surface_tension"]
            args["surface_tension"] = (st["lw"], st["plus"], st["minus"])
        return cls(kelvin=config["temperature"], salt=config["salt"], **args)

    def with_(self, **changes: Any) -> Water:
        """A copy with some inputs changed (celsius=, salt_molar=, or any override)."""
        args: dict[str, Any] = {"kelvin": self._config["temperature"], "salt": self._config["salt"]}
        args.update(self._overrides)
        if "celsius" in changes:
            args.pop("kelvin")
        if {"salt_molar", "millimolar"} & changes.keys():
            args.pop("salt")
        args.update(changes)
        return Water(**args)

    def to_config(self) -> dict[str, Any]:
        """The configuration as the Rust core reads it (SI)."""
        return dict(self._config)

    @property
    def temperature(self) -> float:
        """Temperature, K."""
        return float(self._props["temperature"])

    @property
    def celsius(self) -> float:
        """Temperature, °C."""
        return self.temperature - ZERO_CELSIUS

    @property
    def salt(self) -> float:
        """1:1 salt concentration, mol/m³ (= mM)."""
        return float(self._props["salt"])

    @property
    def salt_molar(self) -> float:
        """1:1 salt concentration, mol/L."""
        return self.salt / 1000.0

    @property
    def viscosity(self) -> float:
        """Dynamic viscosity, Pa s."""
        return float(self._props["viscosity"])

    @property
    def permittivity(self) -> float:
        """Relative permittivity."""
        return float(self._props["permittivity"])

    @property
    def density(self) -> float:
        """Density, kg/m³."""
        return float(self._props["density"])

    @property
    def refractive_index(self) -> float:
        """Refractive index at 589 nm."""
        return float(self._props["refractive_index"])

    @property
    def absorption_frequency(self) -> float:
        """UV absorption frequency, Hz."""
        return float(self._props["absorption_frequency"])

    @property
    def surface_tension(self) -> tuple[float, float, float]:
        """Van Oss components (γ^LW, γ⁺, γ⁻), J/m²."""
        s = self._props["surface_tension"]
        return (float(s["lw"]), float(s["plus"]), float(s["minus"]))

    @property
    def acid_base_decay_length(self) -> float:
        """Acid–base decay length λ, m."""
        return float(self._props["acid_base_decay_length"])

    @property
    def debye_length(self) -> float:
        """Debye length κ⁻¹, m."""
        return float(self._props["debye_length"])

    @property
    def thermal_energy(self) -> float:
        """kT, J."""
        return 1.380649e-23 * self.temperature

    def __repr__(self) -> str:
        return (
            f"Water(celsius={self.celsius:g}, salt_molar={self.salt_molar:g}; "
            f"viscosity={self.viscosity:.4g} Pa s, permittivity={self.permittivity:.4g}, "
            f"debye_length={self.debye_length:.4g} m)"
        )
