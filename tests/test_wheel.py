"""The wheel: ``maturin build --release`` → installs and imports in a fresh venv, links no
system HDF5, and writes an HDF5 file there."""

from __future__ import annotations

import shutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("maturin") is None, reason="maturin not installed")
def test_wheel_installs_in_fresh_venv(tmp_path: Path) -> None:
    dist = tmp_path / "dist"
    subprocess.run(
        ["maturin", "build", "--release", "--quiet", "-o", str(dist)],
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    (wheel,) = dist.glob("colloidem-*.whl")
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    # numpy is the one import-time dependency; h5py/matplotlib are only needed for reading/plots
    subprocess.run(
        [py, "-m", "pip", "install", "-q", "--no-deps", str(wheel), "numpy"],
        check=True,
        capture_output=True,
    )
    script = (
        "import colloidem as cd, colloidem._core as c, sys;"
        "p = cd.profile('aps', 'pdms', cd.Water(celsius=20, salt_molar=0.1), radius=2e-6,"
        " points=100); p.save(sys.argv[1]); print(c.__file__)"
    )
    out = tmp_path / "x.h5"
    r = subprocess.run(
        [py, "-c", script, str(out)], check=True, capture_output=True, text=True, cwd=tmp_path
    )
    so = r.stdout.strip()
    assert out.stat().st_size > 0
    ldd = subprocess.run(["ldd", so], capture_output=True, text=True).stdout
    assert "hdf5" not in ldd, ldd
    assert sys.executable != str(py)
