"""Study 4 (SPEC §9.4): soft cakes. Microgels (multi-Hertz core–shell contact, SPEC §1.4;
5 µm shell, 4.15 µm core, shell modulus 50 / 100 / 200 kPa, core 1000 kPa, hydrodynamic
radius 0.975 a, minimum cell voidage 0.1) against 5 µm hard spheres (Y = 1e9 Pa), filtered
at constant TMP 10 / 100 / 300 mbar onto the porous membrane (R_M = 2.4e9 1/m over 15 µm)
from a 30 vol % feed entering with the flow until the cake is 40 µm high, then the two
pressure-step protocols (dense cake 300 → 10 → 300 mbar, loose cake 10 → 300 → 10 mbar,
SPEC §7) with insertion off, on the 100 kPa gel cake (the study's) and on the hard cake.
Contact forces and lubrication (minimum gap 10 nm); inputs from ``conditions.toml``
(Table 8.1).

Writes every run (HDF5), contact-distance and coordination profiles against the distance
to the membrane, flux and cake resistance over time, the TMP–flux curve, and
``summary.json``: per particle kind and TMP ``solid_fraction``, ``flux`` (m/s),
``cake_resistance`` and ``membrane_resistance`` (1/m), ``cake_height`` (m),
``coordination_mean``, ``coordination_profile`` and ``contact_distance_profile`` ([[z,
value], ...]); for the pressure-step runs the same ``before`` and ``after``. A run that
blows up is recorded as ``{"failed": diagnostic}`` and the others go on.
``--quick``: a 20 µm cell, 100 kPa gels and hard spheres at 10, 100 and 300 mbar, 3 ms
filtrations, steps (100 kPa gel and hard cakes) compressed 50× in time and to a third in
pressure.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import colloidem as cd
from colloidem.studies import (
    attempt,
    cake_resistance,
    conditions,
    coupling,
    numerics,
    output,
    polystyrene,
    shortest_change,
    stable_dt,
    write_summary,
)
from colloidem.sweep import Parameter

#: The study's inputs (SPEC §10, Table 8.1) and this case's departures from them.
C = CONDITIONS = conditions(Path(__file__).with_name("conditions.toml"), "soft_cake")

PARAMETERS = {
    "feed_fraction": Parameter(C["feed_fraction"], "1", doc="feed volume fraction"),
    "duration": Parameter(
        C["duration"], "s", doc="longest filtration per TMP (quick: at most 3 ms)"
    ),
    "cake_height": Parameter(C["cake_height"], "m", doc="the filtration stops at this cake height"),
} | numerics(seed=4)

DIAMETER = C["particle_diameter"]
#: Simulated time between the cake-height checks of a full-size filtration, s.
HEIGHT_CHECK_EVERY = 2e-3
R_M = 2.4e9
MBAR = 100.0  # Pa
QUICK_DURATION = 3e-3


def _species(kind: str, shell_young: float) -> cd.Species:
    mech = {
        "poisson": C["poisson"],
        "restitution": C["restitution"],
        "friction": C["friction"],
        "rolling_friction": C["rolling_friction"],
    }
    if kind == "hard":
        hard = polystyrene("aps", young=C["particle_young"], **mech)
        return cd.Species("hard", diameter=DIAMETER, material=hard)
    gel = cd.Microgel(
        shell_diameter=C["shell_diameter"],
        core_diameter=C["core_diameter"],
        shell_young=shell_young,
        core_young=C["core_young"],
    )
    return cd.Species(
        "gel", material=polystyrene("aps", young=C["core_young"], **mech), microgel=gel
    )


def _cake_height(sim: cd.Simulation, geom: cd.geometry.Geometry) -> float:
    """Height (m) of the attached particles' top above the membrane."""
    z_m = geom.parameters["membrane_surface"]
    if len(sim) == 0:
        return 0.0
    g = sim.contacts()
    if not np.any(g.attached):
        return 0.0
    return float(np.max(sim.positions[g.attached, 2] + sim.radii[g.attached])) - z_m


def _cake_state(sim: cd.Simulation, geom: cd.geometry.Geometry, h5: Path) -> dict[str, Any]:
    """Cake structure of the current state and its hydraulics over the run's last
    protocol window (SPEC §8: time-averaged pressure drop and flux; an instantaneous
    reading carries the projection's transients)."""
    table = cd.open(h5).protocol
    obs = {k: float(table[k][-1]) for k in ("pressure_drop", "superficial_velocity")}
    eta = sim.medium.viscosity
    z_m = geom.parameters["membrane_surface"]
    x, a = sim.positions, sim.radii
    g = sim.contacts()
    top = float(np.max(x[g.attached, 2] + a[g.attached])) if np.any(g.attached) else z_m
    lo, hi = geom.domain.lo, geom.domain.hi
    profiles = cd.analysis.slab_profiles(
        x, a, g, axis=2, lo=z_m, hi=max(top, z_m + 5e-6), width=5e-6
    )
    z = np.asarray(profiles["centre"]) - z_m
    u = float(obs.get("superficial_velocity", np.nan))
    dp = float(obs.get("pressure_drop", np.nan))
    coordination = np.asarray(g.coordination)[g.attached]
    return {
        "solid_fraction": float(
            cd.analysis.solid_fraction(x, a, (lo[0], lo[1], z_m), (hi[0], hi[1], top))
        )
        if top > z_m
        else 0.0,
        "cake_height": top - z_m,
        "flux": abs(u),
        "pressure_drop": dp,
        "cake_resistance": cake_resistance(dp, u, eta, R_M) if abs(u) > 0 else None,
        "membrane_resistance": R_M,
        "coordination_mean": float(coordination.mean()) if len(coordination) else 0.0,
        "coordination_profile": [
            [float(zz), float(v)] for zz, v in zip(z, profiles["coordination"], strict=True)
        ],
        "contact_distance_profile": [
            [float(zz), float(v)] for zz, v in zip(z, profiles["contact_distance"], strict=True)
        ],
    }


def run_one(
    out: Path,
    kind: str,
    shell_young: float,
    tmp: float,
    quick: bool,
    p: dict[str, float],
    steps: str | None = None,
) -> dict[str, Any]:
    water = cd.Water(celsius=20, millimolar=100)
    wall = cd.materials.get("pa").with_(young=1e9, poisson=C["poisson"])
    w = 20e-6 if quick else 40e-6
    geom = cd.geometry.cake_cell(
        width=w,
        height=60e-6 if quick else 120e-6,
        wall=wall,
        particle_radius=DIAMETER / 2,
        membrane_thickness=15e-6,
        membrane_resistance=R_M,
        feed_height=20e-6 if quick else 40e-6,
    )

    def build(dt: float) -> cd.Simulation:
        return cd.Simulation(
            geometry=geom,
            medium=water,
            species=[_species(kind, shell_young)],
            dt=dt,
            seed=int(p["seed"]),
            lubrication=cd.Lubrication(min_gap=C["lubrication_min_gap"]),
            fluid_cell=DIAMETER,
            # gels: SPEC §5's 0.1 (permeable); hard spheres: 0.2, below the voidage of any
            # sphere packing (FCC 0.26) averaged over a cell (with cells of one diameter
            # lower values are resolution artefacts)
            coupling=coupling(
                dt,
                DIAMETER,
                speed=speed,
                changes=changes,
                min_voidage=0.1 if kind == "gel" else 0.2,
                cfl=p["coupling_cfl"],
                # over one diameter (SPEC §5: λ ≈ d); the 300 mbar gel cake needed two
                # before the held fields followed the particles with continuity and the
                # drag was integrated exactly (tests/test_studies.py)
            ),
        )

    schedule = cd.PressureSteps.DENSE if steps == "dense" else cd.PressureSteps.LOOSE
    # quick: the steps at a third of the study's pressures (300 → 100 mbar), see above
    scale = 1 / 3 if quick else 1.0
    time_scale = 0.02 if quick else 1.0
    highest = max([tmp] + ([scale * p for _, p in schedule] if steps is not None else []))
    # the clean membrane's flux at the run's highest pressure: the fastest mean flow
    speed = highest / (water.viscosity * R_M)
    # the shortest ramp or hold of the pressure steps
    changes = shortest_change(schedule, time_scale) if steps is not None else None
    sim = build(stable_dt(build, speed=max(10 * speed, 0.05), fraction=p["dt_fraction"]))
    duration = min(p["duration"], QUICK_DURATION) if quick else p["duration"]
    name = f"{kind}{'' if kind == 'hard' else f'_{shell_young / 1e3:g}kPa'}_{tmp / MBAR:g}mbar"
    # the 30 vol % suspension fills the cell above the membrane at the start
    filt = cd.Filtration(
        pressure=tmp, feed_fraction=p["feed_fraction"], duration=duration, prefill=True
    )
    # a steps run's filtration has its own file: its step follows the schedule's highest
    # pressure, so it is not the plain filtration at its starting pressure
    first = out / (f"{name}.h5" if steps is None else f"{name}_{steps}_filtration.h5")
    if quick:
        sim.run(filt, output=output(first, every=duration / 10))
    else:
        # in stretches, until the cake reaches its height (or the filtration its end)
        t_stop = HEIGHT_CHECK_EVERY
        sim.run(filt, output=output(first, every=duration / 30), stop_at=t_stop)
        while _cake_height(sim, geom) < p["cake_height"] and sim.time < duration - 0.5 * sim.dt:
            t_stop += HEIGHT_CHECK_EVERY
            sim = cd.Simulation.resume(first, filt, stop_at=t_stop)
    result = _cake_state(sim, geom, first)
    result["file"] = str(first)
    if steps is not None:
        ps = cd.PressureSteps(
            [(t, scale * p) for t, p in schedule],
            time_scale=time_scale,
            feed_fraction=C["steps_feed_fraction"],
        )
        h5 = out / f"{name}_{steps}_steps.h5"
        sim.run(ps, output=output(h5, every=ps.duration / 20))
        result = {"before": result, "after": _cake_state(sim, geom, h5), "file": str(h5)}
    return result


def summary_table(summary: dict[str, Any], parameters: dict[str, float]) -> str:
    """Per cake and TMP (and before and after the pressure steps): flux (mm/s), cake
    height (µm), solid fraction, cake resistance (1/m) and mean coordination."""

    def row(label: str, r: dict[str, Any]) -> list[Any]:
        if "failed" in r:
            return [label, "failed"]
        return [
            label,
            r["flux"] * 1e3,
            r["cake_height"] * 1e6,
            r["solid_fraction"],
            r["cake_resistance"],
            r["coordination_mean"],
        ]

    rows = []
    for label, entry in summary.items():
        if label in ("parameters", "quick") or not isinstance(entry, dict):
            continue
        if "before" in entry or ("failed" in entry and "steps" in label):
            if "failed" in entry:
                rows.append(row(label, entry))
            else:
                rows += [row(f"{label}: before", entry["before"]), row("  after", entry["after"])]
        else:
            rows += [row(f"{label}, {tmp}", r) for tmp, r in entry.items()]
    header = ["cake", "flux mm/s", "height µm", "solid fraction", "R_cake 1/m", "coordination"]
    return cd.sweep.format_table("Cakes at the end of each filtration", header, rows)


def run(out: Path, quick: bool = False, **params: float) -> dict[str, Any]:
    p = {k: float(v.default) for k, v in PARAMETERS.items()} | params
    out.mkdir(parents=True, exist_ok=True)
    tmps = [10 * MBAR, 100 * MBAR, 300 * MBAR]
    moduli = [100e3] if quick else [50e3, 100e3, 200e3]
    kinds = [("hard", 0.0)] + [("gel", e) for e in moduli]
    result: dict[str, Any] = {"parameters": p, "quick": quick}
    fig, (ax_flux, ax_prof) = cd.plots.figure(1, 2, figsize=(11, 4))
    for kind, e in kinds:
        label = "hard" if kind == "hard" else f"gel {e / 1e3:g} kPa"
        result[label] = {}
        for tmp in tmps:
            result[label][f"{tmp / MBAR:g} mbar"] = attempt(run_one, out, kind, e, tmp, quick, p)
        runs = [result[label][f"{t / MBAR:g} mbar"] for t in tmps]
        flux = [r.get("flux", np.nan) for r in runs]  # a run that blew up has no flux
        ax_flux.plot(np.asarray(tmps) / MBAR, np.asarray(flux) * 1e3, "o-", label=label)
        prof = np.asarray(runs[-1].get("coordination_profile", []))
        if len(prof):
            ax_prof.plot(
                prof[:, 0] * 1e6, prof[:, 1], "o-", label=f"{label}, {tmps[-1] / MBAR:g} mbar"
            )
    # the study's steps are on gel cakes (conditions: steps_kind); the hard cake's beside them
    assert C["steps_kind"] == "gel"
    steps_kinds = [("hard", 0.0), ("gel", moduli[len(moduli) // 2])]
    top = 100 * MBAR if quick else 300 * MBAR
    for steps, tmp0 in (("dense", top), ("loose", 10 * MBAR)):
        for kind, e in steps_kinds:
            label = "hard" if kind == "hard" else f"gel {e / 1e3:g} kPa"
            result[f"{label} {steps} steps"] = attempt(
                run_one, out, kind, e, tmp0, quick, p, steps=steps
            )
    ax_flux.set_xlabel("TMP (mbar)")
    ax_flux.set_ylabel("flux (mm/s)")
    ax_flux.legend()
    ax_prof.set_xlabel("distance to the membrane (µm)")
    ax_prof.set_ylabel("mean coordination (–)")
    ax_prof.legend()
    cd.plots.save(fig, str(out / "tmp_flux_and_profiles.png"))
    return write_summary(out, result)


if __name__ == "__main__":
    cd.cli.case_main(__file__)
