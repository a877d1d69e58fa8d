"""The DEM simulation from Python: species, domain, walls, interactions, lubrication,
a prescribed flow; run with HDF5 output, progress on a terminal, Ctrl-C safe.

The Rust core runs with the GIL released; state comes back as numpy arrays (SI).
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from . import _core, _repr
from ._validate import finite
from .analysis import ContactGraph, Events, events_table
from .flows import Flow
from .fluid import Coupling, Fluid
from .interactions import XDLVO
from .materials import Material
from .medium import Water
from .progress import Bar, RunLog, shown
from .results import check_heaps, rewrite_intact
from .walls import Wall

if TYPE_CHECKING:
    from .geometry import Geometry
    from .packings import Packing
    from .protocols import Protocol
    from .reports import FluidObservables, TimestepReport, Timings


def _expect(name: str, value: Any, kind: type | tuple[type, ...], what: str) -> None:
    """Refuses a value of the wrong type with a message naming the parameter (instead
    of an AttributeError deep inside)."""
    if not isinstance(value, kind):
        raise ValueError(f"{name} = {value!r} ({type(value).__name__}): give {what}")


@dataclass(frozen=True)
class Microgel:
    """A core–shell microgel (SPEC §1.4): diameters (m), moduli (Pa), Poisson ratio.
    Defaults: the study's reference gel (5 µm shell, 4.15 µm core, 100 kPa / 1000 kPa)."""

    shell_diameter: float = 5e-6
    core_diameter: float = 4.15e-6
    shell_young: float = 100e3
    core_young: float = 1000e3
    poisson: float = 0.3

    def to_config(self) -> dict[str, float]:
        units = {
            "shell_diameter": "m",
            "core_diameter": "m",
            "shell_young": "Pa",
            "core_young": "Pa",
            "poisson": "1",
        }
        return {k: finite(k, getattr(self, k), u) for k, u in units.items()}


class Species:
    """A kind of particle made of ``material``: a hard sphere of ``diameter`` (m), or a
    soft ``microgel`` (multi-Hertz contact; its shell diameter is the diameter)."""

    def __init__(
        self,
        name: str,
        diameter: float | None = None,
        material: Material | None = None,
        *,
        microgel: Microgel | None = None,
    ) -> None:
        if not name:
            raise ValueError("species name must not be empty")
        if material is None:
            raise ValueError(f"species {name!r} needs a material")
        if microgel is not None:
            diameter = microgel.shell_diameter if diameter is None else diameter
            if diameter != microgel.shell_diameter:
                raise ValueError("a microgel's diameter is its shell_diameter (m)")
        if diameter is None:
            raise ValueError(f"species {name!r} needs a diameter (m)")
        d = finite("diameter", diameter, "m")
        if d <= 0:
            raise ValueError(f"diameter = {diameter} m is out of range: valid is > 0 m")
        self.name = name
        self.diameter = d
        self.material = material
        self.microgel = microgel

    @property
    def radius(self) -> float:
        """Radius, m."""
        return self.diameter / 2

    def __repr__(self) -> str:
        body = "" if self.microgel is None else f", {self.microgel!r}"
        return (
            f"Species({self.name!r}, diameter={_repr.um(self.diameter)}, "
            f"material={self.material.name!r}{body})"
        )

    def to_config(self) -> dict[str, Any]:
        # (the hydrodynamic radius factor is the body's, decided by the core)
        body: dict[str, Any] = (
            {"hard": {"radius": self.radius}}
            if self.microgel is None
            else {"microgel": self.microgel.to_config()}
        )
        return {"name": self.name, "body": body, "material": self.material.to_config()}


@dataclass(frozen=True)
class Domain:
    """The box: corners ``lo``, ``hi`` (m) and periodic axes."""

    lo: Sequence[float]
    hi: Sequence[float]
    periodic: Sequence[bool] = (False, False, False)

    def __repr__(self) -> str:
        periodic = "".join(a for a, p in zip("xyz", self.periodic, strict=False) if p)
        return (
            f"Domain(lo={_repr.um(self.lo)}, hi={_repr.um(self.hi)}"
            f"{f', periodic in {periodic}' if periodic else ''})"
        )

    def to_config(self) -> dict[str, Any]:
        lo = [finite(f"domain.lo[{k}]", x, "m") for k, x in enumerate(self.lo)]
        hi = [finite(f"domain.hi[{k}]", x, "m") for k, x in enumerate(self.hi)]
        if len(lo) != 3 or len(hi) != 3 or len(self.periodic) != 3:
            raise ValueError("domain lo, hi (m) and periodic need 3 components each")
        return {"lo": lo, "hi": hi, "periodic": [bool(p) for p in self.periodic]}


@dataclass(frozen=True)
class Lubrication:
    """Squeeze-film lubrication (SPEC §2.6): held constant below ``min_gap`` (m), off
    beyond ``range`` (m, default half the smallest radius). Integrated implicitly (exact
    exponential update), or as an explicit force with ``explicit=True`` (the study's
    treatment, which bounds the step by m*/c)."""

    min_gap: float = 1e-9
    range: float | None = None
    explicit: bool = False

    def to_config(self) -> dict[str, Any]:
        return {
            "min_gap": finite("min_gap", self.min_gap, "m"),
            "range": None if self.range is None else finite("range", self.range, "m"),
            "explicit": bool(self.explicit),
        }


@dataclass(frozen=True)
class Output:
    """HDF5 output: a frame every ``every`` seconds of simulated time, a checkpoint every
    ``checkpoint_every`` seconds (default: at the start, at the end, and when
    interrupted), and the coupled fluid's fields with the first frame at or after every
    ``fluid_every`` seconds (None: no fluid frames).

    ``resume=True`` with an existing file continues it: the simulation takes the state of
    the file's last checkpoint, whatever was written after that checkpoint is dropped, and
    frames, series, ``/protocol`` rows and events are appended from there (a finished run
    is left as it is). The file must have been written by the same configuration and
    protocol; without a file the run starts as usual.

    ``after_checkpoint`` is called with the file's path after every checkpoint is on disk
    (e.g. to keep a copy off the machine, :func:`colloidem.studies.pack`).

    An existing file is never replaced unless ``overwrite=True`` (or continued with
    ``resume=True``): a run into it is refused with a ValueError naming it."""

    path: str | os.PathLike[str]
    every: float
    checkpoint_every: float | None = None
    fluid_every: float | None = None
    resume: bool = False
    after_checkpoint: Callable[[str], None] | None = None
    overwrite: bool = False


def _seed(seed: Any) -> int:
    """The random seed as an integer 0 ≤ seed < 2**64 (a fraction or bool is refused,
    not truncated)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed = {seed!r} is out of range: valid is an integer 0 to 2**64 - 1")
    if not 0 <= int(seed) < 2**64:
        raise ValueError(f"seed = {seed} is out of range: valid is an integer 0 to 2**64 - 1")
    return int(seed)


def _points(name: str, values: Any, unit: str) -> NDArray[np.float64]:
    """``values`` as an (N, 3) float array (one point (3,) is one row); any other shape is
    refused naming the parameter, never reshaped."""
    x = np.ascontiguousarray(values, dtype=np.float64)
    if x.ndim == 1 and x.shape == (3,):
        x = x.reshape(1, 3)
    if x.ndim != 2 or x.shape[1] != 3:
        raise ValueError(f"{name}: shape {x.shape} is not (N, 3) ({unit} per row: x, y, z)")
    return x


class _Stopped(Exception):
    """Raised inside a run when it reaches its ``stop_at`` time."""


def _without_fluid(config: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in config.items() if k != "fluid"}


def _coupling_from_config(c: dict[str, Any]) -> Coupling:
    """The :class:`Coupling` of its stored configuration (:meth:`Coupling.to_config`)."""
    voidage = c["voidage"]
    return Coupling(
        every=None if c["every"] == 0 else int(c["every"]),
        drag=c["drag"],
        voidage="centre" if voidage == "centre" else "divided",
        markers=29 if voidage == "centre" else int(voidage["divided"]["markers"]),
        min_voidage=float(c["min_voidage"]),
        smoothing_length=c["smoothing_length"],
        smoothing_scheme=str(c.get("smoothing_scheme", "implicit")),
        self_induced_correction=bool(c["self_induced_correction"]),
        follow_inlet=None
        if c.get("follow_inlet") is None
        else (float(c["follow_inlet"]["cfl"]), float(c["follow_inlet"]["max_interval"])),
    )


def stored_session(path: str | os.PathLike[str]) -> dict[str, Any]:
    """What a run stored with its last checkpoint to be continued (stage, protocol state,
    output cadence; see :class:`Output`); a ValueError names the file and what is missing
    when it cannot be continued."""
    import h5py

    path = os.fspath(path)
    if not os.path.exists(path):
        raise ValueError(f"{path} cannot be continued: no such file")
    check_heaps(path)  # a damaged global heap would hang the HDF5 library
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise ValueError(f"{path} cannot be continued: not a readable HDF5 file ({e})") from e
    with f:
        try:
            has_config = "config" in f
        except (RuntimeError, KeyError) as e:  # a link index damaged by a failed write
            raise ValueError(f"{path} cannot be continued: its index is damaged ({e})") from e
        if not has_config:
            raise ValueError(f"{path} cannot be continued: not a colloidem run file (no /config)")
        ckpt = f.get("checkpoint")
        if ckpt is None and "layout" in getattr(f.get("checkpoint_next"), "attrs", {}):
            ckpt = f["checkpoint_next"]  # killed while renaming a complete checkpoint
        if ckpt is None:
            raise ValueError(
                f"{path} cannot be continued: it holds no /checkpoint "
                "(the run was killed before its first one)"
            )
        if "session" not in ckpt.attrs:
            raise ValueError(
                f"{path} cannot be continued: its /checkpoint holds no session record "
                "(written by Simulation.step or a colloidem without resume support)"
            )
        session: dict[str, Any] = json.loads(ckpt.attrs["session"])
        session["config"] = json.loads(f["config"][()])
    return session


class Simulation:
    """A DEM simulation (see the README for the parameters; SI units).

    ``dt`` above the stability bound of :meth:`suggest_timestep` is refused unless
    ``allow_unstable_dt=True``. ``brownian``: Brownian motion, ``"on"``, ``"off"`` or
    ``"auto"`` (on for species of Péclet number ≤ 10 at 1e-5 m/s, with a flow or fluid).
    ``wall_mobility``: the near-wall correction of the drag and of the Brownian noise,
    ``"off"`` (default), ``"brenner"`` (Brenner's series normal to the wall,
    Goldman–Cox–Brenner joined to Faxén parallel) or ``"bevan_prieve"`` (Bevan & Prieve's
    approximation of Brenner's series normal); it needs a flow or a fluid and replaces the
    sphere–wall squeeze film of ``lubrication``. ``inertia_scale`` S ≥ 1: every
    particle's inertial mass and moment are S times its own (its weight and buoyancy are
    not); the stable step grows by √S. Use it where the colloids are overdamped (their
    relaxation time S m/γ far below the flow's time scales), with a convergence row in S.
    """

    def __init__(
        self,
        *,
        medium: Water,
        species: Sequence[Species],
        domain: Domain | None = None,
        walls: Sequence[Wall] | None = None,
        geometry: Geometry | None = None,
        fluid_cell: float | None = None,
        interactions: XDLVO | None = None,
        lubrication: Lubrication | None = None,
        flow: Flow | None = None,
        gravity: Sequence[float] = (0.0, 0.0, 0.0),
        dt: float,
        seed: int = 0,
        skin: float | None = None,
        allow_unstable_dt: bool = False,
        fluid: Fluid | None = None,
        coupling: Coupling | None = None,
        events: Events | None = None,
        brownian: str = "auto",
        wall_mobility: str = "off",
        inertia_scale: float = 1.0,
    ) -> None:
        _expect("medium", medium, Water, "a colloidem.Water")
        if brownian not in ("auto", "on", "off"):
            raise ValueError(f"brownian = {brownian!r}: give 'auto', 'on' or 'off'")
        if isinstance(species, (str, bytes)) or not isinstance(species, Sequence):
            raise ValueError(f"species = {species!r}: give a list of colloidem.Species")
        if not species:
            raise ValueError("species: at least one species is needed")
        for k, sp in enumerate(species):
            _expect(f"species[{k}]", sp, Species, "a colloidem.Species")
        if domain is not None:
            _expect("domain", domain, Domain, "a colloidem.Domain")
        for k, w in enumerate(walls or ()):
            _expect(f"walls[{k}]", w, Wall, "a colloidem wall (colloidem.walls)")
        names = [s.name for s in species]
        if len(set(names)) != len(names):
            raise ValueError(f"species names must be unique, got {names}")
        self._species = {s.name: k for k, s in enumerate(species)}
        if geometry is not None:
            for s in species:
                geometry.check_particle(s.diameter)
            domain = geometry.domain if domain is None else domain
            walls = geometry.walls if walls is None else walls
        if domain is None:
            raise ValueError("domain: give a Domain or a geometry")
        walls = () if walls is None else walls
        #: The medium (its viscosity and density also drive an attached fluid).
        self.medium = medium
        #: The pore structure (None when walls and domain were given directly).
        self.geometry = geometry
        #: The run file this simulation's state was last checkpointed to (a further
        #: run(until=...) into it appends).
        self._written: str | None = None
        #: Fluid cell size (m) protocols use for the fluid they attach (None: no fluid).
        self.fluid_cell = None if fluid_cell is None else finite("fluid_cell", fluid_cell, "m")
        #: Coupling settings protocols use for the fluid they attach.
        self.coupling = coupling or Coupling()
        #: What an output stores under ``/run`` besides ``/config``: geometry, protocols.
        self.run_info: dict[str, Any] = {}
        if geometry is not None:
            self.run_info["geometry"] = geometry.to_config()
        self.config: dict[str, Any] = {
            "medium": medium.to_config(),
            "species": [s.to_config() for s in species],
            "walls": [w.to_config() for w in walls],
            "domain": domain.to_config(),
            "interactions": None if interactions is None else interactions.to_config(),
            "lubrication": None if lubrication is None else lubrication.to_config(),
            "flow": None if flow is None else flow.to_config(),
            "gravity": [finite(f"gravity[{k}]", g, "m/s^2") for k, g in enumerate(gravity)],
            "dt": finite("dt", dt, "s"),
            "seed": _seed(seed),
            "skin": None if skin is None else finite("skin", skin, "m"),
            "allow_unstable_dt": bool(allow_unstable_dt),
            "events": None if events is None else events.to_config(),
        }
        if brownian != "auto":
            self.config["brownian"] = brownian
        if wall_mobility != "off":
            self.config["wall_mobility"] = str(wall_mobility)
        if inertia_scale != 1.0:
            self.config["inertia_scale"] = finite("inertia_scale", inertia_scale, "1")
        self._sim = _core.Simulation(json.dumps(self.config))
        if fluid is not None:
            if flow is not None:
                raise ValueError("give either a prescribed flow or a fluid, not both")
            self.attach_fluid(fluid, self.coupling)

    def attach_fluid(
        self, fluid: Fluid, coupling: Coupling | None = None, *, keep_state: bool = False
    ) -> None:
        """Couples ``fluid`` (two-way, replacing any fluid or prescribed flow before).
        With ``keep_state`` it continues the coupled fluid's state (flow, voidage,
        exchange field, held drags) under its own boundary conditions, as a following
        stage on the same grid must (:meth:`continues_fluid`)."""
        coupling = coupling or self.coupling
        # (the fluid's medium is checked against the simulation's by the run: one medium)
        stored = {
            "fluid": fluid.config,
            "walls": fluid.walls_config,
            "coupling": coupling.to_config(),
        }
        self._sim.attach_fluid(
            fluid._fluid,
            json.dumps(stored["coupling"]),
            json.dumps(stored),
            keep_state,
        )
        self.config["fluid"] = stored
        self.run_info["fluid"] = stored["fluid"]
        self.run_info["coupling"] = stored["coupling"]

    def continues_fluid(self, fluid: Fluid) -> bool:
        """Whether ``fluid`` can continue the coupled fluid's state: one is coupled, on
        the same grid, with the same walls."""
        return bool(
            self._sim.continues_fluid(json.dumps(fluid.config), json.dumps(fluid.walls_config))
        )

    @classmethod
    def from_checkpoint(
        cls,
        path: str | os.PathLike[str],
        *,
        fluid_cell: float | None = None,
        coupling: Coupling | None = None,
        interactions: XDLVO | None | Literal["stored"] = "stored",
        dt: float | None = None,
        inertia_scale: float | None = None,
    ) -> Simulation:
        """Continues a run from the ``/checkpoint`` of an output file (its geometry too,
        if the run had one, and the fluid coupled when the checkpoint was written, with
        its state). ``fluid_cell`` and ``coupling`` set up the fluid a following protocol
        attaches (e.g. a backwash from a saved clog; default: those of the run);
        ``interactions`` replaces the stored colloid forces (e.g. adhesion scaled by 0.5
        for a backwash variant); ``dt`` (s) and ``inertia_scale`` the stored step and
        inertia scale (the masses follow it)."""
        import h5py

        from .geometry import geometry_from_config

        obj = cls.__new__(cls)
        override = (
            None
            if isinstance(interactions, str)
            else json.dumps(None if interactions is None else interactions.to_config())
        )
        obj._sim = _core.Simulation.from_checkpoint(
            os.fspath(path),
            override,
            None if dt is None else finite("dt", dt, "s"),
            None if inertia_scale is None else finite("inertia_scale", inertia_scale, "1"),
        )
        obj.config = json.loads(obj._sim.config_json())
        obj._species = {s["name"]: k for k, s in enumerate(obj.config["species"])}
        obj.medium = Water.from_config(obj.config["medium"])
        with h5py.File(path, "r") as f:
            run = json.loads(f["run"][()]) if "run" in f else {}
            ckpt_attrs = set(f["checkpoint"].attrs) if "checkpoint" in f else set()
        obj.run_info = {"restarted_from": os.fspath(path)}
        obj._written = None
        obj.geometry = None
        if "geometry" in run:
            obj.geometry = geometry_from_config(run, obj.config["walls"])
            obj.run_info["geometry"] = run["geometry"]
        stored = obj.config.get("fluid")
        if stored is not None:  # the fluid is restored: so is what the file says of it
            obj.run_info["fluid"], obj.run_info["coupling"] = stored["fluid"], stored["coupling"]
        session = stored_session(path) if "session" in ckpt_attrs else {}
        if fluid_cell is None:
            fluid_cell = session.get("fluid_cell")
        obj.fluid_cell = None if fluid_cell is None else finite("fluid_cell", fluid_cell, "m")
        if coupling is None and session.get("coupling") is not None:
            coupling = _coupling_from_config(session["coupling"])
        elif coupling is None and stored is not None:
            coupling = _coupling_from_config(stored["coupling"])
        obj.coupling = coupling or Coupling()
        return obj

    @classmethod
    def resume(
        cls,
        path: str | os.PathLike[str],
        protocol: float | Protocol,
        *,
        output_every: float | None = None,
        fluid_cell: float | None = None,
        coupling: Coupling | None = None,
        progress: bool | None = None,
        force: bool = False,
        stop_at: float | None = None,
    ) -> Simulation:
        """Continues the run of the file ``path`` from its last checkpoint through
        ``protocol`` (the same protocol, or end time s, the run was started with: the
        stage that was running continues with its remaining duration, the later ones
        follow), appending to the same file with its frame and checkpoint cadence
        (``output_every`` s changes the frame interval). The fluid and coupling come from
        the file unless ``fluid_cell`` (m) or ``coupling`` are given for the stages still
        to begin. A finished run resumes to a no-op. Returns the simulation at the end."""
        session = stored_session(path)
        out = session["output"]
        sim = cls.from_checkpoint(path, fluid_cell=fluid_cell, coupling=coupling)
        output = Output(
            path,
            every=out["every"] if output_every is None else output_every,
            checkpoint_every=out["checkpoint_every"],
            fluid_every=out["fluid_every"],
            resume=True,
        )
        sim.run(protocol, output, progress, force=force, stop_at=stop_at)
        return sim

    def _species_index(self, species: str | int) -> int:
        if isinstance(species, int):
            return species
        if species not in self._species:
            raise ValueError(f"unknown species {species!r}: defined are {list(self._species)}")
        return self._species[species]

    def add_particles(
        self,
        species: str | int,
        positions: Any,
        velocities: Any = None,
        *,
        max_overlap: float = 0.01,
    ) -> NDArray[np.uint64]:
        """Adds particles at ``positions`` (N, 3) m with ``velocities`` (N, 3) m/s; returns
        their ids. Overlaps with particles or walls beyond ``max_overlap`` of the smaller
        radius (default 1 %; at most 0.5), positions outside the domain and non-finite
        values are refused. A packing from another code, whose overlaps are larger, is
        added with a larger ``max_overlap`` and then relaxed with
        :meth:`relax_overlaps` (or in one call, :meth:`add_packing`)."""
        x = _points("positions", positions, "m")
        v = None if velocities is None else _points("velocities", velocities, "m/s")
        if v is not None and len(v) != len(x):
            raise ValueError(f"velocities: {len(v)} rows for {len(x)} positions")
        overlap = finite("max_overlap", max_overlap, "1 (overlap / radius)")
        return np.asarray(
            self._sim.add_particles(self._species_index(species), x, v, overlap),
            dtype=np.uint64,
        )

    def relax_overlaps(
        self, target: float = 0.005, max_iterations: int = 100_000
    ) -> dict[str, float]:
        """Moves the particles (positions only; velocities and spins kept) until no
        overlap, with another particle or a wall, exceeds ``target`` of the smaller radius:
        FIRE on the elastic Hertz energy of the overlaps (colloid forces and the fluid play
        no part). For an imported packing before the first step. Returns the report:
        ``iterations``, ``initial_max_overlap``, ``final_max_overlap`` (fractions of a
        radius), ``initial_energy``, ``final_energy`` (J), ``max_displacement`` (m).
        Raises ``ValueError`` when ``max_iterations`` do not reach the target (the packing
        is then left as it was)."""
        t = finite("target", target, "1 (overlap / radius)")
        if isinstance(max_iterations, bool) or not isinstance(max_iterations, int):
            raise TypeError(f"max_iterations: an int, not {type(max_iterations).__name__}")
        if max_iterations < 1:
            raise ValueError(f"max_iterations = {max_iterations}: at least 1")
        report: dict[str, float] = json.loads(self._sim.relax_overlaps(t, max_iterations))
        return report

    def add_packing(
        self,
        packing: Packing,
        species: str | int | dict[int, str | int] = 0,
        *,
        max_overlap: float = 0.1,
        relax_to: float | None = 0.005,
        max_iterations: int = 100_000,
    ) -> tuple[NDArray[np.uint64], dict[str, float] | None]:
        """Adds a packing read from another code (:mod:`colloidem.packings`) and relaxes
        its overlaps below ``relax_to`` of a radius (None: not relaxed). ``species`` is one
        species for every particle, or a map from the file's particle types to species.
        Each particle's radius in the file must be its species' radius (within 0.1 %):
        the engine's pair tables are per species. Returns the ids and the relaxation's
        report."""
        types = np.unique(packing.types)
        mapping = species if isinstance(species, dict) else {int(t): species for t in types}
        missing = [int(t) for t in types if int(t) not in mapping]
        if missing:
            raise ValueError(f"species: no species for the file's particle types {missing}")
        radii = self._sim.species_radii()
        ids = []
        for t in types:
            rows = packing.types == t
            index = self._species_index(mapping[int(t)])
            r = packing.radii[rows]
            if np.any(np.abs(r / radii[index] - 1.0) > 1e-3):
                raise ValueError(
                    f"radii: type {int(t)} has radii {r.min():.4g}–{r.max():.4g} m, its "
                    f"species {index} has {radii[index]:.4g} m (map each size to a species "
                    "of that radius)"
                )
            v = None if packing.velocities is None else packing.velocities[rows]
            ids.append(
                self.add_particles(index, packing.positions[rows], v, max_overlap=max_overlap)
            )
        report = None if relax_to is None else self.relax_overlaps(relax_to, max_iterations)
        return np.concatenate(ids) if ids else np.zeros(0, np.uint64), report

    def insert_random(
        self,
        species: str | int,
        lo: Sequence[float],
        hi: Sequence[float],
        *,
        volume_fraction: float | None = None,
        count: int | None = None,
        max_attempts: int = 100_000,
        along: Sequence[float] | None = None,
    ) -> NDArray[np.uint64]:
        """Inserts particles at random non-overlapping positions in the box [lo, hi] (m),
        ``count`` of them or enough to reach ``volume_fraction`` in it (seeded RNG),
        moving with the fluid where they are. With ``along`` (the flow direction, a
        vector) the positions are weighted by the local flux u·n through planes normal to
        it, as a suspension entering with the flow (needs a fluid or a flow)."""
        if (volume_fraction is None) == (count is None):
            raise ValueError("give exactly one of volume_fraction or count")
        if along is not None:
            along = [finite(f"along[{k}]", c, "1") for k, c in enumerate(along)]
            if len(along) != 3:
                raise ValueError(f"along: give 3 components, got {len(along)}")
        return np.asarray(
            self._sim.insert_random(
                self._species_index(species),
                [float(x) for x in lo],
                [float(x) for x in hi],
                -1.0
                if volume_fraction is None
                else finite("volume_fraction", volume_fraction, "1"),
                -1 if count is None else int(count),
                int(max_attempts),
                None if along is None else [float(c) for c in along],
            ),
            dtype=np.uint64,
        )

    def delete_in(self, lo: Sequence[float], hi: Sequence[float]) -> int:
        """Deletes the particles whose centre is inside [lo, hi] (m); returns how many."""
        return int(self._sim.delete_in([float(x) for x in lo], [float(x) for x in hi]))

    def delete_ids(self, ids: Any) -> int:
        """Deletes the particles with these ids; returns how many were removed."""
        return int(self._sim.delete_ids([int(i) for i in np.asarray(ids).ravel()]))

    def __repr__(self) -> str:
        species = ", ".join(s["name"] for s in self.config["species"])
        where = f"{self.geometry.name}, " if self.geometry is not None else ""
        return (
            f"Simulation({where}{len(self)} particles of {species}, "
            f"t = {self.time:.4g} s after {self.steps} steps of {self.dt:.4g} s)"
        )

    @property
    def timings(self) -> Timings:
        """Where the steps' wall-clock time went since the simulation was built or
        restored (s): ``steps``, ``total``, ``neighbors`` (list rebuilds), ``pairs`` (the
        pair loop: contact, colloid and lubrication forces, walls included),
        ``exchange`` (the fluid exchanges, solve included), ``fluid_forces`` (the
        hydrodynamic forces at every step), ``coupling`` (with a solved fluid: its
        ``exchanges``, ``fluid_solve``, ``voidage``, ``drag``, ``interpolation``, summed
        over the fluids of the run: a protocol stage that replaces the fluid keeps the
        parts of the one before) and
        ``coupling_overhead``, the coupling without the fluid solve over the pair loop
        (None without a solved fluid)."""
        result: Timings = json.loads(self._sim.timings())
        return result

    def fluid_observables(self) -> FluidObservables | None:
        """``pressure_drop`` (Pa), ``superficial_velocity`` (m/s) and ``mean_voidage`` of
        the coupled fluid (None without one)."""
        raw = self._sim.fluid_observables()
        return None if raw is None else json.loads(raw)  # type: ignore[no-any-return]

    def suggest_timestep(self, speed: float = 0.01) -> TimestepReport:
        """The time-step bounds (s) for impact ``speed`` (m/s): Rayleigh, Hertz collision,
        explicit lubrication, colloid stiffness, the stable bound and a suggestion
        (:func:`colloidem.suggest_timestep` gives them before a ``dt`` is chosen)."""
        result: TimestepReport = json.loads(
            self._sim.suggest_timestep(finite("speed", speed, "m/s"))
        )
        return result

    def step(self, n: int = 1) -> None:
        """Advances ``n`` steps (GIL released)."""
        self._sim.step(int(n))

    def run(
        self,
        until: float | Protocol,
        output: Output | None = None,
        progress: bool | None = None,
        *,
        force: bool = False,
        stop_at: float | None = None,
        callback: Callable[[Simulation], object] | None = None,
        callback_every: float | None = None,
    ) -> None:
        """Runs to simulated time ``until`` (s), or through a protocol
        (:class:`colloidem.Filtration`, :class:`colloidem.Backwash`,
        :class:`colloidem.PressureSteps`, or several chained with ``+``), writing
        ``output``. A protocol is checked first (:func:`colloidem.preflight`; ``force=True``
        runs it despite a refused check). A progress line shows on a terminal
        (``progress=None``: when stderr is a terminal). Ctrl-C stops at once and leaves the
        file complete: the frames so far plus a checkpoint; so does reaching ``stop_at``
        (s of simulated time, e.g. to split a long run over sessions), without an error.
        ``Output(..., resume=True)`` continues the run of an existing file instead, also to
        a later ``until`` (a plain run is extended); a further ``run(until=...)`` of this
        simulation into the file it has just written appends to it.

        ``callback(sim)`` runs every ``callback_every`` s of simulated time (a plain run:
        with a protocol, its stages' hooks do that work), after the steps and before the
        frame of its time; an exception it raises stops the run and is re-raised, the
        frames written so far kept."""
        from .protocols import Protocol

        if (callback is None) != (callback_every is None):
            raise ValueError("callback and callback_every (s) go together")
        hook = None
        if callback is not None:
            if isinstance(until, Protocol):
                raise ValueError(
                    "callback: a protocol run calls its stages' hooks; give a plain "
                    "run(until=...) a callback, or subclass the protocol's on_interval"
                )
            every = finite("callback_every", callback_every, "s")
            if every <= 0:
                raise ValueError(f"callback_every = {every} s is out of range: valid is > 0 s")
            hook = _Callback(callback, every)
        session = _Session(self, output, progress)
        if isinstance(until, Protocol):
            from .preflight import preflight

            preflight(self, until, force=force)
            session.stages = until.stages()
        else:
            session.until = finite("until", until, "s")
        if stop_at is not None:
            session.stop_at = finite("stop_at", stop_at, "s")
        stages = session.stages
        session.open()
        if session.finished:  # a finished run resumed: nothing to do
            session.close()
            return
        try:
            if session.until is not None:
                if hook is not None and session.next_hook == float("inf"):
                    session.next_hook = self.time + hook.every
                session.advance(session.until, hook)
            for k in range(session.stage, len(stages)):
                stage = stages[k]
                if not session.begun:
                    session.stage, session.busy = k, True
                    stage.begin(self)
                    session.write_fluid()  # the fluid the stage attached, with the frame
                    self.run_info.setdefault("protocols", []).append(stage.describe())
                    session.write_run_info()
                    if session.log is not None:
                        session.log.info(
                            "stage %d (%s) begins at t = %.6g s",
                            k,
                            stage.describe().get("kind"),
                            self.time,
                        )
                    session.next_hook = self.time + stage.every
                    session.begun, session.busy = True, False
                session.advance(stage.t0 + stage.duration, stage)
                session.begun = False
            session.stage, session.begun = len(stages), False
            session.finished = session.completed = True
        except _Stopped:
            session.completed = True
        except KeyboardInterrupt:
            session.completed = True  # the state is sound: keep it as the checkpoint
            raise
        finally:
            session.close()

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return float(self._sim.time)

    @property
    def dt(self) -> float:
        """Time step, s."""
        return float(self.config["dt"])

    @property
    def steps(self) -> int:
        """Steps done."""
        return int(self._sim.steps)

    @property
    def escaped(self) -> dict[str, int]:
        """Particles deleted so far because their centre left the domain, per face
        ("x-", "x+", ... "z+"; always 0 on periodic axes). An open face lets particles
        out; they are never left outside the domain. Kept in checkpoints."""
        faces = ("x-", "x+", "y-", "y+", "z-", "z+")
        return dict(zip(faces, (int(n) for n in self._sim.escaped), strict=True))

    @property
    def positions(self) -> NDArray[np.float64]:
        """Centres (N, 3), m."""
        return self._sim.positions()

    @property
    def velocities(self) -> NDArray[np.float64]:
        """Velocities (N, 3), m/s."""
        return self._sim.velocities()

    @property
    def angular_velocities(self) -> NDArray[np.float64]:
        """Angular velocities (N, 3), rad/s."""
        return self._sim.angular_velocities()

    @property
    def forces(self) -> NDArray[np.float64]:
        """Forces of the last step (N, 3), N, with the fluid's drag at the current
        velocities (the coupling's linear drag is integrated exactly in the kicks)."""
        return self._sim.forces()

    @property
    def ids(self) -> NDArray[np.uint64]:
        """Stable particle ids (N,)."""
        return self._sim.ids()

    @property
    def radii(self) -> NDArray[np.float64]:
        """Radii (N,), m."""
        return self._sim.radii()

    @property
    def coordination(self) -> NDArray[np.uint32]:
        """Contacts per particle at the last step (N,)."""
        return self._sim.coordination()

    def contacts(
        self, bond_gap: float | None = None, wall_gap: float | None = None
    ) -> ContactGraph:
        """Contact graph of the current state (clusters labelled by particle id); gaps in
        m, None for the profile defaults (see :mod:`colloidem.analysis`)."""
        return ContactGraph(self._sim.contacts(bond_gap, wall_gap), self.config["domain"])

    def events(self) -> NDArray[np.void]:
        """Every event logged so far (needs ``events=Events(...)``), as a table of
        :data:`colloidem.analysis.EVENT_DTYPE`."""
        return events_table(self._sim.events())

    def __len__(self) -> int:
        return int(self._sim.n_particles)


@dataclass(frozen=True)
class _Callback:
    """A user's function called as a plain run's interval hook."""

    function: Callable[[Simulation], object]
    every: float

    def on_interval(self, sim: Simulation, session: _Session) -> None:
        self.function(sim)


def _cadence(name: str) -> Any:
    """A :class:`_Session` attribute kept in the run's cadence (``colloidem_run::Cadence``:
    the due times of frames, fluid frames, checkpoints and the hook live once, in Rust)."""

    def get(self: _Session) -> Any:
        return self.sim._sim.cadence()[name]

    def put(self: _Session, value: Any) -> None:
        self.sim._sim.set_cadence({name: value})

    return property(get, put)


class _Session:
    """One call of :meth:`Simulation.run`: the output file, the protocol's stages and
    interval hook, the progress line, and what a checkpoint records to continue the run
    (:meth:`state`) or takes back from the file (:meth:`open`). The cadence (when frames,
    fluid frames, checkpoints and the hook are due) and the loop that keeps it are the
    run's, in Rust (``colloidem_run::Advance``)."""

    last_frame = _cadence("last_frame")
    next_frame = _cadence("next_frame")
    next_ckpt = _cadence("next_ckpt")
    next_fluid = _cadence("next_fluid")
    next_hook = _cadence("next_hook")

    def __init__(self, sim: Simulation, output: Output | None, progress: bool | None) -> None:
        self.sim = sim
        self.output = output
        self.show = shown(progress)
        self.log: RunLog | None = None
        self.completed = False
        self.finished = False
        self.stages: list[Protocol] = []
        self.until: float | None = None
        self.stop_at = float("inf")
        #: The stage running (or next to begin), and whether it has begun.
        self.stage = 0
        self.begun = False
        #: Inside a stage's begin or interval hook: an interrupt there leaves a state
        #: between two bookkeeping points, which is not checkpointed.
        self.busy = False
        # a fresh cadence: nothing due, no intervals (open() sets the output's)
        sim._sim.set_cadence(
            {
                "frame_every": None,
                "checkpoint_every": None,
                "fluid_every": None,
                "last_frame": -1,
                "next_frame": float("inf"),
                "next_ckpt": float("inf"),
                "next_fluid": float("inf"),
                "next_hook": float("inf"),
            }
        )

    def plan(self) -> dict[str, Any]:
        """What the run is: its stages' parameters, or its end time."""
        return {"stages": [s.signature() for s in self.stages], "until": self.until}

    def open(self) -> None:
        out = self.output
        if out is None:
            return
        every = finite("every", out.every, "s")
        if every <= 0:
            raise ValueError(f"every = {every} s is out of range: valid is > 0 s")
        if out.checkpoint_every is not None:
            ce = finite("checkpoint_every", out.checkpoint_every, "s")
            if ce <= 0:
                raise ValueError(f"checkpoint_every = {ce} s is out of range: valid is > 0 s")
        if out.fluid_every is not None:
            fluid_every = finite("fluid_every", out.fluid_every, "s")
            if fluid_every <= 0:
                raise ValueError(f"fluid_every = {fluid_every} s is out of range: valid is > 0 s")
        self.sim._sim.set_cadence(
            {
                "frame_every": every,
                "checkpoint_every": out.checkpoint_every or None,
                "fluid_every": out.fluid_every,
            }
        )
        if out.resume and os.path.exists(out.path):
            self.resume()
            self.log = RunLog(out.path)
            self.log.info("resumed at t = %.6g s (step %d)", self.sim.time, self.sim.steps)
            return
        if (
            os.path.exists(out.path)
            and not out.overwrite
            and self.sim._written == os.path.realpath(out.path)
        ):
            self.resume(reload=False)  # the next chunk of this simulation's run: appended
            self.log = RunLog(out.path)
            self.log.info("appended from t = %.6g s (step %d)", self.sim.time, self.sim.steps)
            return
        if os.path.exists(out.path) and not out.overwrite:
            raise ValueError(
                f"{os.fspath(out.path)} exists: continue its run with Output(..., "
                "resume=True), or replace it with Output(..., overwrite=True) (a case: "
                "--resume or --overwrite)"
            )
        if out.fluid_every is not None:
            if "fluid" not in self.sim.config and self.sim.fluid_cell is None:
                raise ValueError(
                    "fluid_every: the simulation has no fluid, nor a fluid_cell for a "
                    "protocol to attach one"
                )
            self.next_fluid = self.sim.time
        self.sim._sim.open_output(os.fspath(out.path), json.dumps(self.sim.run_info))
        self.write_frame()
        self.next_frame = self.sim.time + every
        if out.checkpoint_every:
            self.next_ckpt = self.sim.time + finite("checkpoint_every", out.checkpoint_every, "s")
        self.log = RunLog(out.path)
        self.log.info(
            "started at t = %.6g s, %d particles, dt = %.4g s",
            self.sim.time,
            len(self.sim),
            self.sim.dt,
        )
        self.write_checkpoint()  # a run killed from now on can be continued

    def extends(self, stored_plan: dict[str, Any]) -> bool:
        """Whether this run's plan continues ``stored_plan`` further in time: both plain
        runs (no protocol), this one to a later or the same end."""
        plan = self.plan()
        return (
            not plan["stages"]
            and not stored_plan["stages"]
            and stored_plan["until"] is not None
            and plan["until"] >= stored_plan["until"]
        )

    def resume(self, reload: bool = True) -> None:
        """Continues the output's file: checks it was written by this configuration and
        plan (or a plain run to an earlier end: it is extended), takes the simulation to
        its checkpoint (unless ``reload`` is false: a chunked run of the simulation that
        wrote it goes on from its state as it is), truncates the file to the checkpoint
        and restores the cadence and the protocol's state."""
        assert self.output is not None
        path = os.fspath(self.output.path)
        stored = stored_session(path)
        sim = self.sim
        mine, theirs = json.loads(sim._sim.config_json()), stored["config"]
        if _without_fluid(mine) != _without_fluid(theirs):
            keys = sorted(
                k for k in (set(mine) | set(theirs)) - {"fluid"} if mine.get(k) != theirs.get(k)
            )
            raise ValueError(
                f"{path} cannot be continued: it was written by a different configuration "
                f"(differs in {', '.join(keys)})"
            )
        plan = self.plan()
        extends = self.extends(stored["plan"])
        if stored["plan"] != plan and not extends:
            had = [s.get("kind") for s in stored["plan"]["stages"]] or stored["plan"]["until"]
            given = [s.get("kind") for s in plan["stages"]] or plan["until"]
            raise ValueError(
                f"{path} cannot be continued: it was written by a different protocol "
                f"(stored {had}, given {given}; the stages and their parameters must match)"
            )
        if reload:
            sim._sim.load_checkpoint(path)
            sim.config = json.loads(sim._sim.config_json())
            sim.run_info = stored["run_info"]
        try:
            sim._sim.reopen_output(path, json.dumps(sim.run_info))
        except OSError as e:
            # a write that failed part-way (disk full) can damage the file's link index
            # while its checkpoint reads intact: continue from a clean copy
            print(f"{path}: {e}; continuing from an intact copy", file=sys.stderr)
            rewrite_intact(path)
            sim._sim.reopen_output(path, json.dumps(sim.run_info))
        state = stored
        for stage, st in zip(self.stages, state["stages_state"], strict=False):
            stage.restore(st)
        self.stage, self.begun, self.finished = state["stage"], state["begun"], state["finished"]
        if extends and plan["until"] > stored["plan"]["until"]:
            self.finished = False  # a finished plain run goes on to its new end
        self.last_frame = state["last_frame"]
        self.next_frame, self.next_ckpt = state["next_frame"], state["next_ckpt"]
        self.next_fluid, self.next_hook = state["next_fluid"], state["next_hook"]
        if self.output.every != state["output"]["every"]:  # a new frame interval from now
            self.next_frame = min(self.next_frame, sim.time + self.output.every)

    def state(self) -> dict[str, Any]:
        """What the checkpoint records to continue this run."""
        out = self.output
        assert out is not None
        running = self.stages[: self.stage + 1] if self.begun else self.stages[: self.stage]
        return {
            "version": 1,
            "plan": self.plan(),
            "stage": self.stage,
            "begun": self.begun,
            "finished": self.finished,
            "stages_state": [
                s.state(self.sim if self.begun and k == self.stage else None)
                for k, s in enumerate(running)
            ],
            "last_frame": self.last_frame,
            "next_frame": self.next_frame,
            "next_ckpt": self.next_ckpt,
            "next_fluid": self.next_fluid,
            "next_hook": self.next_hook,
            "run_info": self.sim.run_info,
            "fluid_cell": self.sim.fluid_cell,
            "coupling": self.sim.coupling.to_config(),
            "output": {
                "every": out.every,
                "checkpoint_every": out.checkpoint_every,
                "fluid_every": out.fluid_every,
            },
        }

    def write_checkpoint(self) -> None:
        self.sim._sim.write_checkpoint(json.dumps(self.state()))
        if self.log is not None:
            self.log.info("checkpoint at t = %.6g s (step %d)", self.sim.time, self.sim.steps)
        if self.output is not None and self.output.after_checkpoint is not None:
            self.output.after_checkpoint(os.fspath(self.output.path))

    def write_frame(self) -> None:
        """Writes a frame, with the fluid's fields if due."""
        self.sim._sim.write_frames()

    def write_fluid(self) -> None:
        """Adds the fluid's fields to the frame just written, if due and there is a fluid
        (a protocol that attaches one at its start adds them to the frame of that time)."""
        self.sim._sim.write_fluid_if_due()

    def write_run_info(self) -> None:
        if self.output is not None:
            self.sim._sim.append_row(
                "protocol_stages",
                ["start"],
                ["s"],
                [self.sim.time],
                run=json.dumps(self.sim.run_info),
            )

    def record(self, group: str, row: dict[str, tuple[float, str]]) -> None:
        """Appends a table row ``{column: (value, unit)}`` to the output, if any."""
        if self.output is not None:
            names = list(row)
            self.sim._sim.append_row(
                group, names, [row[n][1] for n in names], [float(row[n][0]) for n in names]
            )

    def advance(self, until: float, hook: Any = None) -> None:
        """Steps to ``until`` (s) with the hook's interval, frames and checkpoints, in the
        order of ``colloidem_run::Advance``: a checkpoint (and a stop) comes right after
        the steps, before the hook and frame due at the same time, so that a checkpoint
        holds the state of a step just done (the hook's insertions and deletions follow
        it); a resumed run does the pending hook and frame first."""
        sim = self.sim

        def on_interval() -> None:
            self.busy = True
            hook.on_interval(sim, self)
            self.busy = False

        label = str(hook.describe().get("kind", "run")) if hasattr(hook, "describe") else "run"
        bar = Bar(label, sim.time, until, self.show)
        try:
            stopped = sim._sim.advance(
                until,
                self.stop_at,
                None if hook is None else float(hook.every),
                on_interval,
                self.write_checkpoint,
                lambda: bar.update(sim.time),
            )
            bar.update(sim.time)
        finally:
            bar.close()
        if stopped:
            raise _Stopped

    def close(self) -> None:
        if self.output is None:
            return
        # a blown-up state is not checkpointed (its frames stay), nor one interrupted
        # half-way through a stage's bookkeeping: the previous checkpoint stands
        if self.completed and not self.busy:
            if self.sim.steps != self.last_frame:
                self.write_frame()
            self.write_checkpoint()
            self.sim._written = os.path.realpath(self.output.path)
        else:
            self.sim._written = None
        self.sim._sim.close_output()
        if self.log is not None:
            how = (
                "finished"
                if self.finished
                else "stopped"
                if self.completed
                else "ended by an error"
            )
            self.log.info("%s at t = %.6g s (step %d)", how, self.sim.time, self.sim.steps)
            self.log.close()
            self.log = None
