"""A test case for the sweep machinery: y = x², after sleeping ``sleep`` seconds, and
failing on its first ``fail_times`` attempts per point (attempts are counted in files
``OUT/.attempts/x=<x>``, beside the sweep's points: the sweep runs a point in
``OUT/.partial/<point>.<random>/``)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import h5py

import colloidem as cd

PARAMETERS = {
    "x": cd.sweep.Parameter(1.0, "1", "the input", valid=(-100.0, 100.0)),
    "sleep": cd.sweep.Parameter(0.0, "s", "how long a run takes", valid=(0.0, 60.0)),
    "fail_times": cd.sweep.Parameter(0, "1", "attempts that fail", valid=(0, 5), integer=True),
}
METRICS = ["y"]


def run(
    out: Path, quick: bool = False, *, x: float, sleep: float, fail_times: int
) -> dict[str, Any]:
    attempts = out.parent.parent / ".attempts" / f"x={x!r}"
    attempts.parent.mkdir(parents=True, exist_ok=True)
    with attempts.open("a") as f:
        f.write(f"{out.name}\n")
    if len(attempts.read_text().splitlines()) <= fail_times:
        raise RuntimeError(f"planned failure at x = {x}")
    (out / "started").touch()  # lets a test see when this attempt began sleeping
    time.sleep(sleep)
    summary = {"y": x * x, "nested": {"sign": [1 if x >= 0 else -1, x]}, "quick": quick}
    with h5py.File(out / "result.h5", "w") as f:
        f.create_dataset("config", data=json.dumps({"x": x, "sleep": sleep}))
    (out / "summary.json").write_text(json.dumps(summary))
    return summary
