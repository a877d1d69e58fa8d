"""Study 1 (SPEC §9.1): clogging of microchannel membrane mimics by 5 µm polystyrene in
100 mM KCl at 4.5 mm/s and 5 vol % feed — straight, connected and staggered pillars.

The chip starts with its feed channel full of the 5 vol % suspension. Variants (full
size; ``--quick`` runs the base variant on a small chip for 5 ms):
``base`` DLVO with a 0.4 nm closest approach; ``dmin_0.16nm``; ``lubrication`` (minimum
gap 10 nm); ``lubrication_x0.1`` (interactions scaled by 0.1); ``xdlvo_lubrication``
(xDLVO with PS γ⁻ = 25 mJ/m², the value that removes the pp barrier at the 200 mM
critical coagulation concentration, and lubrication).

Writes per variant and topology an HDF5 run, a deposit picture over time, pressure drop
against time, the coordination distribution and the event counts, and ``summary.json``
with, per topology (base variant at the top level, every variant under ``variants``):
``blocked_passages``, ``open_passages``, ``pressure_drop_final`` (Pa),
``clog_solid_fraction``, ``coordination_histogram`` and ``events``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import colloidem as cd
from colloidem.studies import (
    blocked_throats,
    coupling,
    output,
    polystyrene,
    stable_dt,
    throats,
    write_summary,
)
from colloidem.sweep import Parameter

PARAMETERS = {
    "velocity": Parameter(4.5e-3, "m/s", doc="mean inlet velocity"),
    "feed_fraction": Parameter(0.05, "1", doc="feed volume fraction"),
    "salt_mM": Parameter(100.0, "mM", doc="KCl concentration"),
    "celsius": Parameter(20.0, "degC", doc="temperature"),
    "duration": Parameter(30e-3, "s", doc="filtration time (quick: at most 5 ms)"),
}

DIAMETER = 5e-6
QUICK_DURATION = 5e-3
VARIANTS: dict[str, dict[str, Any]] = {
    "base": {"closest_approach": 0.4e-9},
    "dmin_0.16nm": {"closest_approach": 0.16e-9},
    "lubrication": {"closest_approach": 0.4e-9, "lubrication": 10e-9},
    "lubrication_x0.1": {"closest_approach": 0.4e-9, "lubrication": 10e-9, "scale": 0.1},
    "xdlvo_lubrication": {"closest_approach": 0.4e-9, "lubrication": 10e-9, "xdlvo": True},
}


def _interactions(v: dict[str, Any]) -> cd.DLVO | cd.XDLVO:
    scale = v.get("scale", 1.0)
    common = {
        "closest_approach": v["closest_approach"],
        "hamaker_pp": 1.4e-20,
        "hamaker_pw": 1.4e-20,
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
    ps = polystyrene("aps", zeta=-37e-3, **surface)
    pdms = cd.materials.get("pdms").with_(zeta=-23e-3, young=8.7e6)
    size = (
        {"rows": 2, "passages": 2, "depth": 20e-6, "feed_length": 25e-6, "outlet_length": 20e-6}
        if quick
        else {"rows": 6, "passages": 4, "depth": 50e-6, "feed_length": 80e-6}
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
            seed=1,
            fluid_cell=DIAMETER,
            coupling=coupling(dt, DIAMETER, speed=p["velocity"]),
            events=cd.Events(every=200),
        )

    sim = build(stable_dt(build, speed=10 * p["velocity"]))
    duration = min(p["duration"], QUICK_DURATION) if quick else p["duration"]
    h5 = out / f"{topology}.h5"
    frames = 6 if quick else 30
    sim.run(
        cd.Filtration(
            velocity=p["velocity"],
            feed_fraction=p["feed_fraction"],
            duration=duration,
            prefill=True,
        ),
        output=output(h5, every=duration / frames),
    )
    g = sim.contacts()
    x, a = sim.positions, sim.radii
    blocked = blocked_throats(geom, x, a)
    inside = [(lo, hi) for (lo, hi), b in zip(throats(geom), blocked, strict=True) if b]
    solid = sum(
        cd.analysis.solid_fraction(x, a, lo, hi) * np.prod(np.subtract(hi, lo)) for lo, hi in inside
    )
    volume = sum(float(np.prod(np.subtract(hi, lo))) for lo, hi in inside)
    run = cd.open(h5)
    dp = run.protocol.get("pressure_drop", np.array([np.nan]))
    cd.plots.snapshot(
        geom,
        x,
        a,
        graph=g,
        path=str(out / f"{topology}_deposit.png"),
        title=f"{topology}, t = {sim.time * 1e3:.3g} ms (red: attached)",
    )
    return {
        "blocked_passages": int(blocked.sum()),
        "open_passages": int((~blocked).sum()),
        "pressure_drop_final": float(dp[-1]),
        "pressure_drop_initial": float(dp[0]),
        "clog_solid_fraction": float(solid / volume) if volume > 0 else 0.0,
        "coordination_histogram": [float(v) for v in g.coordination_histogram()],
        "n_particles": len(sim),
        "n_attached": int(np.count_nonzero(g.attached)),
        "events": cd.analysis.event_counts(sim.events()),
        # where this process's steps went (from the start, or from the resumed checkpoint)
        "timings": sim.timings,
        "file": str(h5),
    }


def run(out: Path, quick: bool = False, **params: float) -> dict[str, Any]:
    p = {k: float(v.default) for k, v in PARAMETERS.items()} | params
    variants = ["base"] if quick else list(VARIANTS)
    result: dict[str, Any] = {"parameters": p, "quick": quick, "variants": {}}
    for name in variants:
        folder = out / name
        folder.mkdir(parents=True, exist_ok=True)
        per = {t: run_one(folder, t, VARIANTS[name], quick, p) for t in cd.geometry.TOPOLOGIES}
        result["variants"][name] = per
        cd.plots.coordination(
            {t: r["coordination_histogram"] for t, r in per.items()},
            path=str(folder / "coordination.png"),
        )
    result.update(result["variants"]["base"])
    return write_summary(out, result)


if __name__ == "__main__":
    cd.cli.case_main(__file__)
