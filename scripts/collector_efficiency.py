"""The clean-bed single-collector efficiency η₀ against particle size (issue 27 §3): Brownian
trajectories through Happel's cell (``colloidem.collector.deposit``) for d_p = 0.05–5 µm,
against Tufenkji & Elimelech (2004) and the limit without retardation or van der Waals
attraction. Writes the table (Markdown, to stdout) and ``docs/images/collector_efficiency.png``.
Not run in CI (minutes); the quick check at 1 µm is ``tests/test_collector.py``.

Conditions: d_c = 0.3 mm, ε = 0.4, U = 4 m/day, T = 298 K, water (μ = 0.89 mPa s,
ρ_f = 997 kg/m³), ρ_p = 1050 kg/m³ with settling along the flow, A = 1e-20 J (the
correlation's N_A and N_vdW, and the trajectories' attraction in the "retarded + vdW"
runs, which also use Bevan–Prieve's near-wall drag). Batches of particles are released
over the whole cell section (radius b) until 270 have reached the collector (Wilson
interval ≈ ±12 %) or 200 000 were released.

Usage: python scripts/collector_efficiency.py [--target 270] [--out PATH]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import colloidem.collector as cc

SIZES_UM = [0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0]


MODES = {"ideal": ("off", 0.0), "retarded + vdW": ("bevan_prieve", 1e-20)}


def measure(
    d_p: float, mode: str, target: int, batch: int, limit: int
) -> tuple[cc.Deposit, float, int]:
    """Releases batches of ``batch`` until ``target`` reached or ``limit`` released; the
    pooled counts as one Deposit, the seconds taken and the batches run."""
    wall_mobility, hamaker = MODES[mode]
    c = cc.Conditions(particle_diameter=d_p)
    start = time.perf_counter()
    released = reached = passed = remaining = steps = 0
    runs: list[cc.Deposit] = []
    seed = 1
    while reached < target and released < limit:
        r = cc.deposit(c, batch, seed=seed, wall_mobility=wall_mobility, hamaker=hamaker)
        runs.append(r)
        released += r.released
        reached += r.reached
        passed += r.passed
        remaining += r.remaining
        steps += r.steps
        seed += 1
    eta, lo, hi = cc.collector_efficiency(reached, released, runs[0].area_ratio)
    pooled = cc.Deposit(
        conditions=c,
        wall_mobility=wall_mobility,
        hamaker=hamaker,
        released=released,
        reached=reached,
        passed=passed,
        remaining=remaining,
        steps=steps,
        dt=runs[0].dt,
        area_ratio=runs[0].area_ratio,
        eta=eta,
        lower=lo,
        upper=hi,
        reached_from=[x for r in runs for x in r.reached_from],
    )
    return pooled, time.perf_counter() - start, len(runs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", type=int, default=270)
    ap.add_argument("--batch", type=int, default=20_000)
    ap.add_argument("--limit", type=int, default=200_000)
    ap.add_argument("--out", default="docs/images/collector_efficiency.png")
    args = ap.parse_args()
    rows = []
    print(
        "| d_p (µm) | near collector | Δt (s) | released | reached | η₀ (95 %) | TE 2004 | "
        "η₀/TE | ideal limit | η₀/ideal | run (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for d in SIZES_UM:
        for mode in MODES:
            r, seconds, _ = measure(d * 1e-6, mode, args.target, args.batch, args.limit)
            te = cc.tufenkji_elimelech(r.conditions).total
            ideal = cc.ideal_limit(r.conditions).total
            rows.append((d, mode, r))
            print(
                f"| {d:g} | {mode} | {r.dt:.2g} | {r.released} | {r.reached} | "
                f"{r.eta:.3g} ({r.lower:.3g}–{r.upper:.3g}) | {te:.3g} | {r.eta / te:.2f} | "
                f"{ideal:.3g} | {r.eta / ideal:.2f} | {seconds:.0f} |",
                flush=True,
            )
    plot(rows, Path(args.out))


def plot(rows: list[tuple[float, str, cc.Deposit]], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    d = np.geomspace(0.03, 8.0, 200)
    te = [cc.tufenkji_elimelech(cc.Conditions(particle_diameter=x * 1e-6)).total for x in d]
    ideal = [cc.ideal_limit(cc.Conditions(particle_diameter=x * 1e-6)).total for x in d]
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    ax.loglog(d, te, "k-", label="Tufenkji & Elimelech (2004)")
    ax.loglog(d, ideal, "k--", label="ideal limit (Levich + Yao + settling)")
    for (mode, style), colour in zip(
        (("ideal", "o"), ("retarded + vdW", "s")), ("C0", "C3"), strict=True
    ):
        sel = [row for row in rows if row[1] == mode]
        x = [row[0] for row in sel]
        eta = np.array([row[2].eta for row in sel])
        err = np.array([[r.eta - r.lower, r.upper - r.eta] for _, _, r in sel]).T
        ax.errorbar(
            x,
            eta,
            yerr=err,
            fmt=style,
            color=colour,
            capsize=3,
            label=f"trajectories, {mode} (95 %)",
        )
        print(f"{mode}: smallest η₀ of the runs at d_p = {x[int(np.argmin(eta))]:g} µm")
    ax.set_xlabel("particle diameter d_p (µm)")
    ax.set_ylabel("single-collector efficiency η₀")
    ax.set_title("d_c = 0.3 mm, ε = 0.4, U = 4 m/day, ρ_p = 1050 kg/m³", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=150)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
