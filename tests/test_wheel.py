"""The wheel: ``maturin build --release`` → installs with its dependencies in a fresh venv
where neither cargo nor rustc is on the PATH, links no system HDF5, and runs the README's
example there (which writes an HDF5 file)."""

from __future__ import annotations

import os
import re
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
    # no Rust toolchain where the wheel is used: the venv's bin and the system's
    path = os.pathsep.join(
        p
        for p in [str(env_dir / "bin"), *os.environ.get("PATH", "").split(os.pathsep)]
        if p and not (Path(p) / "cargo").exists() and not (Path(p) / "rustc").exists()
    )
    env = {**os.environ, "PATH": path, "CARGO_HOME": str(tmp_path / "no-cargo")}
    env.pop("VIRTUAL_ENV", None)
    subprocess.run(
        [py, "-m", "pip", "install", "-q", str(wheel)], check=True, capture_output=True, env=env
    )
    readme = (ROOT / "README.md").read_text()
    example = re.search(r"## One example.*?```python\n(.*?)```", readme, re.S)
    assert example, "the README has no example"
    r = subprocess.run(
        [py, "-c", example.group(1)],
        check=True,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
    )
    assert "barrier" in r.stdout, r.stdout + r.stderr
    assert (tmp_path / "aps_pdms_80C.h5").stat().st_size > 0
    which = subprocess.run(
        [
            py,
            "-c",
            "import shutil, colloidem._core as c; print(shutil.which('cargo')); print(c.__file__)",
        ],
        check=True,
        capture_output=True,
        text=True,
        env=env,
    ).stdout.split()
    assert which[0] == "None", "cargo is on the PATH of the wheel's venv"
    so = which[1]
    assert str(env_dir) in so, so
    ldd = subprocess.run(["ldd", so], capture_output=True, text=True).stdout
    assert "hdf5" not in ldd, ldd
    assert sys.executable != str(py)
