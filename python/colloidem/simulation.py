"""The DEM simulation from Python: species, domain, walls, interactions, lubrication,
a prescribed flow; run with HDF5 output, progress on a terminal, Ctrl-C safe.

The Rust core runs with the GIL released; state comes back as numpy arrays (SI).
"""

from __future__ import annotations

import json
import os
import sys
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from ._validate import finite
from .flows import Flow
from .fluid import Coupling, Fluid
from .interactions import XDLVO
from .materials import Material
from .medium import Water
from .walls import Wall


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

    def to_config(self) -> dict[str, Any]:
        if self.microgel is None:
            body: dict[str, Any] = {"hard": {"radius": self.radius}}
            factor = 1.0
        else:
            body = {"microgel": self.microgel.to_config()}
            factor = 0.975  # hydrodynamic radius of a microgel (SPEC §1.4)
        return {
            "name": self.name,
            "body": body,
            "material": self.material.to_config(),
            "hydrodynamic_factor": factor,
        }


@dataclass(frozen=True)
class Domain:
    """The box: corners ``lo``, ``hi`` (m) and periodic axes."""

    lo: Sequence[float]
    hi: Sequence[float]
    periodic: Sequence[bool] = (False, False, False)

    def to_config(self) -> dict[str, Any]:
        lo = [finite(f"domain.lo[{k}]", x, "m") for k, x in enumerate(self.lo)]
        hi = [finite(f"domain.hi[{k}]", x, "m") for k, x in enumerate(self.hi)]
        if len(lo) != 3 or len(hi) != 3 or len(self.periodic) != 3:
            raise ValueError("domain lo, hi (m) and periodic need 3 components each")
        return {"lo": lo, "hi": hi, "periodic": [bool(p) for p in self.periodic]}


@dataclass(frozen=True)
class Lubrication:
    """Squeeze-film lubrication (SPEC §2.6): held constant below ``min_gap`` (m), off
    beyond ``range`` (m, default half the smallest radius). Integrated implicitly."""

    min_gap: float = 1e-9
    range: float | None = None

    def to_config(self) -> dict[str, Any]:
        return {
            "min_gap": finite("min_gap", self.min_gap, "m"),
            "range": None if self.range is None else finite("range", self.range, "m"),
        }


@dataclass(frozen=True)
class Output:
    """HDF5 output: a frame every ``every`` seconds of simulated time, a checkpoint every
    ``checkpoint_every`` seconds (default: at the end, and when interrupted), and the
    coupled fluid's fields with the first frame at or after every ``fluid_every`` seconds
    (None: no fluid frames)."""

    path: str | os.PathLike[str]
    every: float
    checkpoint_every: float | None = None
    fluid_every: float | None = None


class Simulation:
    """A DEM simulation (see the README for the parameters; SI units).

    ``dt`` above the stability bound of :meth:`suggest_timestep` is refused unless
    ``allow_unstable_dt=True``.
    """

    def __init__(
        self,
        *,
        medium: Water,
        species: Sequence[Species],
        domain: Domain,
        walls: Sequence[Wall] = (),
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
    ) -> None:
        if not species:
            raise ValueError("species: at least one species is needed")
        names = [s.name for s in species]
        if len(set(names)) != len(names):
            raise ValueError(f"species names must be unique, got {names}")
        self._species = {s.name: k for k, s in enumerate(species)}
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
            "seed": int(seed),
            "skin": None if skin is None else finite("skin", skin, "m"),
            "allow_unstable_dt": bool(allow_unstable_dt),
        }
        self._sim = _core.Simulation(json.dumps(self.config))
        if fluid is not None:
            if flow is not None:
                raise ValueError("give either a prescribed flow or a fluid, not both")
            coupling = coupling or Coupling()
            self.config["fluid"] = {
                "fluid": fluid.config,
                "walls": fluid.walls_config,
                "coupling": coupling.to_config(),
            }
            self._sim.attach_fluid(
                fluid._fluid,
                json.dumps(self.config["fluid"]["coupling"]),
                json.dumps(self.config["fluid"]),
            )

    @classmethod
    def from_checkpoint(cls, path: str | os.PathLike[str]) -> Simulation:
        """Continues a run from the ``/checkpoint`` of an output file (with its coupled
        fluid, if it had one)."""
        obj = cls.__new__(cls)
        obj._sim = _core.Simulation.from_checkpoint(os.fspath(path))
        obj.config = json.loads(obj._sim.config_json())
        obj._species = {s["name"]: k for k, s in enumerate(obj.config["species"])}
        return obj

    def _species_index(self, species: str | int) -> int:
        if isinstance(species, int):
            return species
        if species not in self._species:
            raise ValueError(f"unknown species {species!r}: defined are {list(self._species)}")
        return self._species[species]

    def add_particles(
        self, species: str | int, positions: Any, velocities: Any = None
    ) -> NDArray[np.uint64]:
        """Adds particles at ``positions`` (N, 3) m with ``velocities`` (N, 3) m/s; returns
        their ids. Overlaps beyond 1 % of a radius, positions outside the domain and
        non-finite values are refused."""
        x = np.ascontiguousarray(positions, dtype=np.float64).reshape(-1, 3)
        v = (
            None
            if velocities is None
            else np.ascontiguousarray(velocities, dtype=np.float64).reshape(-1, 3)
        )
        return np.asarray(
            self._sim.add_particles(self._species_index(species), x, v), dtype=np.uint64
        )

    def insert_random(
        self,
        species: str | int,
        lo: Sequence[float],
        hi: Sequence[float],
        *,
        volume_fraction: float | None = None,
        count: int | None = None,
        max_attempts: int = 100_000,
    ) -> NDArray[np.uint64]:
        """Inserts particles at random non-overlapping positions in the box [lo, hi] (m),
        ``count`` of them or enough to reach ``volume_fraction`` in it (seeded RNG)."""
        if (volume_fraction is None) == (count is None):
            raise ValueError("give exactly one of volume_fraction or count")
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
            ),
            dtype=np.uint64,
        )

    def delete_in(self, lo: Sequence[float], hi: Sequence[float]) -> int:
        """Deletes the particles whose centre is inside [lo, hi] (m); returns how many."""
        return int(self._sim.delete_in([float(x) for x in lo], [float(x) for x in hi]))

    def suggest_timestep(self, speed: float = 0.01) -> dict[str, Any]:
        """The time-step bounds (s) for impact ``speed`` (m/s): Rayleigh, Hertz collision,
        explicit lubrication, colloid stiffness, the stable bound and a suggestion."""
        result: dict[str, Any] = json.loads(
            self._sim.suggest_timestep(finite("speed", speed, "m/s"))
        )
        return result

    def step(self, n: int = 1) -> None:
        """Advances ``n`` steps (GIL released)."""
        self._sim.step(int(n))

    def run(self, until: float, output: Output | None = None, progress: bool | None = None) -> None:
        """Runs to simulated time ``until`` (s), writing ``output``. A progress line shows
        on a terminal (``progress=None``: when stderr is a terminal). Ctrl-C stops at once
        and leaves the file complete: the frames so far plus a checkpoint."""
        until = finite("until", until, "s")
        show = sys.stderr.isatty() if progress is None else progress
        writer = None
        if output is not None:
            every = finite("every", output.every, "s")
            if every <= 0:
                raise ValueError(f"every = {every} s is out of range: valid is > 0 s")
            self._sim.open_output(os.fspath(output.path))
            writer = output
        next_fluid = self._next_fluid(output, self.time)
        if writer is not None:
            next_fluid = self._write_frame(next_fluid, output)
        last_frame = self.steps
        start_t, start_wall = self.time, _time.monotonic()
        next_frame = self.time + output.every if output else float("inf")
        next_ckpt = (
            self.time + output.checkpoint_every
            if output and output.checkpoint_every
            else float("inf")
        )
        completed = False
        try:
            while self.time < until - 0.5 * self.dt:
                target = min(until, next_frame, next_ckpt)
                steps = max(1, round((target - self.time) / self.dt))
                self._sim.run_steps(steps)
                if writer is not None and self.time >= next_frame - 0.5 * self.dt:
                    next_fluid = self._write_frame(next_fluid, writer)
                    last_frame = self.steps
                    next_frame += writer.every
                if writer is not None and self.time >= next_ckpt - 0.5 * self.dt:
                    self._sim.write_checkpoint()
                    next_ckpt += writer.checkpoint_every or float("inf")
                if show:
                    done = (self.time - start_t) / max(until - start_t, 1e-300)
                    rate = (self.time - start_t) / max(_time.monotonic() - start_wall, 1e-9)
                    bar = "#" * int(30 * done)
                    print(
                        f"\r[{bar:<30}] {100 * done:5.1f}%  t = {self.time:.4g} s  "
                        f"({rate:.3g} s/s)",
                        end="",
                        file=sys.stderr,
                        flush=True,
                    )
            completed = True
        except KeyboardInterrupt:
            completed = True  # the state is sound: keep it as the checkpoint
            raise
        finally:
            if show:
                print(file=sys.stderr)
            if writer is not None:
                if completed:  # a blown-up state is not checkpointed; its frames stay
                    if self.steps != last_frame:
                        self._write_frame(next_fluid, writer)
                    self._sim.write_checkpoint()
                self._sim.close_output()

    def _next_fluid(self, output: Output | None, now: float) -> float:
        """Time of the first fluid frame (inf: none)."""
        if output is None or output.fluid_every is None:
            return float("inf")
        every = finite("fluid_every", output.fluid_every, "s")
        if every <= 0:
            raise ValueError(f"fluid_every = {every} s is out of range: valid is > 0 s")
        if "fluid" not in self.config:
            raise ValueError("fluid_every: the simulation has no fluid")
        return now

    def _write_frame(self, next_fluid: float, output: Output) -> float:
        """Writes a frame, with the fluid if due; returns the next fluid time."""
        self._sim.write_frame()
        if self.time >= next_fluid - 0.5 * self.dt:
            self._sim.write_fluid_frame()
            every = float(output.fluid_every or 0.0)
            while next_fluid <= self.time + 0.5 * self.dt:
                next_fluid += every
        return next_fluid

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
        """Forces of the last step (N, 3), N."""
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

    def __len__(self) -> int:
        return int(self._sim.n_particles)
