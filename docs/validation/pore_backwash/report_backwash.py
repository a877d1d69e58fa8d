"""Backwash efficiency per hold of the study's schedule, from copies of (possibly
unfinished) full-size backwash files (``backwash_<variant>_state<k>.h5`` as
``cases/pore_backwash.py`` writes them):

    python report_backwash.py OUT_DIR FILE.h5 [FILE.h5 ...]

Writes ``OUT_DIR/backwash.json`` (per file: the case's keys ``velocity``, ``efficiency``,
``attached_initial``, ``attached_final`` for the holds reached, and how far the run got)
and ``OUT_DIR/backwash_efficiency.png`` (efficiency against velocity, one curve per file),
and for every run that removed particles the clog at the start, before the last hold and
at the end (``<run>_snapshot_<k>.png``, coloured by cluster).
The efficiency at the end of each hold is read from the run's protocol table as
``Backwash.efficiency_by_step`` takes it from the run's history.
"""

import json
import sys
from pathlib import Path

import numpy as np

import colloidem as cd

out = Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)
schedule = cd.Backwash.STUDY_STEPS
holds = [
    (v_a, t_b)
    for (_, v_a), (t_b, v_b) in zip(schedule, schedule[1:], strict=False)
    if v_a == v_b > 0
]
result, curves = {}, {}
for src in map(Path, sys.argv[2:]):
    table = cd.open(src).protocol
    t = np.asarray(table["time"])
    t = t - t[0]
    attached = np.asarray(table["n_attached"])
    efficiency = np.asarray(table["backwash_efficiency"])
    # the table is recorded every `every` s: a hold is reached once its last record is
    step = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    reached = [(v, t_end) for v, t_end in holds if t[-1] >= t_end - 1.5 * step]
    rows = [int(np.searchsorted(t, t_end + 1e-12) - 1) for _, t_end in reached]
    name = src.stem.removeprefix("backwash_")
    result[name] = {
        "velocity": [v for v, _ in reached],
        "efficiency": [float(efficiency[k]) for k in rows],
        "attached_initial": int(attached[0]),
        "attached_final": int(attached[-1]),
        "schedule_time_reached_s": float(t[-1]),
        "finished": bool(t[-1] >= schedule[-1][0] - 1.5 * step),
    }
    if result[name]["attached_final"] < result[name]["attached_initial"]:
        run = cd.open(src)
        geom = cd.geometry.geometry_from_config(run.run, run.config["walls"])
        last = len(run.frame_names) - 1
        for k in (0, int(round(last * 12.5 / 15)), last):
            fr = run.frame(k)
            cd.plots.snapshot(
                geom,
                fr["position"],
                fr["radius"],
                color_by="cluster",
                path=str(out / f"{name}_snapshot_{k:02d}.png"),
                title=f"{name}, t = {fr['time'] * 1e3:.3g} ms (colour: cluster)",
            )
    curves[name] = [
        {"velocity": v, "efficiency": e}
        for v, e in zip(result[name]["velocity"], result[name]["efficiency"], strict=True)
    ]
(out / "backwash.json").write_text(json.dumps(result, indent=1))
cd.plots.backwash_efficiency(curves, path=str(out / "backwash_efficiency.png"))
print(json.dumps(result, indent=1))
