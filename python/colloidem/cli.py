"""Command line: ``colloidem profile ...`` (potential profiles), ``colloidem run CASE.py``
(a study case), ``colloidem info FILE.h5`` (what a run file holds) and ``colloidem plot
FILE.h5 WHAT`` (its figures)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ._core import __version__
from .interactions import DLVO, XDLVO
from .materials import Material
from .medium import Water
from .profile import Profile, profile
from .sweep import case_main as case_main
from .sweep.case import CARRY_HELP, OVERWRITE_HELP, RESUME_HELP

if TYPE_CHECKING:
    from matplotlib.figure import Figure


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
    texture = p.add_mutually_exclusive_group()
    texture.add_argument(
        "--asperities",
        type=float,
        nargs=2,
        metavar=("RADIUS", "DENSITY"),
        help="a rough wall: hemispherical protrusions of RADIUS m at DENSITY per m²",
    )
    texture.add_argument(
        "--patches",
        type=float,
        nargs=3,
        metavar=("RADIUS", "FRACTION", "ZETA"),
        help="a patchy wall: discs of RADIUS m and potential ZETA V covering FRACTION",
    )
    p.add_argument(
        "--placements", type=int, default=24, help="rough/patchy wall: sphere placements"
    )
    p.add_argument("--surface-seed", type=int, default=0, help="rough/patchy wall: seed")


def _fmt(x: float | None, scale: float = 1.0, spec: str = ".3g") -> str:
    return "—" if x is None else format(x * scale, spec)


def profile_figure(results: Sequence[tuple[float, float, Profile]]) -> Figure:
    """What ``colloidem profile --plot`` saves: W (kT) and F (nN) against D (nm) for each
    (°C, mM, profile), barriers, minima and the largest attractive force marked and in
    view."""
    from . import plots

    fig, (a1, a2) = plots.figure(1, 2, figsize=(11, 4.2))
    for c, mm, p in results:
        label = f"{c:g} °C, {mm:g} mM"
        p.plot(a1, what="energy", components=False, label=label)
        p.plot(a2, what="force", components=False, label=label)
    a1.set_title("interaction energy")
    a2.set_title("force")
    return fig


def _run_textured_profile(
    args: argparse.Namespace, particle: Material, wall: Material, wall_name: str
) -> int:
    """``colloidem profile`` against a rough or patchy wall: the barrier and bond force
    over the placements (mean ± sd, extremes, the share without a barrier)."""
    from . import roughness

    if not args.wall:
        raise ValueError("--asperities and --patches describe a wall: give --wall")
    if args.plot or args.h5:
        raise ValueError("--plot and --h5 are for smooth profiles; use cd.roughness in Python")
    surface: roughness.Asperities | roughness.Patches
    if args.asperities:
        b, density = args.asperities
        surface = roughness.Asperities(radius=b, density=density, seed=args.surface_seed)
    else:
        r, fraction, zeta = args.patches
        surface = roughness.Patches(radius=r, fraction=fraction, zeta=zeta, seed=args.surface_seed)
    base = DLVO if args.dlvo else XDLVO
    spec = base(closest_approach=args.closest_approach, integration="surface_element")
    rows = []
    for mm in args.salt_mM:
        for c in args.celsius:
            prof = roughness.profile(
                particle,
                wall,
                Water(celsius=c, millimolar=mm),
                radius=args.radius,
                surface=surface,
                interactions=spec,
                placements=args.placements,
            )
            rows.append({"celsius": c, "salt_mM": mm, **prof.summary()})
    if args.json:
        json.dump(rows, sys.stdout, indent=2)
        print()
        return 0
    where = f"{args.particle} – {wall_name} ({surface}), a = {args.radius:g} m"
    print(f"{where}, {args.placements} placements")
    print(
        f"{'T °C':>6} {'salt mM':>8} {'no barrier':>10} {'barrier kT mean ± sd':>22} "
        f"{'min–max':>13} {'F_max nN mean ± sd':>20}"
    )
    for r_ in rows:
        barrier = (
            f"{r_['barrier_kT_mean']:.4g} ± {r_['barrier_kT_sd']:.2g}"
            if "barrier_kT_mean" in r_
            else "—"
        )
        spread = (
            f"{r_['barrier_kT_min']:.3g}–{r_['barrier_kT_max']:.3g}"
            if "barrier_kT_min" in r_
            else "—"
        )
        force = f"{r_['bond_force_mean'] * 1e9:.3g} ± {r_['bond_force_sd'] * 1e9:.2g}"
        print(
            f"{r_['celsius']:>6g} {r_['salt_mM']:>8g} {r_['no_barrier_fraction']:>10.2f} "
            f"{barrier:>22} {spread:>13} {force:>20}"
        )
    return 0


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
    if args.asperities or args.patches:
        return _run_textured_profile(args, particle, other, other_name)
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
        from . import plots

        plots.save(profile_figure(results), args.plot)
    return 0


PLOTS = ("series", "pressure", "snapshot", "geometry", "events", "coordination")


def _run_parsers(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser(
        "run", help="run a case script (cases/*.py) or a plan file (PLAN.toml, PLAN.json)"
    )
    p.add_argument("case", help="path of the case script, or of a plan file (.toml, .json)")
    p.add_argument(
        "--stop-at",
        type=float,
        metavar="SECONDS",
        help="a plan: stop at this simulated time (s) with a checkpoint (continue: --resume)",
    )
    p.add_argument("--quick", action="store_true", help="the case's small, fast size")
    p.add_argument("--out", help="output folder (default out/<case name>)")
    p.add_argument("--resume", action="store_true", help=RESUME_HELP)
    p.add_argument("--carry", metavar="DIR", help=CARRY_HELP)
    p.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)
    p.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="a case parameter"
    )
    p = sub.add_parser("info", help="summarise a run file: config, duration, series, events")
    p.add_argument("file")
    p = sub.add_parser("plot", help="figures of a run file")
    p.add_argument("file")
    p.add_argument("what", choices=PLOTS)
    p.add_argument("--out", help="image file (default FILE_<what>.png)")
    p.add_argument("--frame", type=int, default=-1, help="frame for snapshot/coordination")
    p.add_argument("--color-by", default="attached", choices=("attached", "cluster", "speed"))
    p = sub.add_parser(
        "animate",
        help="a run file's frames as a video (GIF, or MP4 with ffmpeg)",
        description="Renders every frame of a run file with a geometry: the particles "
        "coloured by attachment, cluster or speed, over the fluid speed where the frame has "
        "fluid fields, with the time and the pressure drop in a corner.",
    )
    p.add_argument("file")
    p.add_argument("--out", help="video file, .gif or .mp4 (default FILE.gif)")
    p.add_argument("--color-by", default="attached", choices=("attached", "cluster", "speed"))
    p.add_argument("--view", default="top", choices=("top", "side"))
    p.add_argument("--fps", type=float, default=6.0, help="frames per second of the video")


def _animate(args: argparse.Namespace) -> int:
    from . import plots
    from .geometry import geometry_from_config
    from .results import open as open_run

    run = open_run(args.file)
    if "geometry" not in run.run:
        raise ValueError(f"{args.file} has no geometry in /run: nothing to draw it in")
    geom = geometry_from_config(run.run, run.config["walls"])
    out = args.out or f"{args.file.rsplit('.', 1)[0]}.gif"
    print(plots.animate(run, geom, out, color_by=args.color_by, view=args.view, fps=args.fps))
    return 0


def _run_case(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .sweep import load_case, run_case

    case = Path(args.case)
    if case.suffix in (".toml", ".json"):
        from . import plan

        if args.quick or args.out or args.carry or args.set:
            raise ValueError("a plan file takes --resume, --overwrite and --stop-at only")
        outcome = plan.run(case, resume=args.resume, overwrite=args.overwrite, stop_at=args.stop_at)
        print(f"{plan.read(case)['output']['path']}: {outcome}")
        return 0
    out = Path(args.out) if args.out else Path("out") / case.stem
    given: dict[str, str] = {}
    for item in args.set:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--set {item!r}: write NAME=VALUE")
        given[name.strip()] = value.strip()
    loaded = load_case(case)
    summary = run_case(
        loaded,
        out,
        quick=args.quick,
        params=given,
        resume=args.resume,
        carry=args.carry,
        overwrite=args.overwrite,
    )
    print(json.dumps(summary, indent=2, default=str))
    table = loaded.report(summary, loaded.resolve(given))
    if table:
        print(f"\n{table}")
    return 0


def _info(args: argparse.Namespace) -> int:
    from .results import open as open_run

    print(open_run(args.file).info())
    return 0


def _plot(args: argparse.Namespace) -> int:
    from . import plots
    from .geometry import geometry_from_config
    from .results import open as open_run

    run = open_run(args.file)
    out = args.out or f"{args.file.rsplit('.', 1)[0]}_{args.what}.png"
    if args.what in ("series", "pressure"):
        cols = (
            ("pressure_drop", "superficial_velocity")
            if args.what == "pressure"
            else tuple(c for c in (run.protocol or run.series) if c != "time")
        )
        plots.series(run, cols, path=out)
    elif args.what in ("snapshot", "geometry"):
        if "geometry" not in run.run:
            raise ValueError(f"{args.file} has no geometry in /run: nothing to draw it in")
        geom = geometry_from_config(run.run, run.config["walls"])
        if args.what == "geometry":
            geom.plot(out)
        else:
            fr = run.frame(args.frame)
            plots.snapshot(
                geom,
                fr["position"],
                fr["radius"],
                color_by=args.color_by,
                velocities=fr.get("velocity"),
                path=out,
                title=f"{geom.name}, t = {fr['time']:.4g} s",
            )
    elif args.what == "events":
        plots.event_counts(run.events(), path=out)
    elif args.what == "coordination":
        fr = run.frame(args.frame)
        c = np.asarray(fr["coordination"], dtype=int)
        hist = np.bincount(c) / max(len(c), 1)
        plots.coordination({f"t = {fr['time']:.4g} s": list(hist)}, path=out)
    print(out)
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
    _run_parsers(sub)
    _sweep_parser(sub)
    args = parser.parse_args(argv)
    try:
        if args.command == "profile":
            return _run_profile(args)
        if args.command == "run":
            return _run_case(args)
        if args.command == "info":
            return _info(args)
        if args.command == "plot":
            return _plot(args)
        if args.command == "animate":
            return _animate(args)
        if args.command == "sweep":
            return _run_sweep(args)
    except (ValueError, OSError, KeyError, IndexError) as e:
        # bad input or an unreadable file: a message, not a traceback
        print(f"colloidem: error: {e}", file=sys.stderr)
        return 2
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
