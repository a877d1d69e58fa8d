"""Study 4's pressure steps against their constant-pressure controls, from copies of the
run files (the steps file of each cake and, where it exists, the same cake held at its
starting pressure for the same 100 ms):

    python report_steps.py OUT_DIR LABEL=STEPS.h5[,HOLD.h5] [...]

For every run: the TMP set point and the flux (superficial velocity u_s) over time, and
the cake resistance R_C = Δp/(η u_s) − R_M (SPEC §8; Δp the window-averaged pressure
drop, η of the case's water at 20 °C, R_M = 2.4e9 1/m; undefined while a gel cake's
rebound turns the flux through zero, so it is not plotted); in ``OUT_DIR/steps.json`` per
label
R_C and the attached count at the start (the first window after 1 ms, once the pressure
drop's 1 ms window is within the stage), at the end of the steps and at the end of the
control, so that what the steps changed is read against what the same time at constant
pressure changes. ``OUT_DIR/steps.png``: one panel per label.
"""

import json
import sys
from pathlib import Path

import numpy as np

import colloidem as cd

R_M = 2.4e9
ETA = cd.Water(celsius=20, millimolar=100).viscosity


def series(path: str) -> dict[str, np.ndarray]:
    """The stage's series from its first window wholly inside it (1 ms)."""
    p = cd.open(path).protocol
    t = np.asarray(p["time"])
    t = t - t[0] + (t[1] - t[0])
    keep = t >= 1e-3
    dp, u = np.asarray(p["pressure_drop"]), np.asarray(p["superficial_velocity"])
    return {
        "time": t[keep],
        "setpoint": np.asarray(p["pressure_setpoint"])[keep],
        "flux": u[keep],
        "resistance": (dp / (ETA * u) - R_M)[keep],
        "attached": np.asarray(p["n_attached"])[keep],
    }


out = Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)
plt = cd.plots._plt()
runs = [a.split("=", 1) for a in sys.argv[2:]]
fig, axes = plt.subplots(1, len(runs), figsize=(4.2 * len(runs), 3.6), squeeze=False)
summary = {}
for ax, (label, files) in zip(axes[0], runs, strict=True):
    steps_file, *hold = files.split(",")
    s = series(steps_file)
    entry = {
        "resistance_start": float(s["resistance"][0]),
        "resistance_end": float(s["resistance"][-1]),
        "attached_start": int(s["attached"][0]),
        "attached_end": int(s["attached"][-1]),
        "tmp_start": float(s["setpoint"][0]),
        "tmp_end": float(s["setpoint"][-1]),
    }
    ax.plot(s["time"] * 1e3, s["flux"] * 1e3, label="steps")
    if hold:
        c = series(hold[0])
        entry["hold_resistance_start"] = float(c["resistance"][0])
        entry["hold_resistance_end"] = float(c["resistance"][-1])
        entry["hold_attached_end"] = int(c["attached"][-1])
        ax.plot(c["time"] * 1e3, c["flux"] * 1e3, "--", label="held at the start TMP")
    summary[label] = entry
    ax.set_title(label, fontsize=9)
    ax.set_xlabel("time in the steps (ms)")
    ax.set_ylabel("flux (mm/s)")
    tmp = ax.twinx()
    tmp.plot(s["time"] * 1e3, s["setpoint"] / 100.0, ":", color="grey")
    tmp.set_ylabel("TMP set point (mbar)", color="grey")
    ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "steps.png", dpi=120)
(out / "steps.json").write_text(json.dumps(summary, indent=1))
print(json.dumps(summary, indent=1))
