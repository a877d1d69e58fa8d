"""Pore geometries of the studies (SPEC §6), one object for the DEM walls and the fluid's
solid cells: microchannel arrays (straight, connected, staggered square pillars), the
single pore with a periodic upstream chamber, the cake-filtration cell with its porous
membrane, and arbitrary chips from STL. SI units.

Every geometry flows along +x (``microchannel_array``, ``single_pore``, ``from_stl``) or
−z (``cake_cell``): feed enters through :attr:`Geometry.inlet_face`, leaves through
:attr:`Geometry.outlet_face`, is inserted in :attr:`Geometry.feed_region` and deleted in
:attr:`Geometry.outlet_region`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _repr
from ._validate import finite
from .bc import PressureInlet, PressureOutlet, VelocityInlet
from .fluid import Fluid, FluidGrid, PorousZone
from .materials import Material
from .medium import Water
from .simulation import Domain
from .walls import Box, Mesh, Pillar, Plane, Wall

if TYPE_CHECKING:
    from matplotlib.figure import Figure

TOPOLOGIES = ("straight", "connected", "staggered")

Region = tuple[tuple[float, float, float], tuple[float, float, float]]


def _positive(name: str, value: float, unit: str = "m") -> float:
    x = finite(name, value, unit)
    if x <= 0:
        raise ValueError(f"{name} = {value} {unit} is out of range: valid is > 0 {unit}")
    return x


def _count(name: str, value: int) -> int:
    if not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} = {value!r} is out of range: valid is an integer >= 1")
    return int(value)


@dataclass
class Geometry:
    """A pore structure: the box, its walls, where the feed enters and leaves, porous
    zones, and the narrowest opening a particle must pass (for the size check)."""

    name: str
    domain: Domain
    walls: list[Wall]
    flow_axis: int
    flow_sign: int
    feed_region: Region
    outlet_region: Region | None
    porous: list[PorousZone] = field(default_factory=list)
    min_opening: float = math.inf
    #: Narrowest cross-section open to the flow (m²; None: the inlet area), for the CFL
    #: estimate of the pre-flight check.
    open_area: float | None = None
    membrane_resistance: float = 0.0
    #: Region whose solid fraction is the clog's (the pore, the pillar array, the cake).
    clog_region: Region | None = None
    #: Region a filtration with ``prefill=True`` fills with feed at its start (everything
    #: upstream of the pores, or above the membrane).
    prefill_region: Region | None = None
    #: Walls the fluid flows through (DEM-only surfaces such as a membrane's face).
    permeable_walls: list[str] = field(default_factory=list)
    #: Free-form parameters the builder was called with (stored in outputs).
    parameters: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        lo, hi = self.domain.lo, self.domain.hi
        size = " × ".join(f"{(b - a) * 1e6:.4g}" for a, b in zip(lo, hi, strict=False))
        opening = "" if math.isinf(self.min_opening) else f", opening {_repr.um(self.min_opening)}"
        porous = f", {len(self.porous)} porous zone(s)" if self.porous else ""
        return (
            f"Geometry({self.name!r}, {size} µm, {len(self.walls)} walls, flow "
            f"{'+' if self.flow_sign > 0 else '-'}{'xyz'[self.flow_axis]}{opening}{porous})"
        )

    @property
    def inlet_face(self) -> str:
        """The face the feed enters through ("x-", ..., "z+")."""
        return "xyz"[self.flow_axis] + ("-" if self.flow_sign > 0 else "+")

    @property
    def outlet_face(self) -> str:
        """The face the filtrate leaves through."""
        return "xyz"[self.flow_axis] + ("+" if self.flow_sign > 0 else "-")

    @property
    def inlet_area(self) -> float:
        """Area of the inlet face, m²."""
        lo, hi = self.domain.lo, self.domain.hi
        return math.prod(hi[k] - lo[k] for k in range(3) if k != self.flow_axis)

    def check_particle(self, diameter: float) -> None:
        """Refuses a particle that cannot enter the narrowest opening."""
        if diameter >= self.min_opening:
            raise ValueError(
                f"{self.name}: the narrowest opening is {self.min_opening:.3g} m, not wider "
                f"than a particle of diameter {diameter:.3g} m: valid is an opening > d"
            )
        lo, hi = self.feed_region
        thin = min(hi[k] - lo[k] for k in range(3))
        if thin <= diameter:
            raise ValueError(
                f"{self.name}: the feed region is {thin:.3g} m thin, not wider than a particle "
                f"({diameter:.3g} m)"
            )

    def fluid_grid(self, cell: float) -> FluidGrid:
        """A uniform grid of cubic-ish cells of size ``cell`` (m) over the domain, periodic
        where the domain is."""
        h = _positive("cell", cell)
        lo, hi = self.domain.lo, self.domain.hi
        cells = [max(1, round((hi[k] - lo[k]) / h)) for k in range(3)]
        return FluidGrid(lo=lo, hi=hi, cells=cells, periodic=self.domain.periodic)

    def fluid(
        self,
        medium: Water,
        cell: float,
        *,
        velocity: float | Sequence[tuple[float, float]] | None = None,
        pressure: float | Sequence[tuple[float, float]] | None = None,
        outlet_pressure: float = 0.0,
    ) -> Fluid:
        """The fluid on :meth:`fluid_grid` with this geometry's walls as solid cells, its
        porous zones, and either an inlet ``velocity`` (m/s, a constant or [(t, u), ...];
        negative = backwash) or an inlet ``pressure`` (Pa above the outlet's)."""
        if (velocity is None) == (pressure is None):
            raise ValueError("give exactly one of an inlet velocity (m/s) or pressure (Pa)")
        inlet: VelocityInlet | PressureInlet
        if velocity is not None:
            inlet = VelocityInlet(face=self.inlet_face, velocity=velocity)
        else:
            assert pressure is not None
            inlet = PressureInlet(face=self.inlet_face, pressure=pressure)
        return Fluid(
            self.fluid_grid(cell),
            medium,
            walls=[w for w in self.walls if w.name not in self.permeable_walls],
            inlet=inlet,
            outlet=PressureOutlet(face=self.outlet_face, pressure=outlet_pressure),
            porous=self.porous,
        )

    def to_config(self) -> dict[str, Any]:
        """What an output stores under ``/config`` for the geometry."""
        return {
            "name": self.name,
            "parameters": self.parameters,
            "domain": self.domain.to_config(),
            "flow_axis": self.flow_axis,
            "flow_sign": self.flow_sign,
            "feed_region": self.feed_region,
            "outlet_region": self.outlet_region,
            "clog_region": self.clog_region,
            "membrane_resistance": self.membrane_resistance,
            "porous": [z.to_config() for z in self.porous],
            "min_opening": self.min_opening if math.isfinite(self.min_opening) else None,
            "open_area": self.open_area,
            "permeable_walls": self.permeable_walls,
            "prefill_region": self.prefill_region,
        }

    def plot(
        self,
        path: str | None = None,
        *,
        positions: Any = None,
        radii: Any = None,
        colors: Any = None,
        title: str | None = None,
    ) -> Figure:
        """Top (x–y, at mid-depth) and side (x–z or y–z) views of the walls, the feed and
        outlet regions and, if given, particles (``positions`` (N, 3) m, ``radii`` (N,) m,
        optional ``colors``). Saved to ``path`` when given; returns the figure."""
        from .plots import draw_geometry

        return draw_geometry(
            self, path=path, positions=positions, radii=radii, colors=colors, title=title
        )


class StoredWall(Wall):
    """A wall read back from an output's configuration (its shape as the core stores it)."""

    kind = "Stored"

    def __init__(self, config: dict[str, Any]) -> None:
        self._config = dict(config)
        self.material = Material.from_config(config["material"])
        self.name = str(config.get("name", "stored"))
        self.contact_only = bool(config.get("contact_only", False))

    def shape_config(self) -> dict[str, Any]:
        return dict(self._config["shape"])

    def describe(self) -> str:
        return next(iter(self._config["shape"]), "?")


def geometry_from_config(run: dict[str, Any], walls: Sequence[dict[str, Any]]) -> Geometry:
    """The geometry an output's ``/run`` (``run["geometry"]``) and ``/config`` walls
    describe, e.g. to backwash a saved clog."""
    g = run["geometry"]
    d = g["domain"]

    def region(r: Any) -> Region | None:
        return None if r is None else (tuple(r[0]), tuple(r[1]))  # type: ignore[return-value]

    feed = region(g["feed_region"])
    assert feed is not None
    opening = g.get("min_opening")  # None: no opening limit (stored for math.inf)
    return Geometry(
        name=g["name"],
        domain=Domain(lo=d["lo"], hi=d["hi"], periodic=d["periodic"]),
        walls=[StoredWall(w) for w in walls],
        flow_axis=int(g["flow_axis"]),
        flow_sign=int(g["flow_sign"]),
        feed_region=feed,
        outlet_region=region(g["outlet_region"]),
        porous=[
            PorousZone(lo=z["lo"], hi=z["hi"], resistance=z["resistance"]) for z in g["porous"]
        ],
        min_opening=math.inf if opening is None else float(opening),
        open_area=g.get("open_area"),
        membrane_resistance=float(g["membrane_resistance"]),
        clog_region=region(g["clog_region"]),
        permeable_walls=list(g.get("permeable_walls", [])),
        prefill_region=region(g.get("prefill_region")),
        parameters=dict(g["parameters"]),
    )


def _faces(
    lo: Sequence[float], hi: Sequence[float], axis: int, material: Material, contact_only: bool
) -> list[Wall]:
    """Two plane walls bounding the domain along ``axis`` (normals into the fluid)."""
    n_lo = [0.0, 0.0, 0.0]
    n_lo[axis] = 1.0
    n_hi = [0.0, 0.0, 0.0]
    n_hi[axis] = -1.0
    p_lo = [0.0, 0.0, 0.0]
    p_lo[axis] = lo[axis]
    p_hi = [0.0, 0.0, 0.0]
    p_hi[axis] = hi[axis]
    name = "xyz"[axis]
    return [
        Plane(p_lo, n_lo, material, name=f"{name}_lo", contact_only=contact_only),
        Plane(p_hi, n_hi, material, name=f"{name}_hi", contact_only=contact_only),
    ]


def microchannel_array(
    topology: str = "connected",
    *,
    wall: Material,
    passage_width: float = 20e-6,
    pillar_width: float = 20e-6,
    rows: int = 4,
    passages: int = 2,
    depth: float = 50e-6,
    feed_length: float = 60e-6,
    outlet_length: float = 30e-6,
    faces_contact_only: bool = True,
) -> Geometry:
    """Study 1's membrane mimic (SPEC §6.1): a feed channel over an array of square
    pillars, flow along +x, ``passages`` periodic passages across y, ``depth`` along z
    between a floor and a ceiling (contact only by default: the study has no colloid
    forces on them).

    - ``"straight"``: parallel channels — each pillar row merges into one wall bar as long
      as the array, so channels never connect;
    - ``"connected"``: square pillars on a square lattice aligned with the flow, passages
      interconnected side-ways;
    - ``"staggered"``: square pillars, every other row shifted by half a pitch across y.

    The array holds ``rows`` pillar rows of pitch ``pillar_width + passage_width``."""
    if topology not in TOPOLOGIES:
        raise ValueError(f"topology = {topology!r}: valid are {', '.join(TOPOLOGIES)}")
    w = _positive("passage_width", passage_width)
    s = _positive("pillar_width", pillar_width)
    h = _positive("depth", depth)
    lf = _positive("feed_length", feed_length)
    lo_len = _positive("outlet_length", outlet_length)
    nr = _count("rows", rows)
    npass = _count("passages", passages)
    pitch = w + s
    x0 = lf
    array_length = nr * pitch
    lx = lf + array_length + lo_len
    ly = npass * pitch
    lo, hi = (0.0, 0.0, 0.0), (lx, ly, h)
    walls: list[Wall] = _faces(lo, hi, 2, wall, faces_contact_only)
    if topology == "straight":
        # one bar per channel wall, the full array length (gap w between bars across y)
        for j in range(npass):
            walls.append(
                Pillar(
                    centre=(x0 + 0.5 * array_length, (j + 0.5) * pitch),
                    half_width=(0.5 * array_length, 0.5 * s),
                    start=0.0,
                    end=h,
                    material=wall,
                    axis=2,
                    name=f"bar{j}",
                )
            )
    else:
        for i in range(nr):
            xc = x0 + (i + 0.5) * pitch
            shift = 0.5 * pitch if (topology == "staggered" and i % 2 == 1) else 0.0
            # pillars centred on y = (j + 1/2) p + shift; one straddling the periodic
            # boundary is placed at both of its images so every particle sees it
            centres = [(j + 0.5) * pitch + shift for j in range(npass)]
            if shift:
                centres = [c for c in centres if c < ly] + [0.0]
            for j, yc in enumerate(centres):
                for k, image in enumerate((yc, yc + ly) if yc == 0.0 else (yc,)):
                    walls.append(
                        Pillar(
                            centre=(xc, image),
                            half_width=0.5 * s,
                            start=0.0,
                            end=h,
                            material=wall,
                            axis=2,
                            name=f"pillar{i}_{j}" + ("_image" if k else ""),
                        )
                    )
    a_feed = min(0.5 * lf, 4 * w)
    return Geometry(
        name=f"microchannel_array[{topology}]",
        domain=Domain(lo=lo, hi=hi, periodic=(False, True, False)),
        walls=walls,
        flow_axis=0,
        flow_sign=1,
        feed_region=((0.0, 0.0, 0.0), (a_feed, ly, h)),
        outlet_region=((lx - 0.5 * lo_len, 0.0, 0.0), (lx, ly, h)),
        min_opening=min(w, h),
        open_area=npass * w * h,
        clog_region=((x0, 0.0, 0.0), (x0 + array_length, ly, h)),
        prefill_region=((0.0, 0.0, 0.0), (x0, ly, h)),
        parameters={
            "topology": topology,
            "passage_width": w,
            "pillar_width": s,
            "rows": nr,
            "passages": npass,
            "depth": h,
            "feed_length": lf,
            "outlet_length": lo_len,
        },
    )


def single_pore(
    width: float = 20e-6,
    length: float = 200e-6,
    depth: float = 50e-6,
    *,
    wall: Material,
    pitch: float = 70e-6,
    upstream: float = 60e-6,
    downstream: float = 20e-6,
    faces_contact_only: bool = False,
) -> Geometry:
    """Studies 2–3's pore (SPEC §6.2): an upstream chamber of length ``upstream`` whose
    lateral (y) faces are periodic with period ``pitch`` (the pores' spacing plus the pore
    width), one pore ``width`` × ``depth`` and ``length`` long along +x, and a short
    outlet chamber. The chip's floor and ceiling (z) are walls."""
    w = _positive("width", width)
    lp = _positive("length", length)
    h = _positive("depth", depth)
    p = _positive("pitch", pitch)
    up = _positive("upstream", upstream)
    down = _positive("downstream", downstream)
    if w >= p:
        raise ValueError(f"width = {w} m must be < pitch = {p} m (the pore's periodic cell)")
    x0, x1 = up, up + lp
    lx = x1 + down
    lo, hi = (0.0, 0.0, 0.0), (lx, p, h)
    y0, y1 = 0.5 * (p - w), 0.5 * (p + w)
    walls: list[Wall] = _faces(lo, hi, 2, wall, faces_contact_only)
    walls.append(Box((x0, 0.0, 0.0), (x1, y0, h), wall, name="pore_wall_lo"))
    walls.append(Box((x0, y1, 0.0), (x1, p, h), wall, name="pore_wall_hi"))
    return Geometry(
        name="single_pore",
        domain=Domain(lo=lo, hi=hi, periodic=(False, True, False)),
        walls=walls,
        flow_axis=0,
        flow_sign=1,
        feed_region=((0.0, 0.0, 0.0), (0.5 * up, p, h)),
        outlet_region=((x1 + 0.5 * down, 0.0, 0.0), (lx, p, h)),
        min_opening=min(w, h),
        open_area=w * h,
        clog_region=((x0, y0, 0.0), (x1, y1, h)),
        prefill_region=((0.0, 0.0, 0.0), (x0, p, h)),
        parameters={
            "width": w,
            "length": lp,
            "depth": h,
            "pitch": p,
            "upstream": up,
            "downstream": down,
        },
    )


def cake_cell(
    width: float = 40e-6,
    height: float = 100e-6,
    *,
    wall: Material,
    particle_radius: float,
    membrane_thickness: float = 15e-6,
    membrane_resistance: float = 2.4e9,
    feed_height: float = 30e-6,
) -> Geometry:
    """Study 4's cake filtration cell (SPEC §6.3): a ``width`` × ``width`` cuboid, periodic
    in x and y, flow along −z onto a porous membrane layer (Darcy zone of total resistance
    ``membrane_resistance``, 1/m, over ``membrane_thickness``). The DEM wall the cake rests
    on is the membrane's surface plane; the porous zone sits one ``particle_radius`` below
    it (SPEC: displaced one radius from the DEM wall), so the first particle layer's
    centres lie one diameter above the zone. Feed is inserted in the top ``feed_height``."""
    w = _positive("width", width)
    lz = _positive("height", height)
    a = _positive("particle_radius", particle_radius)
    t = _positive("membrane_thickness", membrane_thickness)
    r = _positive("membrane_resistance", membrane_resistance, "1/m")
    fh = _positive("feed_height", feed_height)
    z_zone_top = t
    z_wall = t + a
    if z_wall + 2 * a + fh > lz:
        raise ValueError(f"height = {lz} m leaves no room for the cake above the membrane")
    walls: list[Wall] = [Plane((0.0, 0.0, z_wall), (0.0, 0.0, 1.0), wall, name="membrane")]
    return Geometry(
        name="cake_cell",
        domain=Domain(lo=(0.0, 0.0, 0.0), hi=(w, w, lz), periodic=(True, True, False)),
        walls=walls,
        flow_axis=2,
        flow_sign=-1,
        feed_region=((0.0, 0.0, lz - fh), (w, w, lz)),
        outlet_region=None,
        porous=[PorousZone(lo=(0.0, 0.0, 0.0), hi=(w, w, z_zone_top), resistance=r)],
        min_opening=math.inf,
        membrane_resistance=r,
        clog_region=((0.0, 0.0, z_wall), (w, w, lz - fh)),
        permeable_walls=["membrane"],
        prefill_region=((0.0, 0.0, z_wall), (w, w, lz)),
        parameters={
            "width": w,
            "height": lz,
            "particle_radius": a,
            "membrane_thickness": t,
            "membrane_resistance": r,
            "feed_height": fh,
            "membrane_surface": z_wall,
        },
    )


def from_stl(
    path: str,
    *,
    wall: Material,
    lo: Sequence[float],
    hi: Sequence[float],
    scale: float = 1.0,
    periodic: Sequence[bool] = (False, False, False),
    flow_axis: int = 0,
    feed_length: float | None = None,
    outlet_length: float | None = None,
    min_opening: float | None = None,
    require_closed: bool = True,
) -> Geometry:
    """A chip from an STL mesh (a closed solid by default: an open surface cannot mark
    solid cells for the fluid), in the box [lo, hi] (m) with flow along +``flow_axis``.
    ``scale`` converts the file's units to m. Feed/outlet regions are the first/last
    ``feed_length``/``outlet_length`` (default 10 % of the length each)."""
    if flow_axis not in (0, 1, 2):
        raise ValueError(f"flow_axis = {flow_axis!r}: valid are 0, 1, 2")
    mesh = Mesh.from_stl(path, wall, scale=scale, require_closed=require_closed, name="stl")
    dom = Domain(lo=lo, hi=hi, periodic=periodic)
    cfg = dom.to_config()
    lo3, hi3 = cfg["lo"], cfg["hi"]
    length = hi3[flow_axis] - lo3[flow_axis]
    lf = 0.1 * length if feed_length is None else _positive("feed_length", feed_length)
    lo_len = 0.1 * length if outlet_length is None else _positive("outlet_length", outlet_length)

    def slab(a: float, b: float) -> Region:
        s_lo, s_hi = list(lo3), list(hi3)
        s_lo[flow_axis], s_hi[flow_axis] = a, b
        return (tuple(s_lo), tuple(s_hi))  # type: ignore[return-value]

    return Geometry(
        name=f"stl[{path}]",
        domain=dom,
        walls=[mesh],
        flow_axis=flow_axis,
        flow_sign=1,
        feed_region=slab(lo3[flow_axis], lo3[flow_axis] + lf),
        outlet_region=slab(hi3[flow_axis] - lo_len, hi3[flow_axis]),
        min_opening=math.inf if min_opening is None else _positive("min_opening", min_opening),
        parameters={"path": str(path), "scale": scale},
    )
