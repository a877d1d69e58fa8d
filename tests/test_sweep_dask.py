"""Sweeps on a real dask.distributed LocalCluster (2 worker processes): the temperature
case against the same points run serially, a worker killed mid-sweep, retries, resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest

import colloidem as cd

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[1]
TEMPERATURE = ROOT / "cases" / "temperature_profiles.py"
SLEEPY = ROOT / "tests" / "sweep_sleepy_case.py"


def _cluster() -> distributed.LocalCluster:
    return distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    )


@pytest.fixture(scope="module")
def client() -> Iterator[distributed.Client]:
    with _cluster() as cluster, distributed.Client(cluster) as c:
        yield c


def _executing(dask_worker: distributed.Worker) -> list[str]:
    """Keys of the tasks a worker is executing (run on the worker by Client.run)."""
    return [str(ts.key) for ts in dask_worker.state.executing]


def _fresh_partial(out: Path, name: str) -> bool:
    """Whether an attempt at point ``name`` began its sleep within 0.4 s (so more than
    1 s of its 1.5 s is left) and has not written its results. The attempt's ``started``
    marker is read, not its folder's time, which writing the results also changes."""
    for p in (out / ".partial").glob(f"{name}.*"):
        try:
            begun = (p / "started").stat().st_mtime
            if time.time() - begun < 0.4 and not (p / "summary.json").exists():
                return True
        except FileNotFoundError:  # not begun yet, or renamed into place meanwhile
            pass
    return False


def _files(folder: Path) -> dict[str, tuple[int, int]]:
    """(inode, mtime ns) of every file under ``folder``: a rewrite changes one of them."""
    return {
        str(p.relative_to(folder)): (p.stat().st_ino, p.stat().st_mtime_ns)
        for p in folder.rglob("*")
        if p.is_file()
    }


def test_temperature_sweep_equals_serial_runs(
    client: distributed.Client, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grid = {"celsius": [20, "80degC"], "salt_aps_pdms": ["0.01M", 50]}
    report = cd.sweep.run_sweep(
        TEMPERATURE, tmp_path / "sweep", grid=grid, quick=True, scheduler=client
    )
    assert sorted(report.ran) == sorted(report.points) and len(report.points) == 4
    assert "[4/4]" in capsys.readouterr().err

    serial = tmp_path / "serial"
    for name, params in report.points.items():
        cd.sweep.run_case(TEMPERATURE, serial / name, quick=True, params=params)
    expected = cd.sweep.collect(serial)
    # Exact: the same code on the same inputs is bit-identical (SPEC determinism).
    pd.testing.assert_frame_equal(report.table, expected)
    assert list(report.table["celsius"]) == [20.0, 20.0, 80.0, 80.0]
    assert list(report.table["salt_aps_pdms"]) == [10.0, 50.0, 10.0, 50.0]
    # The study's direction (SPEC §9.3): the CPS–PA barrier falls from 20 to 80 °C (where
    # it vanishes: no barrier is a missing value, a height of 0)
    cps = report.table.groupby("celsius")["CPS-PA.pw.barrier_kT"].mean().fillna(0.0)
    assert cps[80.0] < cps[20.0] and cps[20.0] > 100
    plots = cd.sweep.plot_sweep(report.table, tmp_path / "plots", report.case.metrics)
    assert [p.name for p in plots] == ["vs_celsius.png", "vs_salt_aps_pdms.png"]
    assert all(p.stat().st_size > 20_000 for p in plots)


def test_resume_skips_finished_points(client: distributed.Client, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    first = cd.sweep.run_sweep(SLEEPY, out, grid={"x": [1, 2]}, scheduler=client, progress=False)
    assert sorted(first.ran) == ["x=1", "x=2"]
    before = _files(out)
    second = cd.sweep.run_sweep(
        SLEEPY, out, grid={"x": [1, 2, 3, 4]}, scheduler=client, progress=False
    )
    assert sorted(second.skipped) == ["x=1", "x=2"] and sorted(second.ran) == ["x=3", "x=4"]
    after = _files(out)
    assert {k: after[k] for k in before} == before
    assert list(second.table["y"]) == [1.0, 4.0, 9.0, 16.0]
    # Also found by their /config when the grid names more parameters (sleep = 0 is the
    # default, so x=4_sleep=0 is the point x=4).
    third = cd.sweep.run_sweep(
        SLEEPY, out, grid={"x": [4, 1], "sleep": [0]}, scheduler=client, progress=False
    )
    assert third.ran == [] and sorted(third.skipped) == ["x=1", "x=4"]
    assert list(third.table["y"]) == [1.0, 16.0]
    assert _files(out) == after


def test_failed_points_are_retried_and_finished_ones_kept(
    client: distributed.Client, tmp_path: Path
) -> None:
    out = tmp_path / "sweep"
    # Every point fails on its first attempt: one retry finishes them.
    ok = cd.sweep.run_sweep(
        SLEEPY,
        out,
        grid={"x": [1, 2], "fail_times": [1]},
        scheduler=client,
        retries=1,
        progress=False,
    )
    assert sorted(ok.ran) == ["x=1_fail_times=1", "x=2_fail_times=1"]
    assert len((out / ".attempts" / "x=1.0").read_text().splitlines()) == 2
    kept = _files(out / "x=1_fail_times=1")
    # Two failures per point, no retries: those points fail, the others still finish.
    with pytest.raises(cd.sweep.SweepError, match="2 of 3 points failed") as e:
        cd.sweep.run_sweep(
            SLEEPY,
            out,
            points=[
                {"x": 5, "fail_times": 2},
                {"x": 6, "fail_times": 2},
                {"x": 1, "fail_times": 1},
            ],
            scheduler=client,
            retries=0,
            progress=False,
        )
    report = e.value.report
    assert sorted(report.failed) == ["x=5_fail_times=2", "x=6_fail_times=2"]
    assert "planned failure" in report.failed["x=5_fail_times=2"]
    assert report.skipped == ["x=1_fail_times=1"]
    assert _files(out / "x=1_fail_times=1") == kept
    assert not (out / "x=5_fail_times=2").exists()


def test_killed_worker_mid_sweep(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    grid = {"x": [1, 2, 3, 4, 5, 6], "sleep": [1.5]}
    names = [f"x={x}_sleep=1.5" for x in grid["x"]]
    with _cluster() as cluster, distributed.Client(cluster) as watcher:
        result: dict[str, object] = {}

        def sweep() -> None:
            try:
                result["report"] = cd.sweep.run_sweep(
                    SLEEPY, out, grid=grid, scheduler=cluster.scheduler_address, progress=False
                )
            except BaseException as e:  # reported to the test thread below
                result["error"] = e

        thread = threading.Thread(target=sweep)
        thread.start()
        # Wait until one point is finished and another is half-way on some worker (its
        # task executing, its temporary folder made), then kill that worker's process.
        deadline = time.monotonic() + 60
        victim, running, finished = None, None, []
        while time.monotonic() < deadline and victim is None:
            finished = [n for n in names if (out / n / cd.sweep.POINT_FILE).exists()]
            executing = watcher.run(_executing)
            for worker, keys in executing.items():
                for n in names:
                    started = _fresh_partial(out, n)
                    if finished and started and any(f"-{n}-" in k for k in keys):
                        victim, running = worker, n
            time.sleep(0.05)
        assert victim is not None, "the sweep never had a finished and a running point"
        before = {n: _files(out / n) for n in finished}
        pid = watcher.run(os.getpid, workers=[victim])[victim]
        os.kill(pid, signal.SIGKILL)
        thread.join(timeout=120)
        assert not thread.is_alive()
    assert "error" not in result, result.get("error")
    report = result["report"]
    assert isinstance(report, cd.sweep.SweepReport)
    assert sorted(report.ran) == sorted(names) and not report.failed
    for n, files in before.items():
        assert _files(out / n) == files, f"{n} was rewritten"
    assert list(report.table["y"]) == [1.0, 4.0, 9.0, 16.0, 25.0, 36.0]
    assert not (out / ".partial").exists()
    # The killed point ran again on the other worker; every other point ran once.
    attempts = {p.name: len(p.read_text().splitlines()) for p in (out / ".attempts").iterdir()}
    killed = report.points[running]["x"]
    assert attempts == {f"x={float(x)!r}": 2 if x == killed else 1 for x in grid["x"]}


def test_cli_sweep_writes_points_table_and_plots(tmp_path: Path) -> None:
    out = tmp_path / "cli"
    cmd = [sys.executable, "-m", "colloidem.cli", "sweep", str(SLEEPY), "--grid", "x=1,2,3"]
    r = subprocess.run([*cmd, "--workers", "1", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "[3/3]" in r.stderr and "3 points run, 0 skipped" in r.stdout
    table = pd.read_csv(out / "table.csv")
    assert list(table["y"]) == [1.0, 4.0, 9.0]
    assert (out / "plots" / "vs_x.png").stat().st_size > 10_000
    again = subprocess.run(
        [*cmd, "--workers", "1", "--out", str(out), "--no-plots"], capture_output=True, text=True
    )
    assert again.returncode == 0 and "0 points run, 3 skipped" in again.stdout
