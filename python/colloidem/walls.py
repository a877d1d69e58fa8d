"""Walls (SPEC §6): planes, solid boxes, square pillars, cylinders and triangle meshes
from STL. Each wall carries a material for its contact and colloid laws. SI units."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _repr
from ._validate import finite
from .materials import Material


def _vec(name: str, v: Sequence[float], unit: str) -> list[float]:
    if len(v) != 3:
        raise ValueError(f"{name} must have 3 components ({unit}), got {len(v)}")
    return [finite(f"{name}[{k}]", x, unit) for k, x in enumerate(v)]


class Wall:
    """Base of the wall kinds: a name, a material and a shape."""

    kind = ""

    def __init__(
        self, material: Material, name: str | None = None, contact_only: bool = False
    ) -> None:
        if not isinstance(material, Material):
            raise ValueError(f"a wall needs a colloidem Material, got {type(material).__name__}")
        self.material = material
        self.name = name or self.kind.lower()
        #: No colloid forces with this wall (contact and lubrication only), e.g. the top
        #: and bottom faces of a microchannel chip (SPEC §6.1).
        self.contact_only = bool(contact_only)

    def shape_config(self) -> dict[str, Any]:
        raise NotImplementedError

    def describe(self) -> str:
        """The shape's parameters with their units (for ``repr``)."""
        return ""

    def __repr__(self) -> str:
        shape = self.describe()
        return (
            f"{type(self).__name__}({shape + ', ' if shape else ''}"
            f"material={self.material.name!r}, name={self.name!r}"
            f"{', contact_only' if self.contact_only else ''})"
        )

    def to_config(self) -> dict[str, Any]:
        """The wall as the Rust core reads it."""
        return {
            "name": self.name,
            "shape": self.shape_config(),
            "material": self.material.to_config(),
            "contact_only": self.contact_only,
        }


class Plane(Wall):
    """Infinite plane through ``point`` (m) with ``normal`` pointing into the fluid."""

    kind = "Plane"

    def __init__(
        self,
        point: Sequence[float],
        normal: Sequence[float],
        material: Material,
        name: str | None = None,
        contact_only: bool = False,
    ) -> None:
        super().__init__(material, name, contact_only)
        self.point = _vec("point", point, "m")
        self.normal = _vec("normal", normal, "1")

    def shape_config(self) -> dict[str, Any]:
        return {"Plane": {"point": self.point, "normal": self.normal}}

    def describe(self) -> str:
        return f"point={_repr.um(self.point)}, normal={_repr.vec(self.normal)}"


class Box(Wall):
    """Solid axis-aligned box obstacle between ``lo`` and ``hi`` (m); particles outside."""

    kind = "SolidBox"

    def __init__(
        self,
        lo: Sequence[float],
        hi: Sequence[float],
        material: Material,
        name: str | None = None,
        contact_only: bool = False,
    ) -> None:
        super().__init__(material, name, contact_only)
        self.lo = _vec("lo", lo, "m")
        self.hi = _vec("hi", hi, "m")

    def shape_config(self) -> dict[str, Any]:
        return {"SolidBox": {"lo": self.lo, "hi": self.hi}}

    def describe(self) -> str:
        return f"lo={_repr.um(self.lo)}, hi={_repr.um(self.hi)}"


class Pillar(Wall):
    """Square pillar along ``axis`` (0, 1, 2): cross-section centred at ``centre`` (the two
    other coordinates in increasing axis order, m) with ``half_width`` (m), from ``start``
    to ``end`` along the axis (m)."""

    kind = "Pillar"

    def __init__(
        self,
        centre: Sequence[float],
        half_width: Sequence[float] | float,
        start: float,
        end: float,
        material: Material,
        axis: int = 2,
        name: str | None = None,
        contact_only: bool = False,
    ) -> None:
        super().__init__(material, name, contact_only)
        if axis not in (0, 1, 2):
            raise ValueError(f"axis = {axis!r}: valid are 0, 1, 2")
        hw = [half_width, half_width] if isinstance(half_width, (int, float)) else half_width
        self.axis = axis
        self.centre = [finite("centre", c, "m") for c in centre]
        self.half_width = [finite("half_width", h, "m") for h in hw]
        self.start = finite("start", start, "m")
        self.end = finite("end", end, "m")

    def shape_config(self) -> dict[str, Any]:
        return {
            "Pillar": {
                "axis": self.axis,
                "centre": self.centre,
                "half_width": self.half_width,
                "from": self.start,
                "to": self.end,
            }
        }

    def describe(self) -> str:
        return (
            f"axis={self.axis}, centre={_repr.um(self.centre)}, "
            f"half_width={_repr.um(self.half_width)}, from {_repr.um(self.start)} "
            f"to {_repr.um(self.end)}"
        )


class Cylinder(Wall):
    """Solid finite cylinder: ``base`` centre (m), ``axis`` direction, ``radius`` and
    ``height`` (m); particles outside."""

    kind = "Cylinder"

    def __init__(
        self,
        base: Sequence[float],
        axis: Sequence[float],
        radius: float,
        height: float,
        material: Material,
        name: str | None = None,
        contact_only: bool = False,
    ) -> None:
        super().__init__(material, name, contact_only)
        self.base = _vec("base", base, "m")
        self.axis = _vec("axis", axis, "1")
        self.radius = finite("radius", radius, "m")
        self.height = finite("height", height, "m")

    def shape_config(self) -> dict[str, Any]:
        return {
            "Cylinder": {
                "base": self.base,
                "axis": self.axis,
                "radius": self.radius,
                "height": self.height,
            }
        }

    def describe(self) -> str:
        return (
            f"base={_repr.um(self.base)}, axis={_repr.vec(self.axis)}, "
            f"radius={_repr.um(self.radius)}, height={_repr.um(self.height)}"
        )


class Sphere(Wall):
    """Solid sphere of ``radius`` (m) about ``centre`` (m), e.g. the collector of
    :class:`colloidem.flows.Happel`; particles outside."""

    kind = "Sphere"

    def __init__(
        self,
        centre: Sequence[float],
        radius: float,
        material: Material,
        name: str | None = None,
        contact_only: bool = False,
    ) -> None:
        super().__init__(material, name, contact_only)
        self.centre = _vec("centre", centre, "m")
        self.radius = finite("radius", radius, "m")

    def shape_config(self) -> dict[str, Any]:
        return {"Sphere": {"centre": self.centre, "radius": self.radius}}

    def describe(self) -> str:
        return f"centre={_repr.um(self.centre)}, radius={_repr.um(self.radius)}"


class Mesh(Wall):
    """Triangle mesh: ``vertices`` (n, 3) in m, ``triangles`` (m, 3) vertex indices;
    ``closed`` meshes bound a solid (particles outside)."""

    kind = "Mesh"

    def __init__(
        self,
        vertices: Any,
        triangles: Any,
        material: Material,
        closed: bool = False,
        name: str | None = None,
        contact_only: bool = False,
    ) -> None:
        super().__init__(material, name, contact_only)
        v = np.asarray(vertices, dtype=float)
        t = np.asarray(triangles, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != 3 or t.ndim != 2 or t.shape[1] != 3:
            raise ValueError("vertices must be (n, 3) in m and triangles (m, 3) indices")
        if not np.isfinite(v).all():
            raise ValueError("vertices (m) must be finite")
        self.vertices = v
        self.triangles = t
        self.closed = bool(closed)

    @classmethod
    def from_stl(
        cls,
        path: str,
        material: Material,
        *,
        scale: float = 1.0,
        require_closed: bool = False,
        name: str | None = None,
    ) -> Mesh:
        """Reads an ASCII or binary STL; ``scale`` converts its units to m (1e-6 for µm)."""
        import json

        from . import _core

        shape = json.loads(_core.load_stl(str(path), float(scale), bool(require_closed)))
        m = shape["Mesh"]
        return cls(m["vertices"], m["triangles"], material, closed=m["closed"], name=name)

    def shape_config(self) -> dict[str, Any]:
        return {
            "Mesh": {
                "vertices": self.vertices.tolist(),
                "triangles": self.triangles.tolist(),
                "closed": self.closed,
            }
        }

    def describe(self) -> str:
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        return (
            f"{len(self.triangles)} triangles, {'closed' if self.closed else 'open'}, "
            f"bounds {_repr.um(lo.tolist())} to {_repr.um(hi.tolist())}"
        )
