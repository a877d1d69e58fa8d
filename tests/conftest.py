from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from small import small_sim

import colloidem as cd


@pytest.fixture
def water20() -> cd.Water:
    return cd.Water(celsius=20, salt_molar=0.1)


@pytest.fixture
def small_run(tmp_path: Path) -> Callable[[float, float], Path]:
    """Writes a run file of five spheres in a periodic 20 µm box, run to ``until`` (s)
    with a frame every ``every`` (s); returns its path (``tmp_path/good.h5``)."""

    def write(until: float, every: float) -> Path:
        good = tmp_path / "good.h5"
        small_sim().run(until=until, output=cd.Output(good, every=every))
        return good

    return write
