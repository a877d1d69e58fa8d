"""Sweep machinery without a cluster: parameters and units, grids, point names, the case
convention (run_case, case_main), the table, and bad input rejected before submission."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import h5py
import pytest

import colloidem as cd
from colloidem.sweep.units import convert

ROOT = Path(__file__).resolve().parents[1]
TEMPERATURE = ROOT / "cases" / "temperature_profiles.py"
SLEEPY = ROOT / "tests" / "sweep_sleepy_case.py"
# A port nothing listens on: if validation let a bad grid through, connecting would fail
# with an OSError, not the ValueError the tests expect.
NOWHERE = "tcp://127.0.0.1:9"


def test_unit_conversions_against_hand_values() -> None:
    # Exact factors (0.01 M = 10 mM; 4.5 mm/s = 4.5e-3 m/s; 50 mbar = 5 kPa) and the
    # kelvin offset; rel 1e-12 allows the rounding of one multiply and one add.
    assert convert(0.01, "M", "mM") == pytest.approx(10.0, rel=1e-12)
    assert convert(293.15, "K", "degC") == pytest.approx(20.0, rel=1e-12)
    assert convert(80.0, "°C", "K") == pytest.approx(353.15, rel=1e-12)
    assert convert(4.5, "mm/s", "m/s") == pytest.approx(4.5e-3, rel=1e-12)
    assert convert(50.0, "mbar", "kPa") == pytest.approx(5.0, rel=1e-12)
    assert convert(25.0, "mJ/m2", "J/m^2") == pytest.approx(0.025, rel=1e-12)
    assert convert(0.4, "nm", "µm") == pytest.approx(4e-4, rel=1e-12)
    with pytest.raises(ValueError, match="is a concentration, not a temperature"):
        convert(1.0, "mM", "K")


def test_parameter_values_with_units_and_ranges() -> None:
    p = cd.sweep.Parameter(50.0, "mM", "salt", valid=(0.01, 1000.0))
    assert p.value("salt_mM", "0.01M") == pytest.approx(10.0, rel=1e-12)
    assert p.value("salt_mM", " 20 mM ") == 20.0
    assert p.value("salt_mM", 7) == 7.0
    with pytest.raises(ValueError, match=r"salt_mM = 2000 mM is out of range: .*0.01 to 1000 mM"):
        p.value("salt_mM", "2M")
    with pytest.raises(ValueError, match=r"unknown unit 'kg' \(salt_mM is in mM"):
        p.value("salt_mM", "1kg")
    with pytest.raises(ValueError, match="is not a number"):
        p.value("salt_mM", "ten")
    with pytest.raises(ValueError, match="is not a number"):
        p.value("salt_mM", True)
    with pytest.raises(ValueError, match="out of range"):
        p.value("salt_mM", float("nan"))
    n = cd.sweep.Parameter(0, "1", valid=(0, 2), integer=True)
    assert n.value("state", "2") == 2 and isinstance(n.value("state", 2.0), int)
    with pytest.raises(ValueError, match="is not an integer"):
        n.value("state", 1.5)
    with pytest.raises(ValueError, match="unknown unit"):
        cd.sweep.Parameter(1.0, "furlong")
    with pytest.raises(ValueError, match="out of range"):
        cd.sweep.Parameter(5.0, "mM", valid=(0.0, 1.0))


def test_grid_is_a_cartesian_product_with_exact_names() -> None:
    case = cd.sweep.load_case(TEMPERATURE)
    points = cd.sweep.expand_grid(
        {"celsius": ["20", "353.15K"], "salt_aps_pdms": [10, "0.05M", "10mM"]},
        case.parameters,
        case.name,
    )
    # 2 × 3 values, of which 10 and 10 mM are one point: 2 × 2, last key fastest.
    assert [p["celsius"] for p in points] == pytest.approx([20, 20, 80, 80], rel=1e-12)
    assert [p["salt_aps_pdms"] for p in points] == pytest.approx([10, 50, 10, 50], rel=1e-12)
    names = [cd.sweep.point_name(p, ["celsius", "salt_aps_pdms"]) for p in points]
    assert names[0] == "celsius=20_salt_aps_pdms=10"
    assert len(set(names)) == 4
    # Names read back exactly: two values 1 ulp apart get two names.
    assert cd.sweep.point_name({"x": 0.1}, ["x"]) != cd.sweep.point_name({"x": 0.1 + 2**-56}, ["x"])
    assert cd.sweep.parse_grid(["salt_mM=10, 50", "celsius=20"]) == {
        "salt_mM": ["10", "50"],
        "celsius": ["20"],
    }
    assert cd.sweep.parse_grid(["celsius="]) == {"celsius": []}
    for bad, msg in [
        (["celsius"], "write NAME=V1,V2"),
        (["celsius=20,,80"], "empty value"),
        (["celsius=20", "celsius=80"], "given twice"),
    ]:
        with pytest.raises(ValueError, match=msg):
            cd.sweep.parse_grid(bad)


def test_flatten_nested_summaries() -> None:
    assert cd.sweep.flatten({"a": {"b": [1, {"c": 2}], "d": None}, "e": "x"}) == {
        "a.b[0]": 1,
        "a.b[1].c": 2,
        "a.d": None,
        "e": "x",
    }


def test_run_case_writes_the_record(tmp_path: Path) -> None:
    summary = cd.sweep.run_case(SLEEPY, tmp_path / "p", params={"x": "3"})
    assert summary["y"] == 9.0
    config, stored = cd.sweep.read_record(tmp_path / "p")
    assert config == {
        "case": "sweep_sleepy_case",
        "parameters": {"x": 3.0, "sleep": 0.0, "fail_times": 0},
        "quick": False,
    }
    assert stored == summary == json.loads((tmp_path / "p" / "summary.json").read_text())
    with h5py.File(tmp_path / "p" / cd.sweep.POINT_FILE) as f:
        assert json.loads(f["summary"][()].decode()) == summary
        assert len(f.attrs["case_sha256"]) == 64
    table = cd.sweep.collect(tmp_path)
    assert list(table["point"]) == ["p"]
    assert table.attrs["parameters"] == ["x", "sleep", "fail_times"]
    # The summary's own "quick" collides with the quick column: it is kept, prefixed.
    assert table.loc[0, "summary.quick"] == False  # noqa: E712 - numpy bool
    assert table.loc[0, "nested.sign[1]"] == 3.0


def test_case_convention_is_checked(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text(
        "import colloidem as cd\n"
        "PARAMETERS = {'a': cd.sweep.Parameter(1.0, 'm')}\n"
        "def run(out, quick=False, *, b):\n    return {}\n"
    )
    with pytest.raises(ValueError, match="does not take its PARAMETERS"):
        cd.sweep.load_case(bad)
    bad.write_text("def run(out, quick=False):\n    return {}\n")
    with pytest.raises(ValueError, match="must define PARAMETERS"):
        cd.sweep.load_case(bad)
    with pytest.raises(ValueError, match="no such Python file"):
        cd.sweep.load_case(tmp_path / "missing.py")


@pytest.mark.parametrize(
    "grid, message",
    [
        ({"salt": [10]}, r"unknown parameter 'salt' for case temperature_profiles: valid are "),
        ({"celsius": []}, r"grid celsius has no values: .*degC, valid is a number from 0 to 100"),
        ({"celsius": ["20", "3mM"]}, r"celsius = '3mM': unit 'mM' is a concentration"),
        ({"celsius": ["hot"]}, r"celsius = 'hot' is not a number: valid is a number from 0 to"),
        ({"salt_cps_pa": ["0.01mM", "5M"]}, r"salt_cps_pa = 5000 mM is out of range"),
        ({}, r"the grid of case temperature_profiles is empty"),
    ],
)
def test_bad_grid_fails_before_submission(tmp_path: Path, grid: dict, message: str) -> None:
    out = tmp_path / "sweep"
    with pytest.raises(ValueError, match=message):
        cd.sweep.run_sweep(TEMPERATURE, out, grid=grid, scheduler=NOWHERE, progress=False)
    assert not out.exists()


def test_bad_points_and_options_fail_before_submission(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    for kwargs, message in [
        ({"points": []}, "point list of case sweep_sleepy_case is empty"),
        ({"points": [{"x": 1}, {"y": 2}]}, "unknown parameter 'y'"),
        ({"grid": {"x": [1]}, "points": [{"x": 1}]}, "either grid= .* or points="),
        ({"grid": {"x": [1]}, "workers": 2}, "workers applies to the local cluster only"),
        ({"grid": {"x": [1]}, "retries": -1}, "retries = -1 is out of range"),
    ]:
        with pytest.raises(ValueError, match=message):
            cd.sweep.run_sweep(SLEEPY, out, scheduler=NOWHERE, progress=False, **kwargs)
    assert not out.exists()
    # A folder in the way of a point that is not a finished record of it is never reused.
    (out / "x=1").mkdir(parents=True)
    with pytest.raises(ValueError, match="exists but is not a finished point"):
        cd.sweep.run_sweep(SLEEPY, out, grid={"x": [1]}, scheduler=NOWHERE, progress=False)
    cd.sweep.run_case(SLEEPY, out / "x=2", quick=True, params={"x": 2})
    with pytest.raises(ValueError, match="holds a different run"):
        cd.sweep.run_sweep(SLEEPY, out, grid={"x": [2]}, scheduler=NOWHERE, progress=False)


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "colloidem.cli", *args], capture_output=True, text=True, cwd=ROOT
    )


def test_cli_sweep_bad_grid_exits_2_with_the_parameter(tmp_path: Path) -> None:
    out = tmp_path / "s"
    common = ["sweep", str(TEMPERATURE), "--scheduler", NOWHERE, "--out", str(out)]
    for grid, message in [
        ("salt_mM=10,50", "unknown parameter 'salt_mM'"),
        ("celsius=", "grid celsius has no values: give at least one (degC, valid is a number"),
        ("celsius=20,1kg", "celsius = '1kg': unknown unit 'kg' (celsius is in degC"),
        ("celsius=120", "celsius = 120 degC is out of range: valid is a number from 0 to 100"),
    ]:
        r = _cli(*common, "--grid", grid)
        assert r.returncode == 2, r.stderr
        assert message in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_case_script_command_line(tmp_path: Path) -> None:
    r = subprocess.run(
        [
            sys.executable,
            str(TEMPERATURE),
            "--quick",
            "--out",
            str(tmp_path),
            "--set",
            "celsius=80",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    config, summary = cd.sweep.read_record(tmp_path)
    assert config["parameters"]["celsius"] == 80.0 and config["quick"] is True
    with h5py.File(tmp_path / "profiles.h5") as f:
        assert json.loads(f["config"][()].decode())["parameters"] == config["parameters"]
        assert f["APS-PDMS/pw/distance"].shape == (800,)
    r = subprocess.run(
        [sys.executable, str(TEMPERATURE), "--set", "celsius=300degF"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "unknown unit 'degF'" in r.stderr and "Traceback" not in r.stderr
