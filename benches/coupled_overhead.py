"""Cost of the CFD-DEM coupling on the study-sized cases (issue 4's overhead target).

For each case the study's simulation (fluid every ``every`` DEM steps) is stepped on one
thread and its own breakdown read (``Simulation.timings``, wall-clock seconds per part of
the step): the overhead is the coupling without the fluid solve (voidage, smoothing,
drag, deposition, interpolation, the held forces of every step) over the pair loop. The
same particles stepped without the fluid (``dem``) and the coupled step's CPU time give
the whole step's cost beside it (CPU seconds of this process, immune to other jobs'
time-slicing). ``--interval-cfl`` sets the studies' interval (0.1 of a cell of mean flow
per fluid step; the studies used 2 τ_p before, about 0.005).

Run: ``RAYON_NUM_THREADS=1 python benches/coupled_overhead.py`` (``--steps N``: DEM steps
timed per case, at least ten exchanges; ``--cases``: study cases, or copies of run files
``*.h5``, measured at their checkpoint: ``--cases clogging chip_150ms.h5``; ``--run-ms T``:
instead the overhead over T ms of each study case's filtration from its prefill, the
measure over a run rather than at its dilute start; ``--backwash F``: over a study-2
backwash of the clog left by F ms of filtration).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py

import colloidem as cd
from colloidem import studies
from colloidem.studies import polystyrene, stable_dt

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
import clogging_topologies as clog  # noqa: E402
import pore_backwash as pore  # noqa: E402


def cpu_per_step(step: Callable[[int], None], steps: int) -> float:
    t = time.process_time()
    step(steps)
    return (time.process_time() - t) / steps


def study_case(
    name: str,
) -> tuple[cd.Simulation, cd.Simulation, int, int, Callable[[float], cd.Filtration]]:
    """A study's full-size simulation prefilled with its feed: the coupled simulation,
    the same particles without the fluid, the fluid cells and the coupling interval.
    ``name``: ``clogging`` (study 1,
    staggered chip, DLVO), ``clogging_lubrication`` (with lubrication), ``pore`` (study
    2, single pore, xDLVO + lubrication); and the study's filtration protocol over a
    duration to be set (``--run-ms``)."""
    d = clog.DIAMETER
    ps = polystyrene("aps", zeta=-37e-3)
    pdms = cd.materials.get("pdms").with_(zeta=-23e-3, young=8.7e6)
    water = cd.Water(celsius=20, millimolar=100)
    if name.startswith("clogging"):
        v = clog.VARIANTS["lubrication" if name.endswith("lubrication") else "base"]
        geom = cd.geometry.microchannel_array(
            "staggered", wall=pdms, rows=6, passages=4, depth=50e-6, feed_length=80e-6
        )
        interactions: cd.DLVO | cd.XDLVO = clog._interactions(v)
        lub = v.get("lubrication")
        velocity, feed, d = 4.5e-3, 0.05, clog.DIAMETER
    else:
        geom = pore._geometry(quick=False)
        interactions, lub = pore._interactions(1.0, 1.0), 10e-9
        velocity, feed, d = 4.5e-3, 0.05, pore.DIAMETER

    def build(dt: float) -> cd.Simulation:
        return cd.Simulation(
            geometry=geom,
            medium=water,
            species=[cd.Species("ps", diameter=d, material=ps)],
            interactions=interactions,
            lubrication=None if lub is None else cd.Lubrication(min_gap=lub),
            dt=dt,
            seed=1,
            fluid_cell=5e-6,
            coupling=studies.coupling(dt, 5e-6, speed=velocity),
        )

    dt = stable_dt(build, speed=10 * velocity)
    sim = build(dt)
    with tempfile.TemporaryDirectory() as tmp:
        h5 = Path(tmp) / "prefill.h5"
        sim.run(
            cd.Filtration(velocity=velocity, feed_fraction=feed, duration=2e-5, prefill=True),
            output=cd.Output(h5, every=2e-5),
            force=True,
        )
        dem = without_fluid(h5, Path(tmp))
    every = studies.coupling(dt, 5e-6, speed=velocity).every

    def filtration(duration: float) -> cd.Filtration:
        return cd.Filtration(velocity=velocity, feed_fraction=feed, duration=duration)

    return sim, dem, math.prod(geom.fluid_grid(5e-6).cells), every, filtration


def without_fluid(h5: Path, tmp: Path) -> cd.Simulation:
    """The particles of the checkpoint of ``h5`` without the fluid (adhered pairs overlap
    beyond what ``add_particles`` accepts, so through a copy of the checkpoint without
    its fluid, in ``tmp``)."""
    bare = tmp / "dem.h5"
    shutil.copy(h5, bare)
    with h5py.File(bare, "r+") as f:
        ckpt = f["checkpoint"]
        config = json.loads(ckpt.attrs["config"])
        config.pop("fluid", None)
        ckpt.attrs["config"] = json.dumps(config)
        del ckpt["fluid"]
    return cd.Simulation.from_checkpoint(bare)


def checkpoint_case(h5: Path) -> tuple[cd.Simulation, cd.Simulation, int, int]:
    """A coupled run's state at the checkpoint of its file ``h5`` (a copy: not a file
    being written), e.g. a study chip after 150 ms of filtration: the coupled
    simulation, the same particles without the fluid, the cells and the interval."""
    with h5py.File(h5, "r") as f:
        fluid = json.loads(f["checkpoint"].attrs["config"])["fluid"]
    sim = cd.Simulation.from_checkpoint(h5)
    with tempfile.TemporaryDirectory() as tmp:
        dem = without_fluid(h5, Path(tmp))
    return sim, dem, math.prod(fluid["fluid"]["grid"]["cells"]), int(fluid["coupling"]["every"])


def measure(name: str, steps: int) -> dict[str, Any]:
    """The breakdown of study case ``name`` (:func:`study_case`), or of the checkpoint of
    the run file ``name`` when it ends in ``.h5`` (:func:`checkpoint_case`)."""
    if name.endswith(".h5"):
        sim, dem, cells, every = checkpoint_case(Path(name))
    else:
        sim, dem, cells, every, _ = study_case(name)
    steps = max(steps, 10 * every)
    sim.step(every)
    dem.step(1)
    before = sim.timings
    t_coupled = cpu_per_step(sim.step, steps)
    t_dem = cpu_per_step(dem.step, steps)
    after = sim.timings
    part = {
        k: after[k] - before[k] for k in ("total", "pairs", "neighbors", "exchange", "fluid_forces")
    }
    c0, c1 = before["coupling"], after["coupling"]
    coupling_parts = {
        k: c1[k] - c0[k] for k in ("fluid_solve", "voidage", "drag", "interpolation", "exchanges")
    }
    overhead = part["exchange"] - coupling_parts["fluid_solve"] + part["fluid_forces"]
    return {
        "case": name,
        "particles": len(sim),
        "cells": cells,
        "dt": sim.dt,
        "every": every,
        "steps": steps,
        "coupled_cpu_s_per_step": t_coupled,
        "dem_cpu_s_per_step": t_dem,
        "wall_s_per_step": {k: v / steps for k, v in part.items()},
        "coupling_s_per_exchange": {
            k: v / max(coupling_parts["exchanges"], 1)
            for k, v in coupling_parts.items()
            if k != "exchanges"
        },
        "overhead_s_per_step": overhead / steps,
        "overhead_over_pairs": overhead / part["pairs"],
        "threads": os.environ.get("RAYON_NUM_THREADS", "default"),
        "load": os.getloadavg()[0],
    }


def run_breakdown(before: dict[str, Any], after: dict[str, Any]) -> dict[str, Any]:
    """Issue 4's ratio between two readings of ``sim.timings`` around a run: its steps,
    the wall-clock seconds of its parts (the fluid solve among the exchanges), and the
    overhead (exchange without the solve, plus the held forces) over the pair loop and
    over the run."""
    part = {k: after[k] - before[k] for k in ("total", "pairs", "exchange", "fluid_forces")}
    solve = after["coupling"]["fluid_solve"] - (before["coupling"] or {}).get("fluid_solve", 0.0)
    overhead = part["exchange"] - solve + part["fluid_forces"]
    return {
        "steps": after["steps"] - before["steps"],
        "wall_s": {**part, "fluid_solve": solve},
        "overhead_over_pairs": overhead / part["pairs"],
        "overhead_over_total": overhead / part["total"],
        "threads": os.environ.get("RAYON_NUM_THREADS", "default"),
    }


def describe_run(r: dict[str, Any]) -> str:
    """The parts and ratios of a :func:`run_breakdown` in one line."""
    w = r["wall_s"]
    return (
        f"pairs {w['pairs']:.1f} s, exchange {w['exchange']:.1f} s (solve "
        f"{w['fluid_solve']:.1f}), forces {w['fluid_forces']:.1f} s of {w['total']:.1f} s; "
        f"overhead {100 * r['overhead_over_pairs']:.1f} % of the pair loop, "
        f"{100 * r['overhead_over_total']:.1f} % of the run"
    )


def measure_run(name: str, duration: float) -> dict[str, Any]:
    """The overhead over a whole stretch of study case ``name``'s filtration: ``duration``
    (s) from its prefilled first state, the feed kept entering and the deposit growing
    (as a study run: its dilute start, the worst state, is one part of it)."""
    sim, _, cells, every, filtration = study_case(name)
    protocol = filtration(duration)
    before = sim.timings
    t = time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        sim.run(protocol, output=cd.Output(Path(tmp) / "run.h5", every=duration), force=True)
    cpu = time.process_time() - t
    return {
        "case": name,
        "run_s": duration,
        "particles_end": len(sim),
        "cells": cells,
        "every": every,
        "cpu_s": cpu,
        **run_breakdown(before, sim.timings),
    }


def measure_backwash(filtration: float) -> dict[str, Any]:
    """The overhead over a study-2 backwash: the full pore filtered for ``filtration`` (s)
    as the study does (its last clog state), then the study's backwash of that clog
    (reference interactions, the whole velocity schedule) with the study's coupling."""
    p = {k: float(v.default) for k, v in pore.PARAMETERS.items()}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        state = pore.filtration(out, False, p | {"filtration_time": filtration})[-1]
        dt = cd.open(state).config["dt"]
        schedule = cd.Backwash.STUDY_STEPS
        c = studies.coupling(
            dt,
            5e-6,
            speed=max(u for _, u in schedule),
            changes=studies.shortest_change(schedule),
        )
        sim = cd.Simulation.from_checkpoint(
            state, fluid_cell=5e-6, coupling=c, interactions=pore._interactions(1.0, 1.0)
        )
        bw = cd.Backwash(schedule)
        before = sim.timings
        sim.run(bw, output=cd.Output(out / "backwash.h5", every=bw.duration), force=True)
        after = sim.timings
    return {
        "case": "pore_backwash",
        "filtration_s": filtration,
        "attached": bw.n0,
        "every": c.every,
        **run_breakdown(before, after),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--cases", nargs="+", default=["clogging", "clogging_lubrication", "pore"])
    ap.add_argument("--interval-cfl", type=float, default=studies.INTERVAL_CFL)
    ap.add_argument(
        "--run-ms",
        type=float,
        default=None,
        help="instead: the overhead over this many ms of each case's filtration",
    )
    ap.add_argument(
        "--backwash",
        type=float,
        default=None,
        metavar="FILTRATION_MS",
        help="instead: the overhead over a study-2 backwash of the clog after this filtration",
    )
    args = ap.parse_args()
    studies.INTERVAL_CFL = args.interval_cfl
    if args.backwash is not None:
        r = measure_backwash(args.backwash * 1e-3)
        print(json.dumps(r))
        print(
            f"pore backwash of {r['attached']} attached particles ({r['steps']} steps, fluid "
            f"every {r['every']}): {describe_run(r)}"
        )
        return
    if args.run_ms is not None:
        for name in args.cases:
            r = measure_run(name, args.run_ms * 1e-3)
            print(json.dumps(r))
            print(
                f"{name}, {args.run_ms:g} ms of filtration ({r['steps']} steps, "
                f"{r['particles_end']} particles at the end): {describe_run(r)}"
            )
        return
    for name in args.cases:
        r = measure(name, args.steps)
        print(json.dumps(r))
        w, c = r["wall_s_per_step"], r["coupling_s_per_exchange"]
        print(
            f"{name}: {r['particles']} particles, {r['cells']} cells, every {r['every']}: "
            f"coupled {r['coupled_cpu_s_per_step']:.3e} CPU s/step (DEM alone "
            f"{r['dem_cpu_s_per_step']:.3e}); per step: pairs {w['pairs']:.3e} s, exchange "
            f"{w['exchange']:.3e} s (per exchange: solve {c['fluid_solve']:.3e}, voidage "
            f"{c['voidage']:.3e}, drag {c['drag']:.3e}, interpolation {c['interpolation']:.3e}), "
            f"forces {w['fluid_forces']:.3e} s; overhead {r['overhead_s_per_step']:.3e} s/step "
            f"= {100 * r['overhead_over_pairs']:.0f} % of the pair loop"
        )


if __name__ == "__main__":
    main()
