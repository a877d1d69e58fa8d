"""Units of case parameters: a value given as ``"0.01M"`` or ``"20degC"`` is converted to
the unit its parameter declares (``mM``, ``degC``, ...) before a sweep is submitted.

Each unit is a scale and an offset to the SI unit of its quantity,
``si = value * scale + offset`` (only temperatures have an offset), so converting from
unit ``u`` to unit ``p`` of the same quantity is ``(v * s_u + o_u - o_p) / s_p``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_MICRO = ("u", "µ", "μ")  # ASCII u, micro sign U+00B5, Greek mu U+03BC


@dataclass(frozen=True)
class Unit:
    """One spelling of a unit: its quantity, and ``si = value * scale + offset``."""

    quantity: str
    scale: float
    offset: float = 0.0


def _table() -> dict[str, Unit]:
    t: dict[str, Unit] = {}

    def add(quantity: str, scale: float, *names: str, offset: float = 0.0) -> None:
        for n in names:
            t[n] = Unit(quantity, scale, offset)

    add("dimensionless", 1.0, "1", "")
    add("dimensionless", 0.01, "%")
    add("temperature", 1.0, "degC", "°C", "C", offset=273.15)
    add("temperature", 1.0, "K")
    # concentration, SI mol/m³ (= mM)
    add("concentration", 1000.0, "M", "mol/L", "mol/l")
    add("concentration", 1.0, "mM", "mmol/L", "mmol/l", "mol/m3", "mol/m^3", "mol/m³")
    for mu in _MICRO:
        add("concentration", 1e-3, f"{mu}M", f"{mu}mol/L")
    # length, m
    add("length", 1.0, "m")
    add("length", 1e-2, "cm")
    add("length", 1e-3, "mm")
    for mu in _MICRO:
        add("length", 1e-6, f"{mu}m")
    add("length", 1e-9, "nm")
    add("length", 1e-10, "Å", "angstrom")
    # velocity, m/s
    add("velocity", 1.0, "m/s")
    add("velocity", 1e-3, "mm/s")
    for mu in _MICRO:
        add("velocity", 1e-6, f"{mu}m/s")
    # pressure and elastic modulus, Pa
    add("pressure", 1.0, "Pa")
    add("pressure", 1e2, "hPa", "mbar")
    add("pressure", 1e3, "kPa")
    add("pressure", 1e5, "bar")
    add("pressure", 1e6, "MPa")
    add("pressure", 1e9, "GPa")
    # time, s
    add("time", 1.0, "s")
    add("time", 1e-3, "ms")
    for mu in _MICRO:
        add("time", 1e-6, f"{mu}s")
    add("time", 1e-9, "ns")
    add("time", 60.0, "min")
    add("time", 3600.0, "h")
    # energy, J; surface energy, J/m²; electric potential, V
    add("energy", 1.0, "J")
    add("energy", 1e-21, "zJ")
    for sq in ("m2", "m^2", "m²"):
        add("surface energy", 1.0, f"J/{sq}")
        add("surface energy", 1e-3, f"mJ/{sq}")
    add("potential", 1.0, "V")
    add("potential", 1e-3, "mV")
    return t


UNITS: dict[str, Unit] = _table()

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def unit(name: str) -> Unit:
    """The :class:`Unit` spelled ``name``, or a ValueError listing the known spellings."""
    try:
        return UNITS[name]
    except KeyError:
        known = ", ".join(sorted(n for n in UNITS if n))
        raise ValueError(f"unknown unit {name!r}: known are {known}") from None


def same_quantity(quantity: str) -> list[str]:
    """The spellings of every unit of ``quantity`` (for error messages)."""
    return [n for n, u in UNITS.items() if u.quantity == quantity and n]


def split_number(text: str) -> tuple[float, str] | None:
    """``"0.01M"`` → ``(0.01, "M")``; ``"20"`` → ``(20.0, "")``; None if no leading number."""
    m = _NUMBER.match(text)
    if m is None:
        return None
    return float(m.group(1)), m.group(2)


def convert(value: float, source: str, target: str) -> float:
    """``value`` in unit ``source`` expressed in unit ``target`` (same quantity)."""
    s, t = unit(source), unit(target)
    if s.quantity != t.quantity:
        raise ValueError(f"unit {source!r} is a {s.quantity}, not a {t.quantity}")
    if source == target:
        return value
    return (value * s.scale + s.offset - t.offset) / t.scale
