"""A run as one plan executed in Rust (``colloidem_run::Plan``): the same trajectory and
protocol table as the Python protocols, from a dict or from the committed TOML file,
stopped mid-backwash and continued from its run file bit for bit; the CLI; bad plans."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_resume import assert_same_rows, assert_same_state, pore_sim

import colloidem as cd
from colloidem.protocols import Protocol

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "crates" / "run" / "examples" / "filtration_backwash.toml"


def protocol() -> Protocol:
    wash = cd.Backwash([(0, 0), (2e-4, 30e-3), (5e-4, 30e-3), (6e-4, 60e-3)], every=1e-4)
    filt = cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=0.8e-3, every=1e-4)
    return filt + wash


def output(path: Path) -> cd.Output:
    return cd.Output(path, every=4e-4, checkpoint_every=2e-4)


def without_nulls(v: Any) -> Any:
    """The plan as TOML keeps it (TOML has no null)."""
    if isinstance(v, dict):
        return {k: without_nulls(x) for k, x in v.items() if x is not None}
    if isinstance(v, list):
        return [without_nulls(x) for x in v]
    return v


def end_state(path: Path) -> cd.Simulation:
    return cd.Simulation.from_checkpoint(path)


@pytest.fixture(scope="module")
def python_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[cd.Simulation, Path]:
    path = tmp_path_factory.mktemp("plan") / "python.h5"
    sim = pore_sim()
    sim.run(protocol(), output=output(path))
    return sim, path


def test_the_committed_toml_is_the_python_builders_plan(tmp_path: Path) -> None:
    """The example plan in the repository is what ``cd.plan.build`` makes of the case
    today (so the Rust example runs the Python case), both read through the Rust schema
    (which fills its defaults): a change to the builders or the schema that alters it
    fails here; ``cd.plan.write`` remakes the file."""
    built = cd.plan.build(pore_sim(), protocol(), output(Path("filtration_backwash.h5")))
    cd.plan.write(tmp_path / "built.json", built)
    committed = cd.plan.read(EXAMPLE)
    assert without_nulls(cd.plan.read(tmp_path / "built.json")) == without_nulls(committed)


def test_a_plan_runs_the_python_protocols_bit_for_bit(
    python_run: tuple[cd.Simulation, Path], tmp_path: Path
) -> None:
    """Filtration (the feed as a flux, the outlet, the window means) then a stepped
    backwash (the attached set kept, the flow reversed) run by Rust from the plan reach
    the state and the protocol table of the Python protocols bit for bit. Checked to fail:
    with the Rust feed placing particles uniformly (``along`` dropped) the positions part
    at the first delivery."""
    sim, path = python_run
    plan = cd.plan.build(pore_sim(), protocol(), output(tmp_path / "rust.h5"))
    assert cd.plan.run(plan) == "finished"
    rust = end_state(tmp_path / "rust.h5")
    assert_same_state(rust, sim)
    assert_same_rows(tmp_path / "rust.h5", path)
    assert len(sim) > 0  # the backwash kept an attached set: a non-trivial end state
    run = cd.open(tmp_path / "rust.h5")
    assert run.finished is True
    assert list(run.protocol_stages["start"]) == [0.0, pytest.approx(0.8e-3)]
    assert run.run["geometry"]["name"] == "single_pore"  # the readers see the geometry
    assert "finished" in run.info()
    # the same from the TOML file, through the command line
    toml = cd.plan.read(EXAMPLE)
    toml["output"]["path"] = str(tmp_path / "toml.h5")
    cd.plan.write(tmp_path / "case.toml", toml)
    done = subprocess.run(
        [sys.executable, "-m", "colloidem.cli", "run", str(tmp_path / "case.toml")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "finished" in done.stdout
    assert_same_state(end_state(tmp_path / "toml.h5"), sim)


def test_a_plan_stopped_mid_backwash_continues_bit_for_bit(
    python_run: tuple[cd.Simulation, Path], tmp_path: Path
) -> None:
    """Stopped 0.25 ms into the backwash (between its records, after its start deleted
    the loose particles) and continued from the run file: the stage, its state (attached
    count at the start, window sums) and the cadence come back from the checkpoint."""
    sim, path = python_run
    plan = cd.plan.build(pore_sim(), protocol(), output(tmp_path / "part.h5"))
    assert cd.plan.run(plan, stop_at=1.05e-3) == "stopped"
    stopped = cd.open(tmp_path / "part.h5")
    assert stopped.finished is False and stopped.checkpoint_time == pytest.approx(1.05e-3)
    with pytest.raises(ValueError, match="exists"):
        cd.plan.run(plan)
    other = json.loads(json.dumps(plan))
    other["stages"][1]["every"] = 2e-4
    with pytest.raises(ValueError, match="different plan"):
        cd.plan.run(other, resume=True)
    assert cd.plan.run(plan, resume=True) == "finished"
    assert_same_state(end_state(tmp_path / "part.h5"), sim)
    assert_same_rows(tmp_path / "part.h5", path)
    assert cd.plan.run(plan, resume=True) == "finished"  # a finished run: nothing to do
    assert len(cd.open(tmp_path / "part.h5").protocol["time"]) == len(
        cd.open(path).protocol["time"]
    )


def test_bad_plans_name_the_field(tmp_path: Path) -> None:
    plan = cd.plan.build(pore_sim(), protocol(), output(tmp_path / "x.h5"))
    bad = json.loads(json.dumps(plan))
    bad["stages"][0]["feed_fraction"] = 0.7
    with pytest.raises(ValueError, match=r"filtration.feed_fraction.*0 to 0.5"):
        cd.plan.run(bad)
    bad = json.loads(json.dumps(plan))
    bad["stages"][1]["kind"] = "rinse"
    with pytest.raises(ValueError, match="stages"):
        cd.plan.run(bad)
    bad = json.loads(json.dumps(plan))
    bad["geometry"]["flow_axis"] = 3
    with pytest.raises(ValueError, match="geometry.flow_axis"):
        cd.plan.run(bad)
    bad = json.loads(json.dumps(plan))
    bad["stages"][0]["species"] = "pa"
    with pytest.raises(ValueError, match="filtration.species"):
        cd.plan.run(bad)
    assert not (tmp_path / "x.h5").exists() or cd.open(tmp_path / "x.h5").finished is False
    with pytest.raises(ValueError, match="Rust stage"):
        cd.plan.build(pore_sim(), Protocol(), output(tmp_path / "y.h5"))
    (tmp_path / "z.toml").write_text("[config\n")
    with pytest.raises(ValueError, match="plan"):
        cd.plan.read(tmp_path / "z.toml")
    np.testing.assert_equal(cd.plan.read(EXAMPLE)["geometry"]["flow_axis"], 0)


def test_a_backwash_from_a_saved_clog_runs_from_its_plan(tmp_path: Path) -> None:
    """A plan that starts from a run file's checkpoint with the adhesion replaced (study
    2's backwash of a clog with scaled interactions) reaches the state and records of the
    Python run of the same backwash, bit for bit; the plan names the checkpoint and the
    replacement. Checked to fail with the stored interactions kept (the replacement
    dropped): the attached set then differs."""
    clog = tmp_path / "clog.h5"
    cd.Simulation.run(
        pore_sim(),
        cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=0.8e-3, every=1e-4),
        output=cd.Output(clog, every=4e-4),
    )
    weak = cd.DLVO(closest_approach=0.4e-9, hamaker_pp=1.4e-20, hamaker_pw=0.7e-20)

    def restored() -> cd.Simulation:
        return cd.Simulation.from_checkpoint(clog, interactions=weak)

    def wash() -> cd.Backwash:
        return cd.Backwash([(0, 0), (2e-4, 30e-3), (5e-4, 60e-3)], every=1e-4)

    py = restored()
    py.run(wash(), output=cd.Output(tmp_path / "py.h5", every=2e-4))
    plan = cd.plan.build(restored(), wash(), cd.Output(tmp_path / "rs.h5", every=2e-4))
    assert plan["start"]["checkpoint"] == str(clog) and "config" not in plan
    assert plan["start"]["interactions"]["hamaker_pw"] == 0.7e-20
    cd.plan.write(tmp_path / "wash.toml", plan)
    assert cd.plan.run(tmp_path / "wash.toml") == "finished"
    assert_same_state(end_state(tmp_path / "rs.h5"), py)
    assert_same_rows(tmp_path / "rs.h5", tmp_path / "py.h5")
    moved = restored()
    moved.step(10)
    with pytest.raises(ValueError, match="stepped since its restart"):
        cd.plan.build(moved, wash(), cd.Output(tmp_path / "x.h5", every=2e-4))
