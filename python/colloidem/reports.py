"""The shapes of the fixed-layout results (typed dictionaries; plain dicts at run time):
where a simulation's time went, the coupled fluid's observables, the time-step bounds and
a potential profile's summary. SI units."""

from __future__ import annotations

from typing import Literal, TypedDict


class CouplingTimings(TypedDict):
    """The coupling's part of :class:`Timings`, s (``exchanges``: a count)."""

    exchanges: int
    fluid_solve: float
    voidage: float
    drag: float
    interpolation: float


class Timings(TypedDict):
    """Where the steps' wall-clock time went (:attr:`colloidem.Simulation.timings`), s:
    ``steps`` (a count), ``total``, ``neighbors``, ``pairs``, ``exchange``,
    ``fluid_forces``, the ``coupling``'s parts (None without a solved fluid) and
    ``coupling_overhead`` (a ratio, None without a solved fluid)."""

    steps: int
    total: float
    neighbors: float
    pairs: float
    exchange: float
    fluid_forces: float
    coupling: CouplingTimings | None
    coupling_overhead: float | None


class FluidObservables(TypedDict):
    """The coupled fluid's observables (:meth:`colloidem.Simulation.fluid_observables`):
    ``pressure_drop`` (Pa), ``superficial_velocity`` (m/s), ``mean_voidage`` (1), fluid
    ``steps`` so far and the sums of the first two after each fluid step (Pa, m/s)."""

    pressure_drop: float
    superficial_velocity: float
    mean_voidage: float
    steps: int
    pressure_drop_sum: float
    superficial_velocity_sum: float


#: The bound that sets a :class:`TimestepReport`'s stable step.
Limit = Literal[
    "rayleigh", "hertz_collision", "explicit_lubrication", "colloid_stiffness", "adhesive_contact"
]


class TimestepReport(TypedDict):
    """The time-step bounds of a configured system (:func:`colloidem.suggest_timestep`),
    s: ``rayleigh``, ``hertz_collision``, ``explicit_lubrication``, ``colloid_stiffness``
    and ``adhesive_contact`` (None where the system has no such bound), whether
    lubrication is implicit, the ``stable`` bound, which bound it is (``limited_by``) and
    the ``suggested`` step."""

    rayleigh: float
    hertz_collision: float
    explicit_lubrication: float | None
    colloid_stiffness: float | None
    adhesive_contact: float | None
    lubrication_implicit: bool
    stable: float
    limited_by: Limit
    suggested: float


class ProfileSummary(TypedDict):
    """A potential profile's derived quantities (:meth:`colloidem.Profile.summary`):
    energies in kT, separations in m (the extrema None where the profile has none),
    forces in N, the Stokes velocity in m/s, and the law's parameters: Hamaker constant
    (J, ``hamaker_lifshitz`` whether from Lifshitz theory), surface potentials (V), Debye
    and acid–base decay lengths (m), acid–base free energy of adhesion (J/m²)."""

    barrier_kT: float | None
    barrier_distance: float | None
    secondary_minimum_kT: float | None
    secondary_minimum_distance: float | None
    primary_minimum_kT: float | None
    max_attractive_force: float
    secondary_max_attractive_force: float
    stokes_velocity: float
    hamaker: float
    hamaker_lifshitz: bool
    potential_1: float
    potential_2: float
    debye_length: float
    delta_g_ab: float
    decay_length: float
