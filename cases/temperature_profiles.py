"""Temperature study, potentials only (SPEC §9.3): xDLVO profiles of anionic PS on PDMS
at 50 mM and cationic PS on polyamide at 10 mM, at 20 and 80 °C, particle–particle and
particle–wall, every property from the temperature models of the material library.

Prints the energy barriers and saves ``profiles.png`` and ``summary.json`` in the output
folder. Usage: ``python cases/temperature_profiles.py [--out DIR] [--quick]``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import colloidem as cd  # noqa: E402

RADIUS = 2.1e-6  # m: the study's "4.2 µm" particles are diameters (SPEC conventions)
SYSTEMS = {
    "APS-PDMS 50 mM": ("aps", "pdms", 50.0),
    "CPS-PA 10 mM": ("cps", "pa", 10.0),
}
TEMPERATURES = (20.0, 80.0)


def compute(points: int) -> dict[str, dict[str, dict[str, cd.Profile]]]:
    out: dict[str, dict[str, dict[str, cd.Profile]]] = {}
    for name, (particle, wall, mm) in SYSTEMS.items():
        out[name] = {}
        for celsius in TEMPERATURES:
            water = cd.Water(celsius=celsius, millimolar=mm)
            out[name][f"{celsius:g}"] = {
                "pp": cd.profile(
                    particle,
                    particle,
                    water,
                    radius=RADIUS,
                    geometry="sphere-sphere",
                    points=points,
                ),
                "pw": cd.profile(particle, wall, water, radius=RADIUS, points=points),
            }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/temperature_profiles", help="output folder")
    ap.add_argument("--quick", action="store_true", help="coarser profiles (tests)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = compute(points=800 if args.quick else 4000)

    summary: dict[str, dict[str, dict[str, object]]] = {}
    print(
        f"{'system':<16} {'T °C':>5} {'pair':>4} {'barrier kT':>11} {'2nd min kT':>11} "
        f"{'F_max nN':>9} {'A (J)':>10}"
    )
    for name, by_t in results.items():
        summary[name] = {}
        for t, pair in by_t.items():
            summary[name][t] = {}
            for kind, p in pair.items():
                s = p.summary()
                summary[name][t][kind] = s
                sec = "—" if p.secondary_minimum_kT is None else f"{p.secondary_minimum_kT:.3g}"
                print(
                    f"{name:<16} {t:>5} {kind:>4} {p.barrier_kT:>11.4g} {sec:>11} "
                    f"{p.max_attractive_force * 1e9:>9.3g} {p.hamaker:>10.3g}"
                )

    fig, axes = plt.subplots(2, 2, figsize=(11, 8), sharex=True)
    for row, (name, by_t) in enumerate(results.items()):
        for col, kind in enumerate(("pp", "pw")):
            ax = axes[row][col]
            for t, pair in by_t.items():
                pair[kind].plot(ax, label=f"{t} °C", components=False)
            ax.set_title(f"{name}, {'particle–particle' if kind == 'pp' else 'particle–wall'}")
            w = [pair[kind].energy / pair[kind].thermal_energy for pair in by_t.values()]
            hi = max(float(x.max()) for x in w)
            ax.set_ylim(-max(50.0, 0.2 * hi), max(50.0, 1.2 * hi))
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "profiles.png", dpi=120)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"wrote {out / 'profiles.png'} and {out / 'summary.json'}")


if __name__ == "__main__":
    main()
