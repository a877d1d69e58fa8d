"""Study 2 (SPEC §9.2): backwash of a clogged single pore. 4.2 µm polystyrene
(Y = 3.6e9 Pa) on PDMS in 100 mM, xDLVO (A_pp = 1.4e-20 J, A_pw = 0.6e-20 J, ζ = −37 /
−23 mV) and lubrication (minimum gap 1 nm), inputs from ``conditions.toml`` (Table 5.1);
filtration at 4.5 mm/s with a 5 vol % feed entering with the flow, the clog saved at 20,
25 and 30 ms (the three clog states); from each, a backwash keeping only the attached
particles along the study's stepped velocity schedule (SPEC §7), for the reference
interactions and with pp or pw scaled by 0.5 and 0.1.

Writes the filtration and backwash runs (HDF5), the backwash efficiency against velocity
for every variant (mean and spread over the clog states), snapshots of the clog during
the backwash, a video of the backwash with particle–wall adhesion scaled by 0.1
(``backwash_pw_x0.1_state1.gif``), and ``summary.json``: per variant and clog state
``velocity`` (m/s per step), ``efficiency``, ``attached_initial`` and ``attached_final``
(a backwash that blows up is recorded as ``{"failed": diagnostic}``, the means are over
the states that did not).
The backwashes scale the particles' inertia by ``inertia_scale`` (100: their weight,
drag, contacts and colloid forces unscaled, the step 6.4× longer; the relaxation time,
0.1 ms, stays far below the schedule's 2 ms holds).
``--quick``: a 60 µm pore, one clog state after 15 ms, the schedule compressed 20× (and
so at the particles' own inertia, whose relaxation the 0.1 ms holds would not resolve), on
the study's inputs (at the reduced modulus 3.6e6 Pa the xDLVO adhesion at D0 = 0.158 nm sinks
particles to half their radius into one another and the run stops).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import colloidem as cd
from colloidem.studies import (
    attempt,
    conditions,
    coupling,
    numerics,
    output,
    shortest_change,
    stable_dt,
    study_polystyrene,
    write_summary,
)
from colloidem.sweep import Parameter

#: The study's inputs (SPEC §10, Table 5.1) and this case's departures from them.
C = CONDITIONS = conditions(Path(__file__).with_name("conditions.toml"), "pore_backwash")

PARAMETERS = {
    "velocity": Parameter(C["velocity"], "m/s", doc="filtration mean inlet velocity"),
    "feed_fraction": Parameter(C["feed_fraction"], "1", doc="feed volume fraction"),
    "salt_mM": Parameter(C["salt_mM"], "mM", doc="salt concentration"),
    "filtration_time": Parameter(C["duration"], "s", doc="filtration time to the last clog state"),
    "inertia_scale": Parameter(
        0.0,
        "1",
        valid=(0.0, 1e4),
        doc="backwash: the particles' inertia scaled by this, their weight not (0: the "
        "size's own, 100 at full size, 1 at the quick size)",
    ),
    "follow_inlet": Parameter(
        C["backwash_follow_inlet"],
        "1",
        valid=(0.0, 1.0),
        doc="backwash: 1 = the fluid step follows the inlet's speed, 0 = fixed for its fastest",
    ),
} | numerics(seed=2)

DIAMETER = C["particle_diameter"]
#: The quick size's clog state, s: long enough that a dozen or more particles attach, so
#: that the variants' efficiencies differ.
QUICK_STATE = 15e-3
VARIANTS = {
    "reference": (1.0, 1.0),
    "pp_x0.5": (0.5, 1.0),
    "pp_x0.1": (0.1, 1.0),
    "pw_x0.5": (1.0, 0.5),
    "pw_x0.1": (1.0, 0.1),
}


def _interactions(scale_pp: float, scale_pw: float) -> cd.XDLVO:
    return cd.XDLVO(
        closest_approach=C["closest_approach"],
        hamaker_pp=C["hamaker_pp"],
        hamaker_pw=C["hamaker_pw"],
        scale_pp=scale_pp,
        scale_pw=scale_pw,
    )


def _geometry(quick: bool) -> cd.geometry.Geometry:
    pdms = cd.materials.get("pdms").with_(
        zeta=C["wall_zeta"], young=C["wall_young"], poisson=C["poisson"]
    )
    if quick:
        return cd.geometry.single_pore(
            20e-6, 60e-6, 20e-6, wall=pdms, pitch=40e-6, upstream=30e-6, downstream=15e-6
        )
    return cd.geometry.single_pore(20e-6, 200e-6, 50e-6, wall=pdms, pitch=70e-6, upstream=80e-6)


def filtration(out: Path, quick: bool, p: dict[str, float]) -> list[Path]:
    """Filters to a clog and saves the clog states; returns their files."""
    geom = _geometry(quick)
    water = cd.Water(celsius=20, millimolar=p["salt_mM"])
    ps = study_polystyrene(C, "aps", zeta=C["particle_zeta"])

    def build(dt: float) -> cd.Simulation:
        return cd.Simulation(
            geometry=geom,
            medium=water,
            species=[cd.Species("ps", diameter=DIAMETER, material=ps)],
            interactions=_interactions(1.0, 1.0),
            lubrication=cd.Lubrication(min_gap=C["lubrication_min_gap"]),
            dt=dt,
            seed=int(p["seed"]),
            fluid_cell=5e-6,
            coupling=coupling(dt, 5e-6, speed=p["velocity"], cfl=p["coupling_cfl"]),
            events=cd.Events(every=200),
        )

    # the step must also hold for the backwash's fastest flow through the pore
    pore_speed = (
        max(b for _, b in cd.Backwash.STUDY_STEPS)
        * geom.inlet_area
        / (geom.open_area or geom.inlet_area)
    )
    sim = build(stable_dt(build, speed=pore_speed, fraction=p["dt_fraction"]))
    scale = p["filtration_time"] / C["duration"]
    states = [QUICK_STATE] if quick else [scale * t for t in C["clog_states"]]
    files, t_prev = [], 0.0
    for k, t in enumerate(states):
        f = out / f"clog_state{k + 1}.h5"
        duration = t - t_prev
        sim.run(
            cd.Filtration(
                velocity=p["velocity"],
                feed_fraction=p["feed_fraction"],
                duration=duration,
                prefill=k == 0,
            ),
            output=output(f, every=duration / 8),
        )
        files.append(f)
        t_prev = t
    return files


def backwash_dt(state: Path, dt: float, inertia_scale: float, quick: bool) -> float:
    """The filtration's step ``dt`` (s) kept as the same fraction of the stable bound
    when the inertia is scaled by ``inertia_scale``, for the backwash's fastest pore flow."""
    if inertia_scale == 1.0:
        return dt
    geom = _geometry(quick)
    speed = (
        max(b for _, b in cd.Backwash.STUDY_STEPS)
        * geom.inlet_area
        / (geom.open_area or geom.inlet_area)
    )

    def stable(s: float) -> float:
        probe = cd.Simulation.from_checkpoint(state, dt=1e-12, inertia_scale=s)
        return float(probe.suggest_timestep(speed=speed)["stable"])

    return dt * stable(inertia_scale) / stable(1.0)


def backwash(
    state: Path,
    out: Path,
    scales: tuple[float, float],
    quick: bool,
    cfl: float | None = None,
    inertia_scale: float = 1.0,
    follow_inlet: bool = False,
) -> dict[str, Any]:
    """Backwashes one clog state with the given (pp, pw) scales (``cfl``: the fluid step,
    :func:`colloidem.studies.coupling_every`; ``inertia_scale``: the particles' inertia
    scaled by it, the step by :func:`backwash_dt`; ``follow_inlet``: the fluid step follows
    the schedule's speed, :func:`colloidem.studies.coupling`)."""
    stored = cd.open(state).config
    dt = backwash_dt(state, stored["dt"], inertia_scale, quick)
    time_scale = 0.05 if quick else 1.0
    schedule = cd.Backwash.STUDY_STEPS
    sim = cd.Simulation.from_checkpoint(
        state,
        dt=dt,
        inertia_scale=inertia_scale,
        fluid_cell=5e-6,
        coupling=coupling(
            dt,
            5e-6,
            speed=max(u for _, u in schedule),
            changes=shortest_change(schedule, time_scale),
            cfl=cfl,
            follow_inlet=follow_inlet,
        ),
        interactions=_interactions(*scales),
    )
    bw = cd.Backwash(schedule, time_scale=time_scale)
    sim.run(bw, output=output(out, every=bw.duration / 30))
    steps = bw.efficiency_by_step()
    return {
        "velocity": [s["velocity"] for s in steps],
        "efficiency": [s["efficiency"] for s in steps],
        "attached_initial": bw.n0,
        "attached_final": int(bw.history[-1][2]),
        "file": str(out),
    }


def summary_table(summary: dict[str, Any], parameters: dict[str, float]) -> str:
    """Per variant and clog state: attached particles before and after the backwash and
    the backwash efficiency (fraction of them removed) at the end of each velocity step."""
    velocities = [v for _, v in cd.Backwash.STUDY_STEPS if v > 0]
    steps = sorted(set(velocities), key=velocities.index)
    rows = []
    for name, per in summary["variants"].items():
        for state, r in per.items():
            if state == "mean":
                continue
            if "failed" in r:
                rows.append([name, state, "failed"])
                continue
            rows.append([name, state, r["attached_initial"], r["attached_final"], *r["efficiency"]])
    header = ["variant", "clog", "attached", "after", *(f"{v * 1e3:g} mm/s" for v in steps)]
    return cd.sweep.format_table(
        "Backwash efficiency at the end of each velocity step", header, rows
    )


def run(out: Path, quick: bool = False, **params: float) -> dict[str, Any]:
    p = {k: float(v.default) for k, v in PARAMETERS.items()} | params
    if p["inertia_scale"] == 0.0:
        # the quick schedule, 20× compressed, holds 0.1 ms: the scaled relaxation time
        p["inertia_scale"] = 1.0 if quick else C["backwash_inertia_scale"]
    out.mkdir(parents=True, exist_ok=True)
    states = filtration(out, quick, p)
    result: dict[str, Any] = {"parameters": p, "quick": quick, "variants": {}}
    curves: dict[str, list[dict[str, float]]] = {}
    for name, scales in VARIANTS.items():
        per = {
            f"state{k + 1}": attempt(
                backwash,
                s,
                out / f"backwash_{name}_state{k + 1}.h5",
                scales,
                quick,
                p["coupling_cfl"],
                p["inertia_scale"],
                p["follow_inlet"] > 0.5,
            )
            for k, s in enumerate(states)
        }
        result["variants"][name] = per
        done = [r for r in per.values() if "failed" not in r]
        if not done:  # every backwash of this variant blew up: no curve
            continue
        eff = np.array([r["efficiency"] for r in done], dtype=float)
        vel = done[0]["velocity"]
        result["variants"][name]["mean"] = {
            "velocity": vel,
            "efficiency": list(np.nanmean(eff, axis=0)),
            "spread": list(np.nanstd(eff, axis=0)) if len(eff) > 1 else [0.0] * len(vel),
        }
        curves[name] = [
            {"velocity": v, "efficiency": e}
            for v, e in zip(vel, result["variants"][name]["mean"]["efficiency"], strict=True)
        ]
    cd.plots.backwash_efficiency(curves, path=str(out / "backwash_efficiency.png"))
    # the clog breaking up: snapshots of the reference backwash of the first state
    run1 = cd.open(out / "backwash_reference_state1.h5")
    geom = cd.geometry.geometry_from_config(run1.run, run1.config["walls"])
    for k in np.linspace(0, len(run1.frame_names) - 1, 4).astype(int):
        fr = run1.frame(int(k))
        cd.plots.snapshot(
            geom,
            fr["position"],
            fr["radius"],
            color_by="cluster",
            path=str(out / f"backwash_snapshot_{k:02d}.png"),
            title=f"backwash, t = {fr['time'] * 1e3:.3g} ms (colour: cluster)",
        )
    # the clog leaving when the particle–wall adhesion is weak: the whole backwash
    weak = out / "backwash_pw_x0.1_state1.h5"
    if weak.exists():
        cd.plots.animate(cd.open(weak), geom, str(out / "backwash_pw_x0.1_state1.gif"))
    return write_summary(out, result)


if __name__ == "__main__":
    cd.cli.case_main(__file__)
