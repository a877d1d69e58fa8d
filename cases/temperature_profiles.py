"""Temperature study, potentials only (SPEC §9.3): xDLVO profiles of anionic PS on PDMS
and cationic PS on polyamide at one temperature, particle–particle and particle–wall,
every property from the temperature models of the material library.

One run is one temperature; the study's comparison is the sweep
``colloidem sweep cases/temperature_profiles.py --grid celsius=20,80``. Prints a table of
the energy barriers and minima at the end, and writes ``profiles.h5`` (``/config``: the
parameters; ``/<system>/<pair>/``: distance m, energy J, force N, each with its ``unit``
attribute), ``profiles.png`` (the barriers and minima marked) and ``summary.json`` (per
system ``APS-PDMS``/``CPS-PA`` and pair ``pp``/``pw``: barrier, minima, bond strength,
Hamaker constant, surface potentials, Debye length; SI units, energies also in kT; None
where a profile has no such extremum).
Usage: ``python cases/temperature_profiles.py [--quick] [--out DIR] [--set celsius=80]``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import h5py
import matplotlib

matplotlib.use("Agg")

import colloidem as cd  # noqa: E402

RADIUS = 2.1e-6  # m: the study's "4.2 µm" particles are diameters (SPEC conventions)

PARAMETERS = {
    "celsius": cd.sweep.Parameter(
        20.0, "degC", "water temperature (range of the water correlations)", valid=(0.0, 100.0)
    ),
    "salt_aps_pdms": cd.sweep.Parameter(
        50.0, "mM", "1:1 salt of the APS–PDMS system (study: 50 mM)", valid=(0.01, 1000.0)
    ),
    "salt_cps_pa": cd.sweep.Parameter(
        10.0, "mM", "1:1 salt of the CPS–polyamide system (study: 10 mM)", valid=(0.01, 1000.0)
    ),
    "closest_approach": cd.sweep.Parameter(
        0.158, "nm", "closest approach D_min of every family", valid=(0.05, 2.0)
    ),
}
# The standard sweep plots: barrier and secondary minimum of each system and pair.
METRICS = [
    f"{system}.{pair}.{metric}"
    for system in ("APS-PDMS", "CPS-PA")
    for pair in ("pp", "pw")
    for metric in ("barrier_kT", "secondary_minimum_kT")
]


def compute(
    celsius: float, salts: dict[str, float], closest_approach: float, points: int
) -> dict[str, dict[str, cd.Profile]]:
    """Profiles per system (``APS-PDMS``, ``CPS-PA``) and pair (``pp``, ``pw``)."""
    systems = {"APS-PDMS": ("aps", "pdms"), "CPS-PA": ("cps", "pa")}
    spec = cd.XDLVO(closest_approach=closest_approach)
    out: dict[str, dict[str, cd.Profile]] = {}
    for name, (particle, wall) in systems.items():
        water = cd.Water(celsius=celsius, millimolar=salts[name])
        out[name] = {
            "pp": cd.profile(
                particle,
                particle,
                water,
                radius=RADIUS,
                geometry="sphere-sphere",
                interactions=spec,
                points=points,
            ),
            "pw": cd.profile(
                particle, wall, water, radius=RADIUS, interactions=spec, points=points
            ),
        }
    return out


def run(
    out: Path,
    quick: bool = False,
    *,
    celsius: float,
    salt_aps_pdms: float,
    salt_cps_pa: float,
    closest_approach: float,
) -> dict[str, Any]:
    """One temperature: profiles, table, figure, HDF5 and summary in ``out``."""
    params = {
        "celsius": celsius,
        "salt_aps_pdms": salt_aps_pdms,
        "salt_cps_pa": salt_cps_pa,
        "closest_approach": closest_approach,
    }
    salts = {"APS-PDMS": salt_aps_pdms, "CPS-PA": salt_cps_pa}
    results = compute(celsius, salts, closest_approach * 1e-9, points=800 if quick else 4000)

    summary: dict[str, Any] = {
        name: {kind: p.summary() for kind, p in pair.items()} for name, pair in results.items()
    }

    with h5py.File(out / "profiles.h5", "w") as f:
        config = {"case": "temperature_profiles", "parameters": params, "quick": quick}
        f.create_dataset("config", data=json.dumps(config))
        for name, pair in results.items():
            for kind, p in pair.items():
                g = f.create_group(f"{name}/{kind}")
                for key, unit in (("distance", "m"), ("energy", "J"), ("force", "N")):
                    g.create_dataset(key, data=getattr(p, key)).attrs["unit"] = unit
                g.attrs["summary"] = json.dumps(summary[name][kind])

    fig, axes = cd.plots.figure(2, 2, figsize=(11, 8), sharex=True)
    for row, (name, pair) in enumerate(results.items()):
        for col, kind in enumerate(("pp", "pw")):
            ax = axes[row][col]
            p = pair[kind]
            p.plot(ax, label=f"{celsius:g} °C")
            pair_name = "particle–particle" if kind == "pp" else "particle–wall"
            ax.set_title(f"{name} {salts[name]:g} mM, {pair_name}")
    cd.plots.save(fig, str(out / "profiles.png"))
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def summary_table(summary: dict[str, Any], parameters: dict[str, float]) -> str:
    """Per system and pair: salt, barrier and secondary minimum (kT, — where absent),
    the force that breaks the primary bond (nN) and the Hamaker constant (J)."""
    salts = {"APS-PDMS": parameters["salt_aps_pdms"], "CPS-PA": parameters["salt_cps_pa"]}
    rows = [
        [
            name,
            salts[name],
            kind,
            s["barrier_kT"],
            s["secondary_minimum_kT"],
            s["max_attractive_force"] * 1e9,
            s["hamaker"],
        ]
        for name, pairs in summary.items()
        for kind, s in pairs.items()
    ]
    return cd.sweep.format_table(
        f"xDLVO profiles at {parameters['celsius']:g} °C (pp: particle–particle, "
        "pw: particle–wall)",
        ["system", "salt mM", "pair", "barrier kT", "2nd min kT", "F_max nN", "A (J)"],
        rows,
    )


if __name__ == "__main__":
    cd.cli.case_main(__file__)
