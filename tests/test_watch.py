"""A running simulation can be watched: its file opens (``cd.open``, ``colloidem info``)
while another process writes it, and shows the frames written so far (read from a copy
taken between two writes, :func:`colloidem.results.readable`). Checked to fail with the
file opened directly: HDF5's lock refuses it ("unable to lock file"); opened without the
lock, a read racing a write raised KeyError, and once aborted the reader."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import colloidem as cd

WRITER = """
import numpy as np, colloidem as cd
sim = cd.Simulation(
    medium=cd.Water(celsius=20, salt_molar=0.1),
    species=[cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))],
    domain=cd.Domain((0, 0, 0), (60e-6, 60e-6, 60e-6), (True, True, True)),
    dt=2e-9, seed=1,
)
sim.insert_random("ps", (0, 0, 0), (60e-6, 60e-6, 60e-6), count=200)
sim.run(until=1.0, output=cd.Output({path!r}, every=3e-4))
"""


def test_a_file_opens_while_a_simulation_writes_it(tmp_path: Path) -> None:
    path = tmp_path / "live.h5"
    writer = subprocess.Popen([sys.executable, "-c", WRITER.format(path=str(path))])
    try:
        seen: list[int] = []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(seen) < 3:
            time.sleep(0.5)
            assert writer.poll() is None, "the writer stopped"
            if not path.exists():
                continue
            run = cd.open(path)
            if run.frame_names and (not seen or len(run.frame_names) > seen[-1]):
                seen.append(len(run.frame_names))  # the file grows as it is watched
                assert run.frame(-1)["position"].shape == (200, 3)
        assert len(seen) == 3 and seen[-1] > seen[0], seen
        info = subprocess.run(
            [sys.executable, "-m", "colloidem.cli", "info", str(path)],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert info.returncode == 0, info.stderr
        assert "frames:" in info.stdout
    finally:
        writer.kill()
        writer.wait()
