"""Command line: ``colloidem profile ...`` (more subcommands come with the simulation)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from ._core import __version__
from .interactions import DLVO, XDLVO
from .medium import Water
from .profile import Profile, profile
from .sweep import case_main as case_main


def _profile_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "profile",
        help="xDLVO potential profile of a particle against a wall or a particle",
        description="Prints barrier, minima and bond strength; optionally plots and saves.",
    )
    p.add_argument("--particle", required=True, help="material name (aps, cps, pdms, pa)")
    target = p.add_mutually_exclusive_group(required=True)
    target.add_argument("--wall", help="wall material (sphere-plate)")
    target.add_argument("--other", help="second particle's material (sphere-sphere)")
    p.add_argument("--radius", type=float, default=2.1e-6, help="particle radius, m")
    p.add_argument("--other-radius", type=float, help="second particle's radius, m")
    p.add_argument("--salt-mM", type=float, required=True, nargs="+", help="1:1 salt, mM")
    p.add_argument("--celsius", type=float, nargs="+", default=[20.0], help="temperature(s), °C")
    p.add_argument("--dlvo", action="store_true", help="DLVO only (no acid–base)")
    p.add_argument("--closest-approach", type=float, default=0.158e-9, help="D_min, m")
    p.add_argument("--hamaker", type=float, help="Hamaker constant, J (default Lifshitz)")
    p.add_argument("--zeta-particle", type=float, help="fixed particle zeta potential, V")
    p.add_argument("--zeta-other", type=float, help="fixed wall/second-particle zeta, V")
    p.add_argument("--plot", help="save a figure of W/kT and F to this file")
    p.add_argument("--h5", help="save each profile to HDF5 (suffix _<celsius>C_<mM>mM added)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _fmt(x: float | None, scale: float = 1.0, spec: str = ".3g") -> str:
    return "—" if x is None else format(x * scale, spec)


def _run_profile(args: argparse.Namespace) -> int:
    from .materials import get

    particle = get(args.particle)
    if args.zeta_particle is not None:
        particle = particle.with_(zeta=args.zeta_particle)
    other_name = args.wall or args.other
    other = get(other_name)
    if args.zeta_other is not None:
        other = other.with_(zeta=args.zeta_other)
    spec = (DLVO if args.dlvo else XDLVO)(closest_approach=args.closest_approach)
    geometry = "sphere-plate" if args.wall else "sphere-sphere"
    results: list[tuple[float, float, Profile]] = []
    for mm in args.salt_mM:
        for c in args.celsius:
            prof = profile(
                particle,
                other,
                Water(celsius=c, millimolar=mm),
                radius=args.radius,
                geometry=geometry,
                other_radius=args.other_radius,
                interactions=spec,
                hamaker=args.hamaker,
            )
            results.append((c, mm, prof))
            if args.h5:
                stem = args.h5[:-3] if args.h5.endswith(".h5") else args.h5
                prof.save(f"{stem}_{c:g}C_{mm:g}mM.h5")
    if args.json:
        rows = [{"celsius": c, "salt_mM": mm, **p.summary()} for c, mm, p in results]
        json.dump(rows, sys.stdout, indent=2)
        print()
    else:
        print(f"{args.particle} – {other_name} ({geometry}), a = {args.radius:g} m")
        print(
            f"{'T °C':>6} {'salt mM':>8} {'barrier kT':>11} {'at nm':>7} {'2nd min kT':>11} "
            f"{'at nm':>7} {'1st min kT':>11} {'F_max nN':>9} {'v_Stokes m/s':>13}"
        )
        for c, mm, p in results:
            print(
                f"{c:>6g} {mm:>8g} {_fmt(p.barrier_kT, 1, '.4g'):>11} "
                f"{_fmt(p.barrier_distance, 1e9):>7} {_fmt(p.secondary_minimum_kT):>11} "
                f"{_fmt(p.secondary_minimum_distance, 1e9):>7} "
                f"{_fmt(p.primary_minimum_kT, 1, '.4g'):>11} "
                f"{_fmt(p.max_attractive_force, 1e9):>9} {_fmt(p.stokes_velocity):>13}"
            )
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
        for c, mm, p in results:
            label = f"{c:g} °C, {mm:g} mM"
            p.plot(a1, what="energy", components=False, label=label)
            p.plot(a2, what="force", components=False, label=label)
        a1.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
    return 0


def _sweep_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "sweep",
        help="run a case over a parameter grid on Dask (resumable)",
        description="One task per grid point on dask.distributed (a local cluster unless "
        "--scheduler is given); each point writes OUT/<point>/ (summary.json, point.h5 with "
        "its parameters in /config); finished points are skipped when run again. Writes "
        "OUT/table.csv and OUT/plots/vs_<parameter>.png.",
    )
    p.add_argument("case", help="case script (cases/X.py)")
    p.add_argument(
        "--grid",
        action="append",
        required=True,
        metavar="NAME=V1,V2,...",
        help="values of one parameter, may carry a unit (salt_mM=0.01M,50); repeat for a "
        "cartesian product",
    )
    p.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786)")
    p.add_argument("--workers", type=int, help="local cluster: worker processes (default: cores)")
    p.add_argument("--retries", type=int, default=2, help="retries of a failed point (2)")
    p.add_argument("--quick", action="store_true", help="the cases' quick size")
    p.add_argument("--out", help="output folder (default out/sweeps/<case>)")
    p.add_argument("--no-plots", action="store_true", help="skip the standard plots")


def _run_sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from . import sweep

    out = Path(args.out or f"out/sweeps/{Path(args.case).stem}")
    try:
        report = sweep.run_sweep(
            args.case,
            out,
            grid=sweep.parse_grid(args.grid),
            quick=args.quick,
            scheduler=args.scheduler,
            workers=args.workers,
            retries=args.retries,
        )
    except sweep.SweepError as e:
        print(f"colloidem: sweep: {e}", file=sys.stderr)
        return 1
    except ImportError as e:
        print(f"colloidem: error: {e}", file=sys.stderr)
        return 1
    table = sweep.collect(out)
    table.to_csv(out / "table.csv", index=False)
    print(f"{len(report.ran)} points run, {len(report.skipped)} skipped; {out / 'table.csv'}")
    if not args.no_plots:
        for path in sweep.plot_sweep(table, out / "plots", report.case.metrics or None):
            print(f"wrote {path}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="colloidem", description=__doc__)
    parser.add_argument("--version", action="version", version=f"colloidem {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    _profile_parser(sub)
    _sweep_parser(sub)
    args = parser.parse_args(argv)
    try:
        if args.command == "profile":
            return _run_profile(args)
        if args.command == "sweep":
            return _run_sweep(args)
    except ValueError as e:
        print(f"colloidem: error: {e}", file=sys.stderr)
        return 2
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
