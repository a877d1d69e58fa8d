from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

import colloidem as cd


@pytest.fixture
def water20() -> cd.Water:
    return cd.Water(celsius=20, salt_molar=0.1)


@pytest.fixture
def small_run(tmp_path: Path) -> Callable[[float, float], Path]:
    """Writes a run file of five spheres in a periodic 20 µm box, run to ``until`` (s)
    with a frame every ``every`` (s); returns its path (``tmp_path/good.h5``)."""

    def write(until: float, every: float) -> Path:
        sim = cd.Simulation(
            medium=cd.Water(celsius=20, millimolar=100),
            species=[cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))],
            domain=cd.Domain((0, 0, 0), (2e-5, 2e-5, 2e-5), (True, True, True)),
            dt=1e-9,
        )
        sim.insert_random("ps", (0, 0, 0), (2e-5, 2e-5, 2e-5), count=5)
        good = tmp_path / "good.h5"
        sim.run(until=until, output=cd.Output(good, every=every))
        return good

    return write
