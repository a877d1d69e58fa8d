"""Study 1 (SPEC §9.1): clogging of microchannel membrane mimics by 5 µm polystyrene in
100 mM KCl at 4.5 mm/s and a 5 vol % feed entering with the flow — straight, connected
and staggered pillars. Inputs from ``conditions.toml`` (Table 4.1: e = 0.95, μ = μ_r = 0.5,
the study's reduced 3.6e6 Pa).

The chip starts with its feed channel full of the 5 vol % suspension. Full size: the
base variant on the three chips to 0.9 s (about 30,000 particles entering each; the
statistics also at 0.6 s), the other variants on the staggered chip to 0.2 s;
``--quick`` runs the base variant on small chips for 60 ms. Variants: ``base`` DLVO with a
0.4 nm closest approach; ``dmin_0.16nm``; ``lubrication`` (minimum gap 10 nm);
``lubrication_x0.1`` (interactions scaled by 0.1); ``xdlvo_lubrication`` (xDLVO with PS
γ⁻ = 25 mJ/m², the value that removes the pp barrier at the 200 mM critical coagulation
concentration, and lubrication).

Writes per variant and topology an HDF5 run, a deposit picture, the coordination
distribution and the event counts, and ``summary.json`` with, per topology (base variant
at the top level, every variant under ``variants``): ``blocked_passages``,
``open_passages``, ``pressure_drop_final`` (Pa), ``clog_solid_fraction``,
``coordination_histogram``, ``events``, and ``at`` (the same at each statistics time).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import colloidem as cd
from colloidem.studies import (
    BLOCKED_FLOW_FRACTION,
    blocked_throats,
    conditions,
    coupling,
    numerics,
    output,
    stable_dt,
    study_polystyrene,
    throat_coverage,
    throat_flow,
    throat_rows,
    throats,
    write_summary,
)
from colloidem.sweep import Parameter

#: The study's inputs (SPEC §10, Table 4.1) and this case's departures from them.
CONDITIONS = conditions(Path(__file__).with_name("conditions.toml"), "clogging_topologies")
C = CONDITIONS

PARAMETERS = {
    "velocity": Parameter(C["velocity"], "m/s", doc="mean inlet velocity"),
    "feed_fraction": Parameter(C["feed_fraction"], "1", doc="feed volume fraction"),
    "salt_mM": Parameter(C["salt_mM"], "mM", doc="KCl concentration"),
    "celsius": Parameter(20.0, "degC", doc="temperature"),
    "duration": Parameter(C["duration"], "s", doc="base filtration time (quick: at most 60 ms)"),
    "variant_duration": Parameter(
        C["variant_duration"], "s", doc="the variants' filtration time (staggered chip)"
    ),
} | numerics(seed=1)

DIAMETER = C["particle_diameter"]
FEED_LENGTH = next(d["value"] for d in C["departures"] if d["input"] == "feed_length")
QUICK_DURATION = 60e-3
VARIANTS: dict[str, dict[str, Any]] = {
    "base": {"closest_approach": C["closest_approach"]},
    "dmin_0.16nm": {"closest_approach": 0.16e-9},
    "lubrication": {
        "closest_approach": C["closest_approach"],
        "lubrication": C["variant_lubrication_min_gap"],
    },
    "lubrication_x0.1": {
        "closest_approach": C["closest_approach"],
        "lubrication": C["variant_lubrication_min_gap"],
        "scale": 0.1,
    },
    "xdlvo_lubrication": {
        "closest_approach": C["closest_approach"],
        "lubrication": C["variant_lubrication_min_gap"],
        "xdlvo": True,
    },
}


def _interactions(v: dict[str, Any]) -> cd.DLVO | cd.XDLVO:
    scale = v.get("scale", 1.0)
    common = {
        "closest_approach": v["closest_approach"],
        "hamaker_pp": C["hamaker_pp"],
        "hamaker_pw": C["hamaker_pw"],
        "scale_pp": scale,
        "scale_pw": scale,
    }
    return cd.XDLVO(**common) if v.get("xdlvo") else cd.DLVO(**common)


def run_one(
    out: Path, topology: str, variant: dict[str, Any], quick: bool, p: dict[str, float]
) -> dict[str, Any]:
    water = cd.Water(celsius=p["celsius"], millimolar=p["salt_mM"])
    # xDLVO variant: PS γ⁻ = 25 mJ/m², γ^LW and γ⁺ as in study 2 (the APS values, SPEC §4)
    surface = {"gamma_minus": 25e-3} if variant.get("xdlvo") else {}
    ps = study_polystyrene(C, "aps", zeta=C["particle_zeta"], **surface)
    pdms = cd.materials.get("pdms").with_(
        zeta=C["wall_zeta"], young=C["wall_young"], poisson=C["poisson"]
    )
    size = (
        {"rows": 2, "passages": 2, "depth": 20e-6, "feed_length": 25e-6, "outlet_length": 20e-6}
        if quick
        else {"rows": 6, "passages": 4, "depth": 50e-6, "feed_length": FEED_LENGTH}
    )
    geom = cd.geometry.microchannel_array(topology, wall=pdms, **size)
    lub = variant.get("lubrication")

    def build(dt: float) -> cd.Simulation:
        return cd.Simulation(
            geometry=geom,
            medium=water,
            species=[cd.Species("ps", diameter=DIAMETER, material=ps)],
            interactions=_interactions(variant),
            lubrication=None if lub is None else cd.Lubrication(min_gap=lub),
            dt=dt,
            seed=int(p["seed"]),
            fluid_cell=DIAMETER,
            coupling=coupling(dt, DIAMETER, speed=p["velocity"], cfl=p["coupling_cfl"]),
            events=cd.Events(every=200),
        )

    sim = build(stable_dt(build, speed=10 * p["velocity"], fraction=p["dt_fraction"]))
    length = p["duration"] if variant is VARIANTS["base"] else p["variant_duration"]
    duration = min(length, QUICK_DURATION) if quick else length
    h5 = out / f"{topology}.h5"
    # a frame every 30 ms at full size (the statistics times are frames), 6 quick
    frames = 6 if quick else max(1, round(duration / 30e-3))
    sim.run(
        cd.Filtration(
            velocity=p["velocity"],
            feed_fraction=p["feed_fraction"],
            duration=duration,
            prefill=True,
        ),
        output=output(h5, every=duration / frames, fluid_every=duration / frames),
    )
    run = cd.open(h5)
    fluid_frames = [k for k in range(len(run.frame_names)) if "fluid" in run.frame(k)]
    clean = clean_flow(geom, run.frame(fluid_frames[0])) if fluid_frames else None
    last = run.frame(-1)
    result = _statistics(geom, sim.positions, sim.radii, sim.contacts(), last.get("fluid"), clean)
    result["at"] = {}
    for t in C["statistics_at"]:
        k = int(np.argmin(np.abs(run.frame_times - t)))
        if abs(run.frame_times[k] - t) < 0.5 * duration / frames and t < duration:
            fr = run.frame(k)
            g = cd.analysis.contacts(
                fr["position"], fr["radius"], domain=geom.domain, walls=geom.walls
            )
            result["at"][f"{t:g}"] = _statistics(
                geom, fr["position"], fr["radius"], g, fr.get("fluid"), clean
            )
    # blocking from the flow, per pillar row, at every frame with the fluid
    rows = throat_rows(geom)
    over_time: dict[str, list[Any]] = {"time": [], "blocked_by_flow_per_row": []}
    if clean is not None:
        for k in fluid_frames:
            fr = run.frame(k)
            blocked = throat_flow(geom, fr["fluid"]) < BLOCKED_FLOW_FRACTION * clean
            over_time["time"].append(fr["time"])
            over_time["blocked_by_flow_per_row"].append(
                [int(blocked[rows == r].sum()) for r in range(int(rows.max()) + 1)]
            )
    result["flow_blocking_over_time"] = over_time
    dp = run.protocol.get("pressure_drop", np.array([np.nan]))
    cd.plots.snapshot(
        geom,
        sim.positions,
        sim.radii,
        graph=sim.contacts(),
        path=str(out / f"{topology}_deposit.png"),
        title=f"{topology}, t = {sim.time * 1e3:.3g} ms (red: attached)",
    )
    return result | {
        "pressure_drop_final": float(dp[-1]),
        "pressure_drop_initial": float(dp[0]),
        "n_particles": len(sim),
        "events": cd.analysis.event_counts(sim.events()),
        # wall attachments into the primary minimum that followed a particle contact
        "attributed": cd.analysis.attributed(sim.events()),
        # where this process's steps went (from the start, or from the resumed checkpoint)
        "timings": sim.timings,
        "duration": duration,
        "file": str(h5),
    }


def clean_flow(geom: cd.geometry.Geometry, frame: dict[str, Any]) -> Any:
    """Per throat, its flow in the clean chip: that of the first fluid frame, written when
    the filtration begins (the feed then fills the feed channel only)."""
    return throat_flow(geom, frame["fluid"])


def _statistics(
    geom: cd.geometry.Geometry,
    x: Any,
    a: Any,
    g: Any,
    fluid: dict[str, Any] | None = None,
    clean: Any = None,
) -> dict[str, Any]:
    """Blocked and open throats (by coverage, and by flow when the fluid is given: below
    5 % of the clean chip's flow through the throat), the flow fractions per throat and
    row, the clog's solid fraction in the blocked ones, the coordination histogram and the
    attached count of one state."""
    flow: dict[str, Any] = {}
    if fluid is not None and clean is not None:
        fraction = throat_flow(geom, fluid) / clean
        rows = throat_rows(geom)
        flow = {
            "throat_flow_fraction": fraction.tolist(),
            "blocked_by_flow": int((fraction < BLOCKED_FLOW_FRACTION).sum()),
            "row_flow_fraction": [
                float(fraction[rows == r].mean()) for r in range(int(rows.max()) + 1)
            ],
        }
    blocked = blocked_throats(geom, x, a)
    inside = [(lo, hi) for (lo, hi), b in zip(throats(geom), blocked, strict=True) if b]
    solid = sum(
        cd.analysis.solid_fraction(x, a, lo, hi) * np.prod(np.subtract(hi, lo)) for lo, hi in inside
    )
    volume = sum(float(np.prod(np.subtract(hi, lo))) for lo, hi in inside)
    return {
        "blocked_passages": int(blocked.sum()),
        "open_passages": int((~blocked).sum()),
        "clog_solid_fraction": float(solid / volume) if volume > 0 else 0.0,
        "coordination_histogram": [float(v) for v in g.coordination_histogram()],
        "n_attached": int(np.count_nonzero(g.attached)),
        "coverage": throat_coverage(geom, x, a).tolist(),
    } | flow


def summary_table(summary: dict[str, Any], parameters: dict[str, float]) -> str:
    """Per variant and chip at the end of its filtration: particles in the chip, attached
    ones, throats blocked (by coverage, and by flow where the fluid was written), open
    throats, the clog's solid fraction and the final pressure drop (Pa)."""
    rows = [
        [
            variant,
            chip,
            r["duration"] * 1e3,
            r["n_particles"],
            r["n_attached"],
            r["blocked_passages"],
            r.get("blocked_by_flow"),
            r["open_passages"],
            r["clog_solid_fraction"],
            r["pressure_drop_final"],
        ]
        for variant, per in summary["variants"].items()
        for chip, r in per.items()
    ]
    header = ["variant", "chip", "t ms", "particles", "attached", "blocked", "by flow"]
    header += ["open", "clog solid fraction", "Δp Pa"]
    return cd.sweep.format_table("Clogging at the end of each filtration", header, rows)


def run(out: Path, quick: bool = False, **params: float) -> dict[str, Any]:
    p = {k: float(v.default) for k, v in PARAMETERS.items()} | params
    variants = ["base"] if quick else list(VARIANTS)
    result: dict[str, Any] = {"parameters": p, "quick": quick, "variants": {}}
    for name in variants:
        folder = out / name
        folder.mkdir(parents=True, exist_ok=True)
        chips = cd.geometry.TOPOLOGIES if name == "base" else ("staggered",)
        per = {t: run_one(folder, t, VARIANTS[name], quick, p) for t in chips}
        result["variants"][name] = per
        cd.plots.coordination(
            {t: r["coordination_histogram"] for t, r in per.items()},
            path=str(folder / "coordination.png"),
        )
    result.update(result["variants"]["base"])
    return write_summary(out, result)


if __name__ == "__main__":
    cd.cli.case_main(__file__)
