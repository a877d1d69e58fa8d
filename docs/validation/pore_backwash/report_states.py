"""The clog states of a full-size study-2 filtration, from copies of their files
(``clog_state1.h5`` ... as ``cases/pore_backwash.py`` writes them):

    python report_states.py OUT_DIR STATE1.h5 [STATE2.h5 ...]

Writes ``OUT_DIR/clog_states.json`` (per state: time, particles, attached, the pore's
throat coverage, the coordination histogram and the event counts up to then) and a
picture of each state, analysed from its last checkpoint as the case does.
"""

import json
import sys
from pathlib import Path

import numpy as np

import colloidem as cd
from colloidem.studies import BLOCKED_AREA_FRACTION, throat_coverage

out = Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)
states = {}
for k, src in enumerate(sys.argv[2:], start=1):
    run = cd.open(src)
    geom = cd.geometry.geometry_from_config(run.run, run.config["walls"])
    sim = cd.Simulation.from_checkpoint(src)
    g = sim.contacts()
    coverage = float(throat_coverage(geom, sim.positions, sim.radii)[0])
    cd.plots.snapshot(
        geom,
        sim.positions,
        sim.radii,
        graph=g,
        path=str(out / f"clog_state{k}.png"),
        title=f"clog state {k}, t = {sim.time * 1e3:.3g} ms (red: attached)",
    )
    states[f"state{k}"] = {
        "time_s": sim.time,
        "n_particles": len(sim),
        "n_attached": int(np.count_nonzero(g.attached)),
        "pore_coverage": coverage,
        "blocked": coverage >= BLOCKED_AREA_FRACTION,
        "coordination_histogram": [float(v) for v in g.coordination_histogram()],
        "events": cd.analysis.event_counts(run.events()),
    }
(out / "clog_states.json").write_text(json.dumps(states, indent=1))
print(json.dumps(states))
