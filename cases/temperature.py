"""Study 3 (SPEC §9.3): temperature. Anionic PS on PDMS at 50 mM and cationic PS on
polyamide at 10 mM, at 20 and 80 °C, every property from the temperature models (water
viscosity, permittivity, density and surface tensions, Lifshitz Hamaker constants, ζ(c,
T)); 4.2 µm particles (Y = 3.6e9 Pa), feed entering with the flow at 5 mm/s through the
single pore at 5 vol % (Table 6.1) and, at full size, also at 1 vol % (the text), xDLVO
and lubrication (minimum gap 1 nm, as in study 2); inputs from ``conditions.toml``.

Writes the force profiles per family (pp and pw), the deposition over time, a deposit
picture per run, and ``summary.json``: per system and temperature ``barrier_kT_pp``,
``barrier_kT_pw``, ``deposited`` (attached particles at the end) and ``clogged`` at the
5 % feed, and the same under ``feed 0.01`` for the 1 % feed.
``--quick``: a 60 µm pore for 12 ms at the 5 % feed, on the study's inputs (at the
reduced modulus 3.6e6 Pa the xDLVO adhesion at D0 = 0.158 nm sinks particles to half
their radius into the wall and the run stops).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import colloidem as cd
from colloidem.studies import (
    blocked_throats,
    conditions,
    coupling,
    numerics,
    output,
    stable_dt,
    study_polystyrene,
    write_summary,
)
from colloidem.sweep import Parameter

#: The study's inputs (SPEC §10, Table 6.1) and this case's departures from them.
C = CONDITIONS = conditions(Path(__file__).with_name("conditions.toml"), "temperature")

#: Production fluid step: the flow crosses this fraction of a cell per fluid step. The
#: convergence table (docs/validation.md) has the deposit counts at 0.05 and 0.025 of a
#: cell within 3 particles of each other (seed 3: 63/60, 36/37, 40/39, 115/114), and at
#: 0.1 APS–PDMS at 20 °C 28 particles above, outside the seeds' spread of 20, so this
#: case runs at 0.05.
COUPLING_CFL = 0.05

PARAMETERS = {
    "velocity": Parameter(C["velocity"], "m/s", doc="mean inlet velocity"),
    "feed_fraction": Parameter(C["feed_fraction"], "1", doc="feed volume fraction"),
    "duration": Parameter(C["duration"], "s", doc="filtration time (quick: at most 12 ms)"),
    "other_feeds": Parameter(
        1.0, "1", valid=(0, 1), doc="1: also run the other feed fractions at full size, 0: not"
    ),
} | numerics(seed=3, coupling_cfl=COUPLING_CFL)

DIAMETER = C["particle_diameter"]
SYSTEMS = {"APS-PDMS 50 mM": ("aps", "pdms", 50.0), "CPS-PA 10 mM": ("cps", "pa", 10.0)}
TEMPERATURES = (20.0, 80.0)
QUICK_DURATION = 12e-3


def _barrier(p: cd.Profile) -> float:
    return 0.0 if p.barrier_kT is None else float(p.barrier_kT)


def run_one(
    out: Path, particle: str, wall: str, mm: float, celsius: float, quick: bool, p: dict[str, float]
) -> dict[str, Any]:
    water = cd.Water(celsius=celsius, millimolar=mm)
    ps = study_polystyrene(C, particle)
    wall_m = cd.materials.get(wall).with_(young=C["wall_young"], poisson=C["poisson"])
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
            interactions=cd.XDLVO(closest_approach=C["closest_approach"]),
            lubrication=cd.Lubrication(min_gap=C["lubrication_min_gap"]),
            dt=dt,
            seed=int(p["seed"]),
            fluid_cell=5e-6,
            coupling=coupling(dt, 5e-6, speed=p["velocity"], cfl=p["coupling_cfl"]),
            events=cd.Events(every=200),
        )

    sim = build(stable_dt(build, speed=10 * p["velocity"], fraction=p["dt_fraction"]))
    duration = min(p["duration"], QUICK_DURATION) if quick else p["duration"]
    tag = f"{particle}_{wall}_{celsius:g}C_feed{p['feed_fraction']:g}"
    h5 = out / f"{tag}.h5"
    sim.run(
        cd.Filtration(
            velocity=p["velocity"],
            feed_fraction=p["feed_fraction"],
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
            if not quick and p["other_feeds"]:  # the text's 1 % feed beside the table's 5 %
                for phi in C["feed_fractions"]:
                    if phi != p["feed_fraction"]:
                        other = run_one(
                            out, particle, wall, mm, celsius, quick, p | {"feed_fraction": phi}
                        )
                        other.pop("profiles")
                        result.setdefault(f"feed {phi:g}", {}).setdefault(name, {})[
                            f"{celsius:g}"
                        ] = other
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


def summary_table(summary: dict[str, Any], parameters: dict[str, float]) -> str:
    """Per system, temperature and feed fraction: the pp and pw barriers (kT, 0 without
    one), the attached particles at the end and whether a throat clogged."""
    feeds = {f"{parameters['feed_fraction']:g}": summary}
    feeds |= {k.split(" ", 1)[1]: v for k, v in summary.items() if k.startswith("feed ")}
    rows = [
        [name, celsius, feed, r["barrier_kT_pp"], r["barrier_kT_pw"], r["deposited"], r["clogged"]]
        for feed, systems in feeds.items()
        for name in SYSTEMS
        if name in systems
        for celsius, r in systems[name].items()
    ]
    header = ["system", "T °C", "feed", "barrier pp kT", "barrier pw kT", "attached", "clogged"]
    return cd.sweep.format_table("Deposition at the end of each filtration", header, rows)


if __name__ == "__main__":
    cd.cli.case_main(__file__)
