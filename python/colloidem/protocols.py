"""Filtration and backwash protocols (SPEC §7): filtration at constant mean velocity or
constant transmembrane pressure with the feed volume fraction kept by insertion upstream
and deletion at the outlet; backwash from a saved state keeping only attached particles
with the study's stepped velocity schedule (or any other); pressure-step schedules of the
soft-cake study; protocols chained with ``+`` in one run.

Schedules are piecewise-linear ``[(t, value), ...]`` in the protocol's own time (t = 0 at
its start), strictly increasing in t; a protocol is run by :meth:`Simulation.run`.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from . import _core
from ._validate import finite

if TYPE_CHECKING:
    from .simulation import Simulation, _Session

Schedule = list[tuple[float, float]]

#: Longest default interval between a protocol's records and feed refills, s.
RECORD_EVERY = 1e-4


def schedule(points: float | Sequence[tuple[float, float]], name: str, unit: str) -> Schedule:
    """A checked schedule: a constant or [(t s, value), ...] with strictly increasing t ≥ 0."""
    if isinstance(points, (int, float)):
        return [(0.0, finite(name, points, unit))]
    pts = [(finite(f"{name} time", t, "s"), finite(name, v, unit)) for t, v in points]
    if not pts:
        raise ValueError(f"{name} schedule is empty: give at least one (time s, value {unit})")
    times = [t for t, _ in pts]
    if times[0] < 0:
        raise ValueError(f"{name} schedule starts at t = {times[0]} s: valid is t >= 0 s")
    for a, b in zip(times, times[1:], strict=False):
        if b <= a:
            raise ValueError(
                f"{name} schedule times (s) must be strictly increasing, got {a} then {b}"
            )
    return pts


def value_at(points: Schedule, t: float) -> float:
    """The schedule's value at ``t`` (held constant outside its times): the core's
    ``Schedule::value``, which the fluid's inlet follows too."""
    return float(_core.schedule_value([p[0] for p in points], [p[1] for p in points], t))


def integral(points: Schedule, t_a: float, t_b: float) -> float:
    """∫ value dt over [t_a, t_b] of the piecewise-linear schedule (held constant outside
    its times), exact: the core's ``Schedule::integral``."""
    return float(_core.schedule_integral([p[0] for p in points], [p[1] for p in points], t_a, t_b))


def _shift(points: Schedule, t0: float, scale: float = 1.0) -> list[tuple[float, float]]:
    """The schedule in simulation time (starting at ``t0``), values times ``scale``."""
    return [(t0 + t, scale * v) for t, v in points]


class Protocol:
    """A stage of a run (or several chained with ``+``)."""

    #: Length of the stage, s.
    duration: float = 0.0
    #: Interval between its bookkeeping (insertion, deletion, records), s.
    every: float = 0.0

    def stages(self) -> list[Protocol]:
        """The stages, in order."""
        return [self]

    def __add__(self, other: Protocol) -> Chain:
        return Chain([*self.stages(), *other.stages()])

    def begin(self, sim: Simulation) -> None:
        """Prepares the simulation at the stage's start (fluid, particles)."""
        raise NotImplementedError

    def on_interval(self, sim: Simulation, session: _Session) -> None:
        """Bookkeeping every :attr:`every` seconds."""
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        """What the output stores about the stage under ``/run``."""
        raise NotImplementedError

    def stage_configs(self) -> list[dict[str, Any]]:
        """The stages as a plan's ``stages`` (``colloidem_run::Stage``): what the Rust run
        executes (:func:`colloidem.plan.run`)."""
        raise ValueError(
            f"{type(self).__name__} has no Rust stage: a plan runs Filtration, "
            "PressureSteps and Backwash stages"
        )

    def max_speed(self, sim: Simulation) -> float:
        """Largest mean fluid speed the stage imposes (m/s), for pre-flight checks."""
        raise NotImplementedError

    #: Keys of :meth:`describe` set by running the stage, not by its parameters.
    RUNTIME_KEYS: ClassVar[tuple[str, ...]] = ("start", "every", "attached_initial")

    def signature(self) -> dict[str, Any]:
        """The stage's parameters as JSON types: a resumed run's stages must match the
        stored ones."""
        sig = {k: v for k, v in self.describe().items() if k not in self.RUNTIME_KEYS}
        sig["every"] = getattr(self, "_every", None)
        result: dict[str, Any] = json.loads(json.dumps(sig))
        return result

    def state(self, sim: Simulation | None) -> dict[str, Any]:
        """What the stage keeps beyond the simulation's state, for a checkpoint: its start
        time (s), interval (s) and counts; with ``sim`` (the stage is running) also the
        partial sums of its current averaging window."""
        raise NotImplementedError

    def restore(self, state: dict[str, Any]) -> None:
        """Takes back a :meth:`state` to continue the stage (nothing is done to the
        simulation: its state, fluid included, comes from the checkpoint)."""
        raise NotImplementedError


class Chain(Protocol):
    """Stages run one after another in one run and one output file."""

    def __init__(self, stages: Sequence[Protocol]) -> None:
        if not stages:
            raise ValueError("a protocol chain needs at least one stage")
        self._stages = list(stages)
        self.duration = sum(s.duration for s in self._stages)

    def stages(self) -> list[Protocol]:
        return list(self._stages)

    def describe(self) -> dict[str, Any]:
        return {"kind": "chain", "stages": [s.describe() for s in self._stages]}

    def max_speed(self, sim: Simulation) -> float:
        return max(s.max_speed(sim) for s in self._stages)

    def stage_configs(self) -> list[dict[str, Any]]:
        return [c for s in self._stages for c in s.stage_configs()]


def _need_fluid(sim: Simulation, what: str) -> None:
    if sim.geometry is None:
        raise ValueError(
            f"{what} needs a geometry: build the Simulation with geometry=cd.geometry.…(...)"
        )
    if sim.fluid_cell is None:
        raise ValueError(f"{what} needs a fluid: give the Simulation fluid_cell= (m)")


def _attached_count(sim: Simulation) -> int:
    if len(sim) == 0:
        return 0
    return int(np.count_nonzero(sim.contacts().attached))


class _Window:
    """Means of the pressure drop and superficial velocity over the fluid steps between
    two records (SPEC §8: time-averaged windows), from the fluid's running sums."""

    def __init__(self) -> None:
        self.last: dict[str, float] | None = None

    def start(self, sim: Simulation) -> None:
        self.last = sim.fluid_observables()

    @classmethod
    def resumed(cls, start: dict[str, float] | None) -> _Window:
        """The window continued on a restored fluid (whose running sums are restored with
        it): ``start`` is the sums at the window's start, as :meth:`start` read them."""
        w = cls()
        w.last = None if start is None else {k: float(v) for k, v in start.items()}
        return w

    def row(self, sim: Simulation) -> dict[str, tuple[float, str]]:
        obs = sim.fluid_observables() or {}
        prev = self.last or {}
        n = obs.get("steps", 0) - prev.get("steps", 0)
        mean = {
            key: (obs[f"{key}_sum"] - prev.get(f"{key}_sum", 0.0)) / n if n > 0 else math.nan
            for key in ("pressure_drop", "superficial_velocity")
        }
        self.last = obs
        return {
            "pressure_drop": (mean["pressure_drop"], "Pa"),
            "superficial_velocity": (mean["superficial_velocity"], "m/s"),
            "pressure_drop_now": (obs.get("pressure_drop", math.nan), "Pa"),
            "mean_voidage": (obs.get("mean_voidage", math.nan), "1"),
        }


#: Thickness of the inlet slab the feed enters through, in particle diameters.
FEED_SLAB_DIAMETERS = 3.0


class Filtration(Protocol):
    """Filtration for ``duration`` (s) at a mean inlet ``velocity`` (m/s) or a
    transmembrane ``pressure`` (Pa), each a constant or a schedule, fed with a suspension
    of ``feed_fraction`` (volume fraction of ``species``), with particles deleted in the
    geometry's outlet region, every ``every`` s (default: the time the flow needs to cross
    half the feed region, at most :data:`RECORD_EVERY`). ``prefill=True`` starts with the
    geometry's prefill region (upstream of the pores, or above the membrane) full of feed
    at rest in the flow.

    The feed is a flux (SPEC §10): over each interval, φ Q dt of particle volume enters,
    Q = u A the flow rate through the inlet face (A its area; u the mean inlet velocity
    of the schedule, integrated exactly, or under a pressure the mean superficial
    velocity of the interval's fluid steps). The suspension moves at u (the coupled
    fluid conserves the volume of fluid and particles together), so downstream of the
    inlet it holds the feed fraction φ. The particles are placed in the inlet slab (the
    :data:`FEED_SLAB_DIAMETERS` diameters of the feed region next to the inlet face) at
    random non-overlapping positions weighted by the local flux u·n, moving with the
    fluid there, so that downstream of the slab the suspension has the feed fraction
    everywhere, also where no-slip walls slow the flow. The fractional particle owed is
    carried to the next interval. Nothing already in the channel is counted: a deposit
    does not change the feed. When the feed no longer fits into the slab (a deposit
    reaching the inlet), a :class:`RuntimeWarning` says so once and the records carry the
    particles that did not enter (``feed_shortfall``) and the attached particles in the
    slab (``deposit_at_inlet``)."""

    def __init__(
        self,
        *,
        duration: float,
        feed_fraction: float,
        velocity: float | Sequence[tuple[float, float]] | None = None,
        pressure: float | Sequence[tuple[float, float]] | None = None,
        species: str | None = None,
        every: float | None = None,
        prefill: bool = False,
    ) -> None:
        if (velocity is None) == (pressure is None):
            raise ValueError("give exactly one of velocity (m/s) or pressure (Pa)")
        self.duration = finite("duration", duration, "s")
        if self.duration <= 0:
            raise ValueError(f"duration = {duration} s is out of range: valid is > 0 s")
        phi = finite("feed_fraction", feed_fraction, "1")
        if not 0.0 <= phi <= 0.5:
            raise ValueError(
                f"feed_fraction = {feed_fraction} is out of range: valid is 0 to 0.5 "
                "(volume fraction of the feed)"
            )
        self.feed_fraction = phi
        self.velocity = None if velocity is None else schedule(velocity, "velocity", "m/s")
        self.pressure = None if pressure is None else schedule(pressure, "pressure", "Pa")
        self.species = species
        self.prefill = bool(prefill)
        self._every = None if every is None else finite("every", every, "s")
        # set when the feed first does not fit (the warning is given once)
        self._warned_full = False
        # particles owed to the feed (fraction carried over) and the stage time (s) the
        # feed has been delivered up to
        self._owed = 0.0
        self._fed_until = 0.0
        if self._every is not None and self._every <= 0:
            raise ValueError(f"every = {every} s is out of range: valid is > 0 s")
        self.t0 = 0.0

    def max_speed(self, sim: Simulation) -> float:
        if self.velocity is not None:
            return max(abs(v) for _, v in self.velocity)
        assert self.pressure is not None
        # clean-membrane Darcy flux Δp/(η R_M), or a 1 mm/s scale without a membrane
        geom = sim.geometry
        r_m = geom.membrane_resistance if geom is not None else 0.0
        dp = max(abs(p) for _, p in self.pressure)
        return dp / (sim.medium.viscosity * r_m) if r_m > 0 else 1e-3

    def _species_name(self, sim: Simulation) -> str:
        name = self.species or sim.config["species"][0]["name"]
        sim._species_index(name)
        return name

    def begin(self, sim: Simulation) -> None:
        _need_fluid(sim, "Filtration")
        geom = sim.geometry
        assert geom is not None and sim.fluid_cell is not None
        self.t0 = sim.time
        species = self._species_name(sim)
        fluid = geom.fluid(
            sim.medium,
            sim.fluid_cell,
            velocity=None if self.velocity is None else _shift(self.velocity, self.t0),
            pressure=None if self.pressure is None else _shift(self.pressure, self.t0),
        )
        # a stage after another on the same grid continues its flow (the cake keeps the
        # flow through it); a first stage starts from the clean geometry's steady flow
        if sim.continues_fluid(fluid):
            sim.attach_fluid(fluid, keep_state=True)
        else:
            fluid.solve_steady(tol=1e-6, max_iterations=2000)
            sim.attach_fluid(fluid)
        self._window = _Window()
        self._window.start(sim)
        if self._every is None:
            lo, hi = geom.feed_region
            length = hi[geom.flow_axis] - lo[geom.flow_axis]
            crossing = 0.5 * length / max(self.max_speed(sim), 1e-12)
            self.every = max(sim.coupling.every * sim.dt, min(crossing, RECORD_EVERY))
        else:
            self.every = self._every
        self._species = species
        self._owed, self._fed_until = 0.0, 0.0
        if self.prefill and geom.prefill_region is not None and self.feed_fraction > 0:
            lo, hi = geom.prefill_region
            sim.insert_random(
                species, lo, hi, volume_fraction=self.feed_fraction, max_attempts=10**7
            )

    def inlet_slab(self, sim: Simulation) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The box (lo, hi) m the feed enters through: the feed region's
        :data:`FEED_SLAB_DIAMETERS` particle diameters next to the inlet face (all of it
        when it is thinner)."""
        geom = sim.geometry
        assert geom is not None
        lo, hi = (np.array(c, dtype=float) for c in geom.feed_region)
        k = geom.flow_axis
        a = sim._sim.species_radii()[sim._species_index(self._species)]
        h = min(FEED_SLAB_DIAMETERS * 2.0 * a, hi[k] - lo[k])
        if geom.flow_sign > 0:
            hi[k] = lo[k] + h
        else:
            lo[k] = hi[k] - h
        return lo, hi

    def _feed(self, sim: Simulation, t: float, mean_u: float) -> tuple[int, int]:
        """Delivers the feed of the stage times (``_fed_until``, ``t``] s: φ Q dt of
        particle volume into the inlet slab (``mean_u`` m/s: the interval's mean
        superficial velocity under a pressure); returns how many particles entered, and
        how many did not fit."""
        geom = sim.geometry
        assert geom is not None
        t_a, self._fed_until = self._fed_until, t
        if self.feed_fraction <= 0 or t <= t_a:
            return 0, 0
        if self.velocity is not None:
            travel = integral(self.velocity, t_a, t)
        else:
            travel = (mean_u if math.isfinite(mean_u) else 0.0) * (t - t_a)
        a = sim._sim.species_radii()[sim._species_index(self._species)]
        volume = self.feed_fraction * max(travel, 0.0) * geom.inlet_area
        self._owed += volume / (4.0 / 3.0 * math.pi * a**3)
        count = int(self._owed)
        if count <= 0:
            return 0, 0
        self._owed -= count
        lo, hi = self.inlet_slab(sim)
        along = [0.0, 0.0, 0.0]
        along[geom.flow_axis] = float(geom.flow_sign)
        placed = 0
        try:
            placed = len(
                sim.insert_random(
                    self._species, lo, hi, count=count, max_attempts=200_000, along=along
                )
            )
        except ValueError as e:
            if "region too full" not in str(e):
                raise
            # all or nothing failed: place what fits, one at a time
            try:
                while placed < count:
                    sim.insert_random(
                        self._species, lo, hi, count=1, max_attempts=200_000, along=along
                    )
                    placed += 1
            except ValueError as e1:
                if "region too full" not in str(e1):
                    raise
            if not self._warned_full:
                self._warned_full = True
                warnings.warn(
                    f"Filtration: {count - placed} of {count} feed particles do not fit into "
                    f"the inlet slab {lo.tolist()}–{hi.tolist()} m at t = {sim.time:.6g} s: "
                    "the deposit has reached the inlet, or the feed is too dense for the "
                    "slab; the feed falls short while the slab is full (the records' "
                    "feed_shortfall and deposit_at_inlet; a longer feed channel avoids the "
                    "first)",
                    RuntimeWarning,
                    stacklevel=2,
                )
        return placed, count - placed

    def on_interval(self, sim: Simulation, session: _Session) -> None:
        geom = sim.geometry
        assert geom is not None
        removed = 0
        if geom.outlet_region is not None:
            removed = sim.delete_in(*geom.outlet_region)
        t = sim.time - self.t0
        window = self._window.row(sim)
        inserted, shortfall = self._feed(sim, t, window["superficial_velocity"][0])
        attached = (
            np.asarray(sim.contacts().attached, dtype=bool) if len(sim) else np.zeros(0, bool)
        )
        lo, hi = self.inlet_slab(sim)
        x = sim.positions
        in_slab = np.all((x >= lo) & (x <= hi), axis=1) if len(x) else np.zeros(0, bool)
        row: dict[str, tuple[float, str]] = {
            "time": (sim.time, "s"),
            "inserted": (inserted, "1"),
            "feed_shortfall": (shortfall, "1"),
            "deposit_at_inlet": (int(np.count_nonzero(attached & in_slab)), "1"),
            "removed": (removed, "1"),
            "escaped": (sum(sim.escaped.values()), "1"),
            "n_particles": (len(sim), "1"),
            "n_attached": (int(np.count_nonzero(attached)), "1"),
            **window,
        }
        if self.velocity is not None:
            row["velocity_setpoint"] = (value_at(self.velocity, t), "m/s")
        else:
            assert self.pressure is not None
            row["pressure_setpoint"] = (value_at(self.pressure, t), "Pa")
        session.record("protocol", row)

    def state(self, sim: Simulation | None) -> dict[str, Any]:
        return {
            "t0": self.t0,
            "every": self.every,
            "species": getattr(self, "_species", None),
            "window": None if sim is None else self._window.last,
            "feed_owed": self._owed,
            "fed_until": self._fed_until,
            "warned_full": self._warned_full,
        }

    def restore(self, state: dict[str, Any]) -> None:
        self.t0, self.every = float(state["t0"]), float(state["every"])
        self._species = state["species"]
        self._window = _Window.resumed(state["window"])
        self._owed = float(state.get("feed_owed", 0.0))
        self._fed_until = float(state.get("fed_until", 0.0))
        self._warned_full = bool(state.get("warned_full", False))

    def describe(self) -> dict[str, Any]:
        return {
            "kind": "filtration",
            "start": self.t0,
            "duration": self.duration,
            "feed_fraction": self.feed_fraction,
            "velocity": self.velocity,
            "pressure": self.pressure,
            "species": self.species,
            "every": self.every,
            "prefill": self.prefill,
        }

    def stage_configs(self) -> list[dict[str, Any]]:
        drive = (
            {"velocity": [list(p) for p in self.velocity]}
            if self.velocity is not None
            else {"pressure": [list(p) for p in self.pressure or []]}
        )
        return [
            {
                "kind": "filtration",
                "duration": self.duration,
                "feed_fraction": self.feed_fraction,
                **drive,
                "species": self.species,
                "every": self._every,
                "prefill": self.prefill,
            }
        ]


class PressureSteps(Filtration):
    """Constant-TMP filtration following a pressure schedule (SPEC §7, soft cakes):
    :attr:`DENSE` relaxes a dense cake (300 → 10 → 300 mbar), :attr:`LOOSE` peaks a loose
    one (10 → 300 → 10 mbar). Times in s (scaled by ``time_scale``), pressures in Pa; the
    stage lasts to the schedule's last time unless ``duration`` (s) is given;
    ``feed_fraction`` defaults to 0 (no new feed during the steps)."""

    DENSE: ClassVar[Schedule] = [
        (0.0, 300e2),
        (30e-3, 10e2),
        (50e-3, 10e2),
        (80e-3, 300e2),
        (100e-3, 300e2),
    ]
    LOOSE: ClassVar[Schedule] = [
        (0.0, 10e2),
        (30e-3, 300e2),
        (50e-3, 300e2),
        (80e-3, 10e2),
        (100e-3, 10e2),
    ]

    def __init__(
        self,
        steps: Sequence[tuple[float, float]] = DENSE,
        *,
        time_scale: float = 1.0,
        duration: float | None = None,
        feed_fraction: float = 0.0,
        species: str | None = None,
        every: float | None = None,
    ) -> None:
        ts = finite("time_scale", time_scale, "1")
        if ts <= 0:
            raise ValueError(f"time_scale = {time_scale} is out of range: valid is > 0")
        pts = schedule(steps, "pressure", "Pa")
        pts = [(ts * t, p) for t, p in pts]
        super().__init__(
            duration=pts[-1][0] if duration is None else duration,
            feed_fraction=feed_fraction,
            pressure=pts,
            species=species,
            every=every,
        )

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "kind": "pressure_steps"}


class Backwash(Protocol):
    """Backwash (SPEC §7): keeps only the attached particles of the current state (drops
    the rest), reverses the flow and drives it along ``schedule`` ([(t s, mean velocity
    m/s)], positive values = reversed flow; default the study's stepped ramp,
    :attr:`STUDY_STEPS`), deleting particles washed back into the feed region. Records
    the attached count and the backwash efficiency 1 − N_att(t)/N_att(0) against the
    current velocity every ``every`` s (default 0.1 ms × ``time_scale``)."""

    #: The study's schedule (time ms → mean velocity mm/s), SPEC §7, in SI.
    STUDY_STEPS: ClassVar[Schedule] = [
        (0.0, 0.0),
        (0.5e-3, 4.5e-3),
        (2.5e-3, 4.5e-3),
        (3.0e-3, 22.5e-3),
        (5.0e-3, 22.5e-3),
        (5.5e-3, 45e-3),
        (7.5e-3, 45e-3),
        (8.0e-3, 90e-3),
        (10.0e-3, 90e-3),
        (10.5e-3, 225e-3),
        (12.5e-3, 225e-3),
        (13.0e-3, 450e-3),
        (15.0e-3, 450e-3),
    ]

    def __init__(
        self,
        schedule_: Sequence[tuple[float, float]] = STUDY_STEPS,
        *,
        time_scale: float = 1.0,
        velocity_scale: float = 1.0,
        keep_attached: bool = True,
        every: float | None = None,
    ) -> None:
        ts = finite("time_scale", time_scale, "1")
        vs = finite("velocity_scale", velocity_scale, "1")
        if ts <= 0 or vs <= 0:
            raise ValueError("time_scale and velocity_scale must be > 0")
        pts = schedule(schedule_, "backwash velocity", "m/s")
        self.schedule = [(ts * t, vs * v) for t, v in pts]
        self.duration = self.schedule[-1][0]
        if self.duration <= 0:
            raise ValueError("a backwash schedule must last > 0 s (its last time)")
        self.keep_attached = bool(keep_attached)
        self._every = RECORD_EVERY * ts if every is None else finite("every", every, "s")
        if self._every <= 0:
            raise ValueError(f"every = {every} s is out of range: valid is > 0 s")
        self.every = self._every
        self.t0 = 0.0
        self.n0 = 0
        #: (time since start s, velocity m/s, attached, efficiency) per record.
        self.history: list[tuple[float, float, int, float]] = []

    @classmethod
    def stepped(cls, steps: Sequence[tuple[float, float]] = STUDY_STEPS, **kw: Any) -> Backwash:
        """A backwash along ``steps`` (the study's by default)."""
        return cls(steps, **kw)

    def max_speed(self, sim: Simulation) -> float:
        return max(abs(v) for _, v in self.schedule)

    def begin(self, sim: Simulation) -> None:
        _need_fluid(sim, "Backwash")
        geom = sim.geometry
        assert geom is not None and sim.fluid_cell is not None
        self.t0 = sim.time
        if self.keep_attached and len(sim):
            g = sim.contacts()
            loose = sim.ids[~np.asarray(g.attached, dtype=bool)]
            sim.delete_ids(loose)
        self.n0 = _attached_count(sim)
        fluid = geom.fluid(
            sim.medium, sim.fluid_cell, velocity=_shift(self.schedule, self.t0, scale=-1.0)
        )
        fluid.solve_steady(tol=1e-6, max_iterations=2000)
        sim.attach_fluid(fluid)
        self._window = _Window()
        self._window.start(sim)
        self.history = [(0.0, value_at(self.schedule, 0.0), self.n0, 0.0)]

    def on_interval(self, sim: Simulation, session: _Session) -> None:
        geom = sim.geometry
        assert geom is not None
        lo, hi = (list(c) for c in geom.feed_region)
        removed = sim.delete_in(lo, hi)
        t = sim.time - self.t0
        n = _attached_count(sim)
        eff = 1.0 - n / self.n0 if self.n0 > 0 else math.nan
        u = value_at(self.schedule, t)
        self.history.append((t, u, n, eff))
        session.record(
            "protocol",
            {
                "time": (sim.time, "s"),
                "velocity_setpoint": (u, "m/s"),
                "removed": (removed, "1"),
                "escaped": (sum(sim.escaped.values()), "1"),
                "n_particles": (len(sim), "1"),
                "n_attached": (n, "1"),
                "backwash_efficiency": (eff, "1"),
                **self._window.row(sim),
            },
        )

    def state(self, sim: Simulation | None) -> dict[str, Any]:
        return {
            "t0": self.t0,
            "every": self.every,
            "n0": self.n0,
            "history": self.history,
            "window": None if sim is None else self._window.last,
        }

    def restore(self, state: dict[str, Any]) -> None:
        self.t0, self.every, self.n0 = float(state["t0"]), float(state["every"]), int(state["n0"])
        self.history = [(float(t), float(u), int(n), float(e)) for t, u, n, e in state["history"]]
        self._window = _Window.resumed(state["window"])

    def describe(self) -> dict[str, Any]:
        return {
            "kind": "backwash",
            "start": self.t0,
            "duration": self.duration,
            "schedule": self.schedule,
            "keep_attached": self.keep_attached,
            "attached_initial": self.n0,
            "every": self.every,
        }

    def stage_configs(self) -> list[dict[str, Any]]:
        return [
            {
                "kind": "backwash",
                "schedule": [list(p) for p in self.schedule],
                "keep_attached": self.keep_attached,
                "every": self._every,
            }
        ]

    def efficiency_by_step(self) -> list[dict[str, float]]:
        """Backwash efficiency at the end of each constant-velocity hold of the schedule:
        ``[{"velocity": m/s, "efficiency": ..., "attached": ...}, ...]``."""
        out: list[dict[str, float]] = []
        for (_, v_a), (t_b, v_b) in zip(self.schedule, self.schedule[1:], strict=False):
            if v_a == v_b and v_a > 0:
                recs = [h for h in self.history if h[0] <= t_b + 1e-12]
                if recs:
                    _, _, n, eff = recs[-1]
                    out.append({"velocity": v_a, "efficiency": eff, "attached": n})
        return out
