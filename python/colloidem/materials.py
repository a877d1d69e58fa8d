"""Material library (SPEC §4): anionic and cationic polystyrene, PDMS, polyamide.

``get(name)`` returns a built-in :class:`Material`; every number can be changed with
:meth:`Material.with_`, and user materials are made with :class:`Material` directly (or
registered under a name with :func:`register`). Water, the medium, is
:class:`colloidem.Water`.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from typing import Any

from . import _core
from ._validate import finite

# keyword → path in the core's JSON, unit (for messages and docs)
_FIELDS: dict[str, tuple[tuple[str, ...], str]] = {
    "absorption_frequency": (("optical", "absorption_frequency"), "Hz"),
    "permittivity": (("optical", "permittivity"), "1"),
    "refractive_index": (("optical", "refractive_index"), "1"),
    "dn_dt": (("optical", "dn_dt"), "1/K"),
    "gamma_lw": (("surface_tension", "lw"), "J/m^2"),
    "gamma_plus": (("surface_tension", "plus"), "J/m^2"),
    "gamma_minus": (("surface_tension", "minus"), "J/m^2"),
    "young": (("mechanical", "young"), "Pa"),
    "poisson": (("mechanical", "poisson"), "1"),
    "restitution": (("mechanical", "restitution"), "1"),
    "friction": (("mechanical", "friction"), "1"),
    "rolling_friction": (("mechanical", "rolling_friction"), "1"),
    "density": (("mechanical", "density"), "kg/m^3"),
}


@dataclass(frozen=True)
class ZetaModel:
    """ζ(c, T) = (α1 + α2 log10(c / 1 M)) (1 + β (T − T0)) mV (SPEC §3).

    alpha1, alpha2 in mV, beta in 1/K, t0 in K.
    """

    alpha1: float
    alpha2: float
    beta: float
    t0: float

    def to_config(self) -> dict[str, Any]:
        return {
            "log_linear": {
                "alpha1": self.alpha1,
                "alpha2": self.alpha2,
                "beta": self.beta,
                "t0": self.t0,
            }
        }


def _zeta_config(zeta: float | ZetaModel) -> dict[str, Any]:
    if isinstance(zeta, ZetaModel):
        return zeta.to_config()
    return {"fixed": finite("zeta", zeta, "V")}


class Material:
    """A solid (particle or wall) with optics, van Oss components, zeta model and mechanics.

    Keywords (SI): name; absorption_frequency (Hz), permittivity, refractive_index (at
    20 °C), dn_dt (1/K); gamma_lw, gamma_plus, gamma_minus (J/m²); zeta (V, fixed) or a
    :class:`ZetaModel`; titration (mol/kg, optional: surface potential from Grahame);
    young (Pa), poisson (−1 < ν < 0.5), restitution (0 < e ≤ 1), friction,
    rolling_friction (≥ 0), density (kg/m³). All are required except titration.
    """

    absorption_frequency: float
    permittivity: float
    refractive_index: float
    dn_dt: float
    gamma_lw: float
    gamma_plus: float
    gamma_minus: float
    young: float
    poisson: float
    restitution: float
    friction: float
    rolling_friction: float
    density: float

    def __init__(
        self,
        name: str,
        *,
        zeta: float | ZetaModel,
        titration: float | None = None,
        **fields: float,
    ) -> None:
        missing = set(_FIELDS) - set(fields)
        if missing:
            raise ValueError(f"material {name!r} is missing {', '.join(sorted(missing))}")
        data: dict[str, Any] = {
            "name": name,
            "optical": {},
            "surface_tension": {},
            "mechanical": {},
            "zeta": _zeta_config(zeta),
            "titration": None if titration is None else finite("titration", titration, "mol/kg"),
        }
        self._data = _validated(_apply(data, fields))

    @classmethod
    def from_config(cls, data: dict[str, Any]) -> Material:
        """The material a stored configuration (:meth:`to_config`) describes."""
        return cls._from_config(copy.deepcopy(data))

    @classmethod
    def _from_config(cls, data: dict[str, Any]) -> Material:
        m = cls.__new__(cls)
        m._data = _validated(data)
        return m

    def with_(self, **changes: Any) -> Material:
        """A copy with some numbers changed, e.g. ``with_(zeta=-37e-3, young=3.6e6)``."""
        data = copy.deepcopy(self._data)
        if "name" in changes:
            data["name"] = str(changes.pop("name"))
        if "zeta" in changes:
            data["zeta"] = _zeta_config(changes.pop("zeta"))
        if "titration" in changes:
            t = changes.pop("titration")
            data["titration"] = None if t is None else finite("titration", t, "mol/kg")
        return Material._from_config(_apply(data, changes))

    def to_config(self) -> dict[str, Any]:
        """The material as the Rust core reads it (SI)."""
        return copy.deepcopy(self._data)

    @property
    def name(self) -> str:
        return str(self._data["name"])

    @property
    def zeta(self) -> float | ZetaModel:
        """The fixed zeta potential (V) or the ζ(c, T) model."""
        z = self._data["zeta"]
        if "fixed" in z:
            return float(z["fixed"])
        return ZetaModel(**z["log_linear"])

    @property
    def titration(self) -> float | None:
        """Titration equivalence, mol/kg (None: zeta model gives the potential)."""
        t = self._data.get("titration")
        return None if t is None else float(t)

    def __getattr__(self, key: str) -> float:
        if key.startswith("_") or key not in _FIELDS:
            raise AttributeError(key)
        section, field = _FIELDS[key][0]
        return float(self._data[section][field])

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Material) and self._data == other._data

    def __hash__(self) -> int:
        return hash(json.dumps(self._data, sort_keys=True))

    def __repr__(self) -> str:
        zeta = f"{self.zeta:.4g} V" if isinstance(self.zeta, (int, float)) else repr(self.zeta)
        return (
            f"Material({self.name!r}, zeta={zeta}, young={self.young:.4g} Pa, "
            f"density={self.density:.4g} kg/m^3)"
        )


def _apply(data: dict[str, Any], fields: dict[str, Any]) -> dict[str, Any]:
    for key, value in fields.items():
        if key not in _FIELDS:
            valid = ", ".join(["name", "zeta", "titration", *_FIELDS])
            raise ValueError(f"unknown material property {key!r}: valid are {valid}")
        (section, field), unit = _FIELDS[key]
        data[section][field] = finite(f"{data['name']}.{key}", value, unit)
    return data


def _validated(data: dict[str, Any]) -> dict[str, Any]:
    result: dict[str, Any] = json.loads(_core.validate_material(json.dumps(data)))
    return result


_REGISTRY: dict[str, Material] = {}


def register(material: Material) -> None:
    """Makes ``get(material.name)`` return ``material`` (user library, this process)."""
    _REGISTRY[material.name.lower()] = material


def names() -> list[str]:
    """Names of the built-in and registered materials."""
    return [*_core.material_names(), *sorted(_REGISTRY)]


def get(name: str) -> Material:
    """A material by name: "aps", "cps", "pdms", "pa" (aliases "polyamide",
    "polydimethylsiloxane", ...), or one registered with :func:`register`."""
    key = name.strip().lower()
    if key in _REGISTRY:
        return _REGISTRY[key]
    if key == "water":
        raise ValueError(
            "water is the medium, not a solid: use colloidem.Water(celsius=..., salt_molar=...)"
        )
    return Material._from_config(json.loads(_core.material(name)))


def aps() -> Material:
    """Anionic polystyrene (SPEC §4)."""
    return get("aps")


def cps() -> Material:
    """Cationic polystyrene (SPEC §4)."""
    return get("cps")


def pdms(**changes: Any) -> Material:
    """Polydimethylsiloxane (SPEC §4), optionally with changes (e.g. ``young=8.7e6``)."""
    return get("pdms").with_(**changes) if changes else get("pdms")


def polyamide() -> Material:
    """Polyamide (SPEC §4)."""
    return get("pa")
