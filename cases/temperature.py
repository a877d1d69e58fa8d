"""Study 3 (SPEC §9.3): temperature. Anionic PS on PDMS at 50 mM and cationic PS on
polyamide at 10 mM, at 20 and 80 °C, every property from the temperature models (water
viscosity, permittivity, density and surface tensions, Lifshitz Hamaker constants, ζ(c,
T)); 4.2 µm particles, 1 vol % feed at 5 mm/s through the single pore, xDLVO and
lubrication (minimum gap 10 nm, as in study 2).

Writes the force profiles per family (pp and pw), the deposition over time, a deposit
picture per run, and ``summary.json``: per system and temperature ``barrier_kT_pp``,
``barrier_kT_pw``, ``deposited`` (attached particles at the end) and ``clogged``.
``--quick``: a 60 µm pore for 12 ms at a feed of at least 5 vol % (5× the study's, so that
about 100 particles pass the pore in a minute).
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
    write_summary,
)
from colloidem.sweep import Parameter

PARAMETERS = {
    "velocity": Parameter(5e-3, "m/s", doc="mean inlet velocity"),
    "feed_fraction": Parameter(0.01, "1", doc="feed volume fraction"),
    "duration": Parameter(30e-3, "s", doc="filtration time (quick: at most 12 ms)"),
}

DIAMETER = 4.2e-6
SYSTEMS = {"APS-PDMS 50 mM": ("aps", "pdms", 50.0), "CPS-PA 10 mM": ("cps", "pa", 10.0)}
TEMPERATURES = (20.0, 80.0)
QUICK_DURATION = 12e-3
#: Feed of the quick size (the study's 1 % brings about 10 particles to the quick pore).
QUICK_FEED_FRACTION = 0.05


def _barrier(p: cd.Profile) -> float:
    return 0.0 if p.barrier_kT is None else float(p.barrier_kT)


def run_one(
    out: Path, particle: str, wall: str, mm: float, celsius: float, quick: bool, p: dict[str, float]
) -> dict[str, Any]:
    water = cd.Water(celsius=celsius, millimolar=mm)
    ps = polystyrene(particle)
    wall_m = cd.materials.get(wall).with_(young=8.7e6, poisson=0.45)
    a = DIAMETER / 2
    pp = cd.profile(ps, ps, water, radius=a, geometry="sphere-sphere")
    pw = cd.profile(ps, wall_m, water, radius=a)
    if quick:
        geom = cd.geometry.single_pore(
            20e-6, 60e-6, 20e-6, wall=wall_m, pitch=40e-6, upstream=30e-6, downstream=15e-6
        )
    else:
        geom = cd.geometry.single_pore(20e-6, 200e-6, 50e-6, wall=wall_m, upstream=80e-6)

    def build(dt: float) -> cd.Simulation:
        return cd.Simulation(
            geometry=geom,
            medium=water,
            species=[cd.Species("ps", diameter=DIAMETER, material=ps)],
            interactions=cd.XDLVO(closest_approach=0.158e-9),
            lubrication=cd.Lubrication(min_gap=10e-9),
            dt=dt,
            seed=3,
            fluid_cell=5e-6,
            coupling=coupling(dt, 5e-6, speed=p["velocity"]),
            events=cd.Events(every=200),
        )

    sim = build(stable_dt(build, speed=10 * p["velocity"]))
    duration = min(p["duration"], QUICK_DURATION) if quick else p["duration"]
    tag = f"{particle}_{wall}_{celsius:g}C"
    h5 = out / f"{tag}.h5"
    sim.run(
        cd.Filtration(
            velocity=p["velocity"],
            feed_fraction=max(p["feed_fraction"], QUICK_FEED_FRACTION)
            if quick
            else p["feed_fraction"],
            duration=duration,
            prefill=True,
        ),
        output=output(h5, every=duration / 10),
    )
    g = sim.contacts()
    cd.plots.snapshot(
        geom,
        sim.positions,
        sim.radii,
        graph=g,
        path=str(out / f"{tag}.png"),
        title=f"{particle}–{wall} {mm:g} mM {celsius:g} °C (red: attached)",
    )
    table = cd.open(h5).protocol
    return {
        "barrier_kT_pp": _barrier(pp),
        "barrier_kT_pw": _barrier(pw),
        "deposited": int(np.count_nonzero(g.attached)),
        "clogged": bool(blocked_throats(geom, sim.positions, sim.radii).any()),
        "deposition": {
            "time": list(table.get("time", [])),
            "attached": list(table.get("n_attached", [])),
        },
        "profiles": {"pp": pp, "pw": pw},
        "file": str(h5),
    }


def run(out: Path, quick: bool = False, **params: float) -> dict[str, Any]:
    p = {k: float(v.default) for k, v in PARAMETERS.items()} | params
    out.mkdir(parents=True, exist_ok=True)
    result: dict[str, Any] = {"parameters": p, "quick": quick}
    plt = cd.plots._plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    fig_dep, ax_dep = plt.subplots(figsize=(6, 4))
    for row, (name, (particle, wall, mm)) in enumerate(SYSTEMS.items()):
        result[name] = {}
        for celsius in TEMPERATURES:
            r = run_one(out, particle, wall, mm, celsius, quick, p)
            profiles = r.pop("profiles")
            for col, kind in enumerate(("pp", "pw")):
                profiles[kind].plot(axes[row, col], what="force", label=f"{celsius:g} °C")
                axes[row, col].set_title(f"{name}, {kind}")
            dep = r["deposition"]
            ax_dep.plot(
                np.asarray(dep["time"]) * 1e3, dep["attached"], label=f"{name}, {celsius:g} °C"
            )
            result[name][f"{celsius:g}"] = r
    for ax in axes.flat:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "profiles.png", dpi=120)
    ax_dep.set_xlabel("time (ms)")
    ax_dep.set_ylabel("attached particles")
    ax_dep.legend(fontsize=8)
    fig_dep.tight_layout()
    fig_dep.savefig(out / "deposition.png", dpi=120)
    plt.close(fig)
    plt.close(fig_dep)
    return write_summary(out, result)


if __name__ == "__main__":
    cd.cli.case_main(__file__)
