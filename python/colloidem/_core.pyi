"""Type stubs of the Rust extension (configurations as JSON strings, arrays as numpy, SI
units). Checked against the built module by ``mypy.stubtest`` in CI."""

from collections.abc import Callable, Sequence
from os import PathLike
from typing import Any, TypedDict, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "FEED_SLAB_DIAMETERS",
    "RECORD_EVERY",
    "plan_toml",
    "read_plan",
    "run_plan",
    "Simulation",
    "Fluid",
    "load_stl",
    "check_run_file",
    "automatic_interval",
    "schedule_value",
    "schedule_integral",
    "__version__",
    "material",
    "material_names",
    "validate_material",
    "water",
    "hamaker_constant",
    "profile",
    "rough_profile",
    "save_profile",
    "contacts",
    "slab_profiles",
    "solid_fraction",
    "backwash_efficiency",
    "msd",
    "diffusion_coefficient",
    "collector_deposit",
    "channel_deposit",
    "collector_efficiency",
    "wilson_interval",
    "event_kinds",
]

__version__: str

_Path = str | PathLike[str]
_Vec = Sequence[float]
#: A contact-graph or profile result: named numpy arrays and numbers.
_Result = dict[str, Any]

def material(name: str) -> str: ...
def automatic_interval(config: str, dt: float) -> int: ...
def schedule_value(times: Sequence[float], values: Sequence[float], t: float) -> float: ...
def schedule_integral(
    times: Sequence[float], values: Sequence[float], a: float, b: float
) -> float: ...
def material_names() -> list[str]: ...
def validate_material(json: str) -> str: ...
def water(json: str) -> str: ...
def hamaker_constant(m1: str, m2: str, water: str) -> float: ...
def profile(request: str) -> _Result: ...
def rough_profile(request: str) -> _Result: ...
def save_profile(request: str, path: _Path) -> None: ...
def load_stl(path: _Path, scale: float, require_closed: bool) -> str: ...
def check_run_file(path: _Path) -> None: ...

RECORD_EVERY: float
FEED_SLAB_DIAMETERS: float

def run_plan(plan: str, existing: str, stop_at: float) -> str: ...
def plan_toml(plan: str) -> str: ...
def read_plan(path: _Path) -> str: ...
def event_kinds() -> list[str]: ...
def contacts(
    positions: ArrayLike,
    radii: ArrayLike,
    domain: str,
    walls: str,
    bond_gap: float | None,
    wall_gap: float | None,
    ids: ArrayLike | None = None,
) -> _Result: ...
def slab_profiles(
    positions: ArrayLike,
    radii: ArrayLike,
    domain: str,
    pairs: ArrayLike,
    coordination: ArrayLike,
    axis: int,
    lo: float,
    hi: float,
    width: float,
    area: float | None = None,
) -> _Result: ...
def solid_fraction(
    positions: ArrayLike, radii: ArrayLike, lo: _Vec, hi: _Vec, domain: str | None = None
) -> tuple[float, str]: ...
def backwash_efficiency(n_attached: ArrayLike) -> list[float]: ...
def msd(
    positions: ArrayLike, lags: Sequence[int], domain: str | None = None
) -> NDArray[np.float64]: ...

class _DiffusionFit(TypedDict):
    coefficient: float
    std_error: float
    intercept: float
    groups: int

def diffusion_coefficient(
    positions: ArrayLike,
    frame_dt: float,
    lags: Sequence[int],
    axes: Sequence[int],
    domain: str | None = None,
) -> _DiffusionFit: ...
def collector_efficiency(
    attached: int, released: int, area_ratio: float = 1.0, confidence: float = 0.95
) -> tuple[float, float, float]: ...
def wilson_interval(k: int, n: int, z: float) -> tuple[float, float]: ...

class _CollectorDeposit(TypedDict):
    released: int
    reached: int
    passed: int
    remaining: int
    steps: int
    area_ratio: float
    reached_from: list[float]

def collector_deposit(
    collector_radius: float,
    porosity: float,
    approach_velocity: float,
    particle_radius: float,
    particle_density: float,
    fluid_density: float,
    viscosity: float,
    temperature: float,
    gravity: float,
    released: int,
    release_radius: float,
    dt: float,
    max_time: float,
    seed: int,
    wall_mobility: str,
    hamaker: float,
) -> _CollectorDeposit: ...

class _ChannelDeposit(TypedDict):
    released: int
    reached: int
    passed: int
    remaining: int
    steps: int
    inlet_flux: float
    diffusivity: float
    shear_rate: float
    deposited_at: list[float]
    x: list[float]
    sherwood: list[float]
    sherwood_error: list[float]
    leveque: list[float]

def channel_deposit(
    height: float,
    length: float,
    mean_velocity: float,
    particle_radius: float,
    particle_density: float,
    viscosity: float,
    temperature: float,
    released: int,
    dt: float,
    max_time: float,
    seed: int,
    edges: Sequence[float],
) -> _ChannelDeposit: ...

@final
class Simulation:
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def escaped(self) -> list[int]: ...
    @property
    def n_particles(self) -> int: ...
    def __new__(cls, config: str) -> Simulation: ...
    @staticmethod
    def from_checkpoint(
        path: _Path,
        interactions: str | None = None,
        dt: float | None = None,
        inertia_scale: float | None = None,
    ) -> Simulation: ...
    def load_checkpoint(self, path: _Path) -> None: ...
    def config_json(self) -> str: ...
    def add_particles(
        self,
        species: int,
        positions: ArrayLike,
        velocities: ArrayLike | None = None,
        max_overlap: float | None = None,
    ) -> list[int]: ...
    def relax_overlaps(self, target: float, max_iterations: int) -> str: ...
    def insert_random(
        self,
        species: int,
        lo: _Vec,
        hi: _Vec,
        volume_fraction: float,
        count: int,
        max_attempts: int,
        along: _Vec | None = None,
    ) -> list[int]: ...
    def delete_in(self, lo: _Vec, hi: _Vec) -> int: ...
    def delete_ids(self, ids: Sequence[int]) -> int: ...
    def attach_fluid(
        self, fluid: Fluid, coupling: str, stored: str, keep_state: bool = False
    ) -> None: ...
    def continues_fluid(self, fluid: str, walls: str) -> bool: ...
    def stage_begin(self, stage: str, path: str, fluid: str) -> str: ...
    def stage_interval(
        self, stage: str, path: str, state: str
    ) -> tuple[str, list[tuple[str, str, float]]]: ...
    def inlet_slab(
        self, stage: str, path: str, species: int
    ) -> tuple[list[float], list[float]]: ...
    def species_radii(self) -> list[float]: ...
    def suggest_timestep(self, speed: float) -> str: ...
    def run_steps(self, n: int) -> None: ...
    def step(self, n: int) -> None: ...
    def cadence(self) -> dict[str, float | int | None]: ...
    def set_cadence(self, values: dict[str, float | int | None]) -> None: ...
    def advance(
        self,
        until: float,
        stop_at: float,
        hook_every: float | None,
        hook: Callable[[], object],
        checkpoint: Callable[[], object],
        progress: Callable[[], object],
    ) -> bool: ...
    def open_output(self, path: _Path, run: str | None = None) -> None: ...
    def reopen_output(self, path: _Path, run: str | None = None) -> str | None: ...
    def append_row(
        self,
        group: str,
        names: Sequence[str],
        units: Sequence[str],
        values: Sequence[float],
        run: str | None = None,
    ) -> None: ...
    def write_frames(self) -> None: ...
    def write_fluid_if_due(self) -> None: ...
    def write_checkpoint(self, session: str | None = None) -> None: ...
    def close_output(self) -> None: ...
    def timings(self) -> str: ...
    def fluid_observables(self) -> str | None: ...
    def positions(self) -> NDArray[np.float64]: ...
    def velocities(self) -> NDArray[np.float64]: ...
    def angular_velocities(self) -> NDArray[np.float64]: ...
    def forces(self) -> NDArray[np.float64]: ...
    def ids(self) -> NDArray[np.uint64]: ...
    def radii(self) -> NDArray[np.float64]: ...
    def coordination(self) -> NDArray[np.uint32]: ...
    def contacts(self, bond_gap: float | None = None, wall_gap: float | None = None) -> _Result: ...
    def events(self) -> _Result: ...

@final
class Fluid:
    def __new__(cls, config: str, walls: str) -> Fluid: ...
    def solve_steady(self, tol: float, max_iterations: int) -> str: ...
    def step(self, dt: float, time: float) -> str: ...
    def velocity(self) -> NDArray[np.float64]: ...
    def pressure(self) -> NDArray[np.float64]: ...
    def voidage(self) -> NDArray[np.float64]: ...
    def solid(self) -> NDArray[np.bool_]: ...
    def pressure_drop(self) -> float: ...
    def superficial_velocity(self) -> float: ...
