"""Figures and the case's summary keys of one (possibly unfinished) full-size study-1 run,
from a copy of its HDF5 file (a running file is copied first: ``cp run.h5 copy.h5``).

    python report.py COPY.h5 OUT_DIR TOPOLOGY [DURATION_S]

Writes ``OUT_DIR/summary.json`` (the keys of ``cases/clogging_topologies.py`` for this
topology, plus how far the run got) at its last checkpoint, the deposit then and at a
third and two thirds of the frames, and the pressure drop, attached and particle counts over time.
"""

import json
import sys
from pathlib import Path

import numpy as np

import colloidem as cd
from colloidem.studies import blocked_throats, throats

src, out, topology = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
duration = float(sys.argv[4]) if len(sys.argv) > 4 else 30e-3
out.mkdir(parents=True, exist_ok=True)
run = cd.open(src)
geom = cd.geometry.geometry_from_config(run.run, run.config["walls"])
p = run.protocol
# the state of the last checkpoint, analysed as the case does (the engine's bond gaps)
sim = cd.Simulation.from_checkpoint(src)
x, a, g = sim.positions, sim.radii, sim.contacts()
blocked = blocked_throats(geom, x, a)
inside = [(lo, hi) for (lo, hi), b in zip(throats(geom), blocked, strict=True) if b]
volume = sum(float(np.prod(np.subtract(hi, lo))) for lo, hi in inside)
solid = sum(
    cd.analysis.solid_fraction(x, a, lo, hi) * float(np.prod(np.subtract(hi, lo)))
    for lo, hi in inside
)
title = f"{topology} (full size), t = {sim.time * 1e3:.3g} ms"
cd.plots.snapshot(
    geom, x, a, graph=g, path=str(out / f"{topology}_deposit.png"), title=title + " (red: attached)"
)
for k in (len(run.frame_names) // 3, 2 * len(run.frame_names) // 3):
    f = run.frame(k)
    cd.plots.snapshot(
        geom,
        f["position"],
        f["radius"],
        path=str(out / f"{topology}_deposit_{f['time'] * 1e3:.0f}ms.png"),
        title=f"{topology} (full size), t = {f['time'] * 1e3:.3g} ms",
    )
cd.plots.series(
    run, ("pressure_drop", "n_attached", "n_particles"), path=str(out / f"{topology}_series.png")
)
summary = {
    topology: {
        "time_reached_s": sim.time,
        "duration_s": duration,
        "finished": bool(run.finished),
        "blocked_passages": int(blocked.sum()),
        "open_passages": int((~blocked).sum()),
        "pressure_drop_initial": float(p["pressure_drop"][0]),
        "pressure_drop_final": float(p["pressure_drop"][p["time"] <= sim.time * (1 + 1e-9)][-1]),
        "clog_solid_fraction": float(solid / volume) if volume > 0 else 0.0,
        "n_particles": len(x),
        "n_attached": int(np.count_nonzero(g.attached)),
        "coordination_histogram": [float(v) for v in g.coordination_histogram()],
        "events": cd.analysis.event_counts(run.events()),
        "coupling_every": (run.run.get("coupling") or {}).get("every"),
        "dt": run.config["dt"],
    }
}
(out / "summary.json").write_text(json.dumps(summary, indent=1))
print(json.dumps(summary))
