"""The finished runs of a (possibly unfinished) full-size study-4 output folder, analysed
as ``cases/soft_cake.py`` analyses each run, from copies of their files:

    python report_partial.py OUT_DIR RUN.h5 [RUN.h5 ...]

``RUN.h5`` as the case names them (``hard_10mbar.h5``, ``gel_100kPa_300mbar.h5``,
``hard_300mbar_dense_steps.h5``, ...). Writes ``OUT_DIR/summary.json`` (per run: the
case's keys — solid fraction, flux, cake and membrane resistance, coordination and
contact-distance profiles — at the run's last checkpoint, its simulated time and whether
it finished) and ``OUT_DIR/tmp_flux.png`` (flux against TMP per particle kind, for the
filtrations present).
"""

import json
import sys
from pathlib import Path

import numpy as np

import colloidem as cd

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "cases"))
import soft_cake as sc  # noqa: E402

out = Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)
summary: dict[str, dict] = {}
for f in map(Path, sys.argv[2:]):
    run = cd.open(f)
    geom = cd.geometry.geometry_from_config(run.run, run.config["walls"])
    sim = cd.Simulation.from_checkpoint(f)
    r = sc._cake_state(sim, geom, f)
    stages = run.run.get("protocols", [])
    end = sum(float(s.get("duration") or 0.0) for s in stages)
    r["time"] = sim.time
    r["finished"] = bool(stages) and sim.time >= 0.999 * end
    summary[f.stem] = r
(out / "summary.json").write_text(json.dumps(summary, indent=1))

plt = cd.plots._plt()
fig, ax = plt.subplots(figsize=(5, 4))
kinds: dict[str, list[tuple[float, float]]] = {}
for name, r in summary.items():
    if name.endswith("_steps") or not r["finished"]:
        continue
    kind, mbar = name.rsplit("_", 1)
    kinds.setdefault(kind, []).append((float(mbar.removesuffix("mbar")), r["flux"]))
for kind, pts in sorted(kinds.items()):
    p = np.array(sorted(pts))
    ax.plot(p[:, 0], p[:, 1] * 1e3, "o-", label=kind)
ax.set_xlabel("TMP (mbar)")
ax.set_ylabel("flux (mm/s)")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(out / "tmp_flux.png", dpi=120)
print(
    json.dumps(
        {
            k: {q: v[q] for q in ("flux", "solid_fraction", "cake_resistance", "time", "finished")}
            for k, v in summary.items()
        },
        indent=1,
    )
)
