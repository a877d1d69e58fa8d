"""Figures and a summary of a (possibly unfinished) full-size study-1 run, from a copy of its file."""
import json, sys
from pathlib import Path
import numpy as np
import colloidem as cd
from colloidem.studies import blocked_throats, throats

src, out = Path(sys.argv[1]), Path(sys.argv[2])
out.mkdir(parents=True, exist_ok=True)
run = cd.open(src)
geom = cd.geometry.geometry_from_config(run.run, run.config["walls"])
p = run.protocol
last = run.frame(-1)
x, a = last["position"], last["radius"]
g = cd.analysis.contacts(x, a, domain=geom.domain, walls=geom.walls)
blocked = blocked_throats(geom, x, a)
cd.plots.snapshot(geom, x, a, graph=g, path=str(out / "staggered_deposit.png"),
                  title=f"staggered (full size), t = {last['time'] * 1e3:.3g} ms (red: attached)")
for k, name in [(len(run.frame_names) // 3, "a"), (2 * len(run.frame_names) // 3, "b")]:
    f = run.frame(k)
    cd.plots.snapshot(geom, f["position"], f["radius"], path=str(out / f"staggered_deposit_{f['time'] * 1e3:.0f}ms.png"),
                      title=f"staggered (full size), t = {f['time'] * 1e3:.3g} ms")
cd.plots.series(run, ("pressure_drop", "n_attached", "n_particles"), path=str(out / "staggered_series.png"))
summary = {
    "staggered": {
        "time_reached_s": float(p["time"][-1]),
        "duration_s": 30e-3,
        "finished": bool(p["time"][-1] >= 30e-3 * (1 - 1e-6)),
        "blocked_passages": int(blocked.sum()),
        "open_passages": int((~blocked).sum()),
        "pressure_drop_initial": float(p["pressure_drop"][0]),
        "pressure_drop_final": float(p["pressure_drop"][-1]),
        "n_particles": int(p["n_particles"][-1]),
        "n_attached": int(p["n_attached"][-1]),
        "coordination_histogram": [float(v) for v in g.coordination_histogram()],
        "events": cd.analysis.event_counts(run.events()),
    }
}
(out / "summary.json").write_text(json.dumps(summary, indent=1))
print(json.dumps(summary))
