"""The command line and the temperature case script, run as a user runs them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT)


def test_cli_profile_table_and_plot(tmp_path: Path) -> None:
    png = tmp_path / "p.png"
    r = run(
        "-m",
        "colloidem.cli",
        "profile",
        "--particle",
        "aps",
        "--wall",
        "pdms",
        "--salt-mM",
        "50",
        "--celsius",
        "20",
        "80",
        "--plot",
        str(png),
    )
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stdout.splitlines() if ln.strip().startswith(("20", "80"))]
    assert len(lines) == 2
    assert png.stat().st_size > 10_000


def test_cli_profile_over_a_patchy_or_rough_wall() -> None:
    """``--patches`` and ``--asperities`` give the barrier over placements; opposite-sign
    patches leave the mean barrier below the uniform wall's (1102 kT); bad use names the
    option."""
    common = ["-m", "colloidem.cli", "profile", "--particle", "cps", "--wall", "pa"]
    r = run(*common, "--salt-mM", "10", "--patches", "20e-9", "0.1", "-0.03", "--json")
    assert r.returncode == 0, r.stderr
    (row,) = json.loads(r.stdout)
    assert 0 < row["barrier_kT_mean"] < 1000 and row["barrier_kT_sd"] > 0
    r = run(*common, "--salt-mM", "10", "--asperities", "20e-9", "2e13", "--placements", "4")
    assert r.returncode == 0, r.stderr
    assert "no barrier" in r.stdout and "4 placements" in r.stdout
    r = run(*common[:5], "--other", "pa", "--salt-mM", "10", "--patches", "2e-8", "0.1", "0")
    assert r.returncode == 2 and "give --wall" in r.stderr


def test_cli_json_and_h5(tmp_path: Path) -> None:
    r = run(
        "-m",
        "colloidem.cli",
        "profile",
        "--particle",
        "cps",
        "--other",
        "cps",
        "--salt-mM",
        "10",
        "--celsius",
        "20",
        "--json",
        "--h5",
        str(tmp_path / "cps.h5"),
    )
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert rows[0]["celsius"] == 20 and rows[0]["salt_mM"] == 10
    assert (tmp_path / "cps_20C_10mM.h5").exists()


def test_cli_bad_input_is_a_clear_error() -> None:
    r = run(
        "-m",
        "colloidem.cli",
        "profile",
        "--particle",
        "teflon",
        "--wall",
        "pdms",
        "--salt-mM",
        "50",
    )
    assert r.returncode == 2
    assert "unknown material" in r.stderr and "Traceback" not in r.stderr


def test_cli_unreadable_files_are_a_clear_error(tmp_path: Path, small_run: Any) -> None:
    """A garbage, truncated or directory "run file", and a frame past the last, gave
    tracebacks; now each is one line naming the file and the fault, exit status 2."""
    from colloidem.cli import main

    good = small_run(1e-7, 5e-8)
    (tmp_path / "garbage.h5").write_bytes(b"not hdf5 at all" * 100)
    (tmp_path / "trunc.h5").write_bytes(good.read_bytes()[:5000])
    t = str(tmp_path)
    cases = {
        ("info", f"{t}/garbage.h5"): "no HDF5 signature",
        ("info", f"{t}/trunc.h5"): "truncated or damaged",
        ("info", t): "is a directory",
        (
            "plot",
            str(good),
            "coordination",
            "--frame",
            "999",
            "--out",
            f"{t}/c.png",
        ): "frame = 999 is out of range",
    }
    for argv, wanted in cases.items():
        r = run("-m", "colloidem.cli", *argv)
        assert r.returncode == 2, (argv, r.stderr)
        assert wanted in r.stderr and "Traceback" not in r.stderr, (argv, r.stderr)
    assert main(["info", str(good)]) == 0


@pytest.fixture(scope="module")
def temperature_case(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, Path]:
    out = tmp_path_factory.mktemp("temperature")
    r = run("cases/temperature_profiles.py", "--quick", "--out", str(out))
    assert r.returncode == 0, r.stderr
    return r.stdout, out


def test_temperature_case_outputs(temperature_case: tuple[str, Path]) -> None:
    stdout, out = temperature_case
    assert (out / "profiles.png").stat().st_size > 20_000
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"APS-PDMS", "CPS-PA"}
    for pair in summary.values():
        assert set(pair) == {"pp", "pw"}
        assert "barrier_kT" in pair["pw"]
    assert "barrier kT" in stdout
