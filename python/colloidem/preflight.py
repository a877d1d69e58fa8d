"""Pre-flight validation of a run before it starts (issue: toolkit, item 3):

- the DEM step against the contact (Rayleigh, Hertz collision), colloid-stiffness and, when
  lubrication is integrated explicitly, lubrication bounds (SPEC §1.5);
- the coupling interval (fluid step Δt_f = ``every`` × Δt) through the fluid CFL number
  u Δt_f / Δx ≤ 1 with u the mean speed in the narrowest opening: the fluid must see the
  particles before they cross a cell. (The particle relaxation time is no bound: the
  held drag is linear in the particle's velocity and integrated exactly, see
  :func:`colloidem.studies.coupling_every`);
- the fluid cell to particle volume ratio for the voidage method: "divided" needs cells of
  at least one diameter (V_cell/V_p ≥ 6/π) unless the voidage is smoothed over ≥ d;
  "centre" needs V_cell/V_p ≥ 10 (a particle moving one cell changes ε by ≤ 0.1).

The report is a table of rows (check, value, limit, unit, ok); unsafe settings raise a
``ValueError`` naming each failed check and its bound unless ``force=True``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .protocols import Protocol
    from .simulation import Simulation

#: Largest fluid CFL number of the coupling interval.
MAX_CFL = 1.0
#: Smallest cell/particle volume ratio of the centre method.
MIN_RATIO_CENTRE = 10.0
#: Smallest cell/particle volume ratio of the divided method without smoothing (cell ≥ d).
MIN_RATIO_DIVIDED = 6.0 / math.pi


@dataclass(frozen=True)
class Check:
    """One row of the report: ``value`` against ``limit`` (both in ``unit``)."""

    name: str
    value: float
    limit: float
    unit: str
    ok: bool
    note: str = ""


@dataclass(frozen=True)
class Report:
    """The pre-flight table."""

    checks: list[Check]

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    def failed(self) -> list[Check]:
        return [c for c in self.checks if not c.ok]

    def table(self) -> str:
        """A plain-text table."""
        rows = [f"{'check':<34} {'value':>11} {'limit':>11} {'unit':<6} ok  note"]
        for c in self.checks:
            rows.append(
                f"{c.name:<34} {c.value:>11.4g} {c.limit:>11.4g} {c.unit:<6} "
                f"{'yes' if c.ok else 'NO ':<3} {c.note}"
            )
        return "\n".join(rows)

    def __str__(self) -> str:
        return self.table()


def check(sim: Simulation, protocol: Protocol | None = None) -> Report:
    """The pre-flight report of ``sim`` for running ``protocol``."""
    checks: list[Check] = []
    dt = sim.dt
    speed = protocol.max_speed(sim) if protocol is not None else 0.01
    geom = sim.geometry
    if geom is not None and geom.open_area:
        speed *= geom.inlet_area / geom.open_area
    ts = sim.suggest_timestep(speed=max(speed, 1e-6))
    checks.append(
        Check("dt vs Rayleigh time", dt, ts["rayleigh"], "s", dt <= ts["rayleigh"], "SPEC §1.5")
    )
    checks.append(
        Check(
            "dt vs Hertz collision time / 10",
            dt,
            ts["hertz_collision"] / 10,
            "s",
            dt <= ts["hertz_collision"] / 10,
            f"impact at {speed:.3g} m/s",
        )
    )
    if ts.get("colloid_stiffness") is not None:
        c = ts["colloid_stiffness"]
        checks.append(Check("dt vs colloid stiffness", dt, c, "s", dt <= c, "2 sqrt(m*/k)"))
    if ts.get("explicit_lubrication") is not None:
        lub = ts["explicit_lubrication"]
        implicit = bool(ts.get("lubrication_implicit", True))
        checks.append(
            Check(
                "dt vs explicit lubrication m*/c",
                dt,
                lub,
                "s",
                implicit or dt <= lub,
                "implicit: not binding" if implicit else "explicit damper",
            )
        )
    checks.append(
        Check("dt vs stable bound", dt, ts["stable"], "s", dt <= ts["stable"], ts["limited_by"])
    )
    if sim.fluid_cell is not None or "fluid" in sim.config:
        coupling = sim.coupling
        every = (
            coupling.interval(sim.config["fluid"]["fluid"], dt)
            if "fluid" in sim.config
            else int(coupling.every or 1)
        )
        t_fluid = every * dt
        cell = sim.fluid_cell
        if cell is None:
            grid = sim.config["fluid"]["fluid"]["grid"]
            cell = min((grid["hi"][k] - grid["lo"][k]) / grid["cells"][k] for k in range(3))
        cfl = speed * t_fluid / cell
        checks.append(
            Check(
                "coupling interval: fluid CFL",
                cfl,
                MAX_CFL,
                "1",
                cfl <= MAX_CFL,
                f"every = {every} steps, fluid step {t_fluid:.3g} s at {speed:.3g} m/s",
            )
        )
        v_cell = cell**3
        v_p = max(4 / 3 * math.pi * a**3 for a in sim._sim.species_radii())
        ratio = v_cell / v_p
        d = 2 * max(sim._sim.species_radii())
        if coupling.voidage == "centre":
            limit, ok, note = MIN_RATIO_CENTRE, ratio >= MIN_RATIO_CENTRE, "centre method"
        else:
            smoothed = (coupling.smoothing_length or 0.0) >= d
            limit = 0.0 if smoothed else MIN_RATIO_DIVIDED
            ok = ratio >= limit
            note = "divided, smoothed >= d" if smoothed else "divided (cell >= d)"
        checks.append(Check("cell / particle volume", ratio, limit, "1", ok, note))
    return Report(checks)


def preflight(sim: Simulation, protocol: Protocol | None = None, *, force: bool = False) -> Report:
    """Checks ``sim`` before running ``protocol``; raises ``ValueError`` listing the failed
    checks with their bounds unless ``force`` (then the report still says which failed)."""
    report = check(sim, protocol)
    if not report.ok and not force:
        lines = [
            f"{c.name}: {c.value:.4g} {c.unit} exceeds the bound {c.limit:.4g} {c.unit}"
            if c.name != "cell / particle volume"
            else f"{c.name}: {c.value:.4g} is below the bound {c.limit:.4g} ({c.note})"
            for c in report.failed()
        ]
        raise ValueError(
            "pre-flight refused the run (pass force=True to run anyway):\n  "
            + "\n  ".join(lines)
            + "\n"
            + report.table()
        )
    return report
