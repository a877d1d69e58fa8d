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

#: Longest default interval between a protocol's records and feed deliveries, s.
RECORD_EVERY: float = _core.RECORD_EVERY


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


def flow_path(sim: Simulation) -> dict[str, Any]:
    """The geometry's flow path as the Rust stages take it (``colloidem_run::FlowPath``)."""
    geom = sim.geometry
    assert geom is not None

    def region(r: Any) -> list[list[float]] | None:
        return None if r is None else [[float(x) for x in c] for c in r]

    return {
        "flow_axis": geom.flow_axis,
        "flow_sign": geom.flow_sign,
        "feed_region": region(geom.feed_region),
        "outlet_region": region(geom.outlet_region),
        "prefill_region": region(geom.prefill_region),
        "membrane_resistance": geom.membrane_resistance,
    }


def stage_fluid(sim: Simulation) -> dict[str, Any]:
    """The fluid every stage couples (``colloidem_run::FluidSetup``): the geometry's on
    the simulation's fluid cell with its coupling; each stage replaces the inlet."""
    geom = sim.geometry
    assert geom is not None and sim.fluid_cell is not None
    base = geom.fluid(sim.medium, sim.fluid_cell, velocity=0.0)
    return {"fluid": base.config, "walls": base.walls_config, "coupling": sim.coupling.to_config()}


class _RustStage(Protocol):
    """A stage run by the Rust run (``colloidem_run::Stage``): its begin and interval
    bookkeeping (feed, deletions, fluid, records) are Rust's; Python keeps its state
    between calls and in the checkpoint."""

    _state: dict[str, Any]

    def _config(self) -> str:
        return json.dumps(self.stage_configs()[0])

    def _begin(self, sim: Simulation) -> None:
        text = sim._sim.stage_begin(
            self._config(), json.dumps(flow_path(sim)), json.dumps(stage_fluid(sim))
        )
        self._state = json.loads(text)
        self.t0, self.every = float(self._state["t0"]), float(self._state["every"])
        # the stage coupled its fluid: the simulation's configuration says so
        stored = json.loads(sim._sim.config_json())["fluid"]
        sim.config["fluid"] = stored
        sim.run_info["fluid"], sim.run_info["coupling"] = stored["fluid"], stored["coupling"]

    def _interval(self, sim: Simulation) -> dict[str, float]:
        if self._state.get("species") is None:
            self._state["species"] = sim._species_index(getattr(self, "_species", None) or 0)
        text, record = sim._sim.stage_interval(
            self._config(), json.dumps(flow_path(sim)), json.dumps(self._state)
        )
        self._state = json.loads(text)
        return {name: value for name, _, value in record}

    @staticmethod
    def _window(old: Any) -> dict[str, Any] | None:
        """A window's start as an earlier version stored it (a dict of the fluid's
        observables, or empty / None without a fluid)."""
        return dict(old) if old else None


#: Thickness of the inlet slab the feed enters through, in particle diameters.
FEED_SLAB_DIAMETERS: float = _core.FEED_SLAB_DIAMETERS


class Filtration(_RustStage):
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
        self._species = self._species_name(sim)
        self._begin(sim)

    def inlet_slab(self, sim: Simulation) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The box (lo, hi) m the feed enters through: the feed region's
        :data:`FEED_SLAB_DIAMETERS` particle diameters next to the inlet face (all of it
        when it is thinner)."""
        species = sim._species_index(self._species_name(sim))
        lo, hi = sim._sim.inlet_slab(self._config(), json.dumps(flow_path(sim)), species)
        return np.array(lo), np.array(hi)

    def on_interval(self, sim: Simulation, session: _Session) -> None:
        was_full = bool(self._state["warned_full"])
        record = self._interval(sim)
        if self._state["warned_full"] and not was_full:
            warnings.warn(
                f"Filtration: {int(record['feed_shortfall'])} feed particles do not fit into "
                f"the inlet slab at t = {sim.time:.6g} s: the deposit has reached the inlet, "
                "or the feed is too dense for the slab; the feed falls short while the slab "
                "is full (the records' feed_shortfall and deposit_at_inlet; a longer feed "
                "channel avoids the first)",
                RuntimeWarning,
                stacklevel=2,
            )

    def state(self, sim: Simulation | None) -> dict[str, Any]:
        return {"stage": self._state, "t0": self.t0, "every": self.every}

    def restore(self, state: dict[str, Any]) -> None:
        if "stage" in state:
            self._state = dict(state["stage"])
        else:  # as an earlier version stored it
            self._state = {
                "t0": float(state["t0"]),
                "every": float(state["every"]),
                "species": None,  # the index of the stored name, at the next interval
                "window": self._window(state["window"]),
                "owed": float(state.get("feed_owed", 0.0)),
                "fed_until": float(state.get("fed_until", 0.0)),
                "warned_full": bool(state.get("warned_full", False)),
                "n0": 0,
            }
            self._species = state["species"]
        self.t0, self.every = float(self._state["t0"]), float(self._state["every"])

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


class Backwash(_RustStage):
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
        self._begin(sim)
        self.n0 = int(self._state["n0"])
        self.history = [(0.0, value_at(self.schedule, 0.0), self.n0, 0.0)]

    def on_interval(self, sim: Simulation, session: _Session) -> None:
        r = self._interval(sim)
        self.history.append(
            (
                r["time"] - self.t0,
                r["velocity_setpoint"],
                int(r["n_attached"]),
                r["backwash_efficiency"],
            )
        )

    def state(self, sim: Simulation | None) -> dict[str, Any]:
        return {
            "stage": self._state,
            "t0": self.t0,
            "every": self.every,
            "n0": self.n0,
            "history": self.history,
        }

    def restore(self, state: dict[str, Any]) -> None:
        if "stage" in state:
            self._state = dict(state["stage"])
        else:  # as an earlier version stored it
            self._state = {
                "t0": float(state["t0"]),
                "every": float(state["every"]),
                "species": 0,
                "window": self._window(state["window"]),
                "owed": 0.0,
                "fed_until": 0.0,
                "warned_full": False,
                "n0": int(state["n0"]),
            }
        self.t0, self.every = float(self._state["t0"]), float(self._state["every"])
        self.n0 = int(self._state["n0"])
        self.history = [(float(t), float(u), int(n), float(e)) for t, u, n, e in state["history"]]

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
