"""Cost of the CFD-DEM coupling on the study-sized cases (issue 4's overhead target).

For each case the same particles are stepped three ways, on one thread, timed in CPU
seconds of this process (immune to other jobs' time-slicing):

- ``coupled``: the study's simulation (fluid every ``every`` DEM steps);
- ``dem``: the same particles, positions and velocities without the fluid;
- ``fluid``: the bare fluid of the same grid and boundaries stepped by ``every`` DEM
  steps (no particles; its operators are not rebuilt, so it is a lower bound on the
  coupled fluid step and the overhead below an upper bound).

Overhead per DEM step = coupled − dem − fluid / every: voidage, smoothing, drag,
interpolation and deposition. Run: ``RAYON_NUM_THREADS=1 python benches/coupled_overhead.py``
(``--steps N``: DEM steps timed per case, at least ten exchanges; ``--cases``).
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
from colloidem.studies import coupling, polystyrene, stable_dt

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "cases"))
import clogging_topologies as clog  # noqa: E402
import pore_backwash as pore  # noqa: E402


def cpu_per_step(step: Callable[[int], None], steps: int) -> float:
    t = time.process_time()
    step(steps)
    return (time.process_time() - t) / steps


Case = tuple[cd.Simulation, cd.Simulation, cd.geometry.Geometry, cd.Water, float, int, float]


def study_case(name: str) -> Case:
    """A study's full-size simulation prefilled with its feed: the coupled simulation,
    the same particles without the fluid, the geometry, the medium, the DEM step (s),
    the coupling interval and the inlet velocity (m/s). ``name``: ``clogging`` (study 1,
    staggered chip, DLVO), ``clogging_lubrication`` (with lubrication), ``pore`` (study
    2, single pore, xDLVO + lubrication)."""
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
            coupling=coupling(dt, d, water.viscosity, cell=5e-6),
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
        # the same state without the fluid (adhered pairs overlap beyond what
        # add_particles accepts, so through a copy of the checkpoint without its fluid)
        bare = Path(tmp) / "dem.h5"
        shutil.copy(h5, bare)
        with h5py.File(bare, "r+") as f:
            ckpt = f["checkpoint"]
            config = json.loads(ckpt.attrs["config"])
            config.pop("fluid", None)
            ckpt.attrs["config"] = json.dumps(config)
            del ckpt["fluid"]
        dem = cd.Simulation.from_checkpoint(bare)
    every = coupling(dt, d, water.viscosity, cell=5e-6).every
    return sim, dem, geom, water, dt, every, velocity


def measure(name: str, steps: int) -> dict[str, Any]:
    sim, dem, geom, water, dt, every, velocity = study_case(name)
    steps = max(steps, 10 * every)
    sim.step(every)
    dem.step(1)
    t_coupled = cpu_per_step(sim.step, steps)
    t_dem = cpu_per_step(dem.step, steps)
    fluid = geom.fluid(water, 5e-6, velocity=velocity)
    fluid.step(every * dt)
    reps = max(3, steps // every)
    t = time.process_time()
    for r in range(reps):
        fluid.step(every * dt, time=(r + 1) * every * dt)
    t_fluid = (time.process_time() - t) / reps
    overhead = t_coupled - t_dem - t_fluid / every
    return {
        "case": name,
        "particles": len(sim),
        "cells": math.prod(geom.fluid_grid(5e-6).cells),
        "dt": dt,
        "every": every,
        "steps": steps,
        "coupled_s_per_step": t_coupled,
        "dem_s_per_step": t_dem,
        "fluid_s_per_exchange": t_fluid,
        "overhead_s_per_step": overhead,
        "overhead_over_dem": overhead / t_dem,
        "threads": os.environ.get("RAYON_NUM_THREADS", "default"),
        "load": os.getloadavg()[0],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--cases", nargs="+", default=["clogging", "clogging_lubrication", "pore"])
    args = ap.parse_args()
    for name in args.cases:
        r = measure(name, args.steps)
        print(json.dumps(r))
        print(
            f"{name}: {r['particles']} particles, {r['cells']} cells, every {r['every']}: "
            f"DEM {r['dem_s_per_step']:.3e} s/step, coupled {r['coupled_s_per_step']:.3e}, "
            f"fluid {r['fluid_s_per_exchange']:.3e} s per exchange, overhead "
            f"{r['overhead_s_per_step']:.3e} s/step = "
            f"{100 * r['overhead_over_dem']:.0f} % of the DEM step"
        )


if __name__ == "__main__":
    main()
