"""Resumable long runs: a run stopped (or killed) part way continues from its file to the
same trajectory and the same protocol table as the run done in one go."""

from __future__ import annotations

import contextlib
import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import h5py
import numpy as np
import pytest
from small import small_sim

import colloidem as cd
from colloidem import studies

D = 5e-6
PDMS = cd.materials.get("pdms").with_(zeta=-23e-3, young=8.7e6)
ROOT = Path(__file__).resolve().parents[1]


def pore_sim() -> cd.Simulation:
    geom = cd.geometry.single_pore(
        15e-6, 30e-6, 20e-6, wall=PDMS, pitch=35e-6, upstream=30e-6, downstream=15e-6
    )
    return cd.Simulation(
        geometry=geom,
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=D, material=studies.polystyrene("aps", zeta=-37e-3))],
        interactions=cd.DLVO(closest_approach=0.4e-9, hamaker_pp=1.4e-20, hamaker_pw=1.4e-20),
        dt=2e-8,
        seed=1,
        fluid_cell=5e-6,
        coupling=cd.Coupling(every=40, smoothing_length=5e-6),
        events=cd.Events(every=200),
    )


def filtration() -> cd.Filtration:
    return cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=1.2e-3, every=1e-4)


def assert_same_state(a: cd.Simulation, b: cd.Simulation) -> None:
    """Bit for bit: the resumed run steps from the restored state exactly as the other."""
    assert a.steps == b.steps and a.time == b.time
    np.testing.assert_array_equal(a.ids, b.ids)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.velocities, b.velocities)
    np.testing.assert_array_equal(a.angular_velocities, b.angular_velocities)


def assert_same_rows(a: Path, b: Path) -> None:
    ta, tb = cd.open(a).protocol, cd.open(b).protocol
    assert sorted(ta) == sorted(tb)
    # bit for bit, the window means too: the fluid's running sums are in the checkpoint
    for key in ta:
        np.testing.assert_array_equal(ta[key], tb[key], err_msg=key)


def test_stopped_coupled_filtration_resumes_to_the_same_run(tmp_path: Path) -> None:
    whole = pore_sim()
    whole.run(filtration(), output=cd.Output(tmp_path / "whole.h5", every=3e-4))

    part = tmp_path / "part.h5"
    # stop between records, frames and checkpoints: the window's partial sums are stored
    pore_sim().run(
        filtration(),
        output=cd.Output(part, every=3e-4, checkpoint_every=2e-4),
        stop_at=0.55e-3,
    )
    stopped = cd.open(part)
    assert stopped.finished is False and stopped.checkpoint_time == pytest.approx(0.55e-3)
    assert "unfinished (resumable)" in stopped.info()
    # a restart restores the fluid attached by the protocol, and its cell and coupling
    restarted = cd.Simulation.from_checkpoint(part)
    assert restarted.fluid_cell == 5e-6
    assert restarted.coupling == cd.Coupling(every=40, smoothing_length=5e-6)
    obs = restarted.fluid_observables()
    assert obs is not None and obs["superficial_velocity"] == pytest.approx(30e-3, rel=1e-3)
    resumed = cd.Simulation.resume(part, filtration())
    assert "fluid" in resumed.config  # continued coupled, with the stored fluid
    assert_same_state(resumed, whole)
    assert_same_rows(part, tmp_path / "whole.h5")
    run = cd.open(part)
    assert run.finished is True
    assert list(run.protocol_stages["start"]) == [0.0]
    assert [p["kind"] for p in run.run["protocols"]] == ["filtration"]
    # frames continue the numbering; the one written at the stop is kept
    assert run.frame_names == [f"{k:06d}" for k in range(len(run.frame_names))]
    assert len(run.frame_names) == len(cd.open(tmp_path / "whole.h5").frame_names) + 1
    np.testing.assert_array_equal(run.frame(-1)["position"], whole.positions)
    xdmf = (tmp_path / "part.xdmf").read_text()
    assert xdmf.count('GridType="Uniform"') == len(run.frame_names)
    # the events of the two sessions are the events of the one
    np.testing.assert_array_equal(run.events()["step"], whole.events()["step"])
    # a finished run resumes to a no-op
    again = cd.Simulation.resume(part, filtration())
    assert_same_state(again, whole)
    assert len(cd.open(part).protocol["time"]) == len(run.protocol["time"])
    # its end state continues as the run's own (the last record inserted feed, whose
    # forces the next step computes): what follows from it is the same as well
    whole.run(whole.time + 1e-4)
    again.run(again.time + 1e-4)
    assert_same_state(again, whole)


def test_stopped_backwash_resumes_to_the_same_efficiencies(tmp_path: Path) -> None:
    def protocol() -> tuple[cd.Protocol, cd.Backwash]:
        wash = cd.Backwash([(0, 0), (2e-4, 30e-3), (5e-4, 30e-3), (6e-4, 60e-3)], every=1e-4)
        filt = cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=0.8e-3, every=1e-4)
        return filt + wash, wash

    whole = pore_sim()
    chain, wash_whole = protocol()
    whole.run(chain, output=cd.Output(tmp_path / "whole.h5", every=4e-4))

    part = tmp_path / "part.h5"
    chain, _ = protocol()
    # stopped in the backwash, after its start deleted the loose particles
    pore_sim().run(chain, output=cd.Output(part, every=4e-4), stop_at=1.05e-3)
    chain, wash = protocol()
    resumed = cd.Simulation.resume(part, chain)
    assert_same_state(resumed, whole)
    assert_same_rows(part, tmp_path / "whole.h5")
    assert wash.n0 == wash_whole.n0 > 0  # the initial attached set came from the file
    assert wash.history == wash_whole.history
    assert wash.efficiency_by_step() == wash_whole.efficiency_by_step()
    assert [p["kind"] for p in cd.open(part).run["protocols"]] == ["filtration", "backwash"]


def kill_when(
    command: list[str], path: Path, ready: Callable[[h5py.File], bool], poll: float
) -> None:
    """Runs ``command`` (it prints "started" once it runs), waits (at most 45 s, polling
    every ``poll`` s) until its output file ``path`` is ``ready`` and kills it with SIGKILL."""
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "started"
        deadline = time.monotonic() + 45
        while time.monotonic() < deadline:
            time.sleep(poll)
            try:
                with h5py.File(path, "r", locking=False) as f:
                    if ready(f):
                        break
            except (OSError, KeyError):
                continue
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL


KILL_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
import colloidem as cd
from test_resume import filtration, pore_sim

sim = pore_sim()
proto = cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=1.0, every=1e-4)
print("started", flush=True)
sim.run(proto, output=cd.Output({path!r}, every=2e-4, checkpoint_every=1e-4), progress=False)
"""


def test_killed_run_leaves_a_file_that_reads_and_resumes(tmp_path: Path) -> None:
    path = tmp_path / "killed.h5"
    script = KILL_SCRIPT.format(tests=str(ROOT / "tests"), path=str(path))
    # until a checkpoint after the start is in
    kill_when(
        [sys.executable, "-c", script],
        path,
        lambda f: json.loads(f["checkpoint"].attrs["session"])["begun"],
        poll=0.5,
    )
    run = cd.open(path)
    assert len(run.frame_names) >= 1 and run.has_checkpoint and run.finished is False
    proto = cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=1.0, every=1e-4)
    t_ckpt = run.checkpoint_time
    assert t_ckpt > 0
    sim = cd.Simulation.resume(path, proto, stop_at=t_ckpt + 2.5e-4)
    assert sim.time == pytest.approx(t_ckpt + 2.5e-4)
    after = cd.open(path)
    # rows after the checkpoint were dropped, then appended again: times strictly increase
    assert np.all(np.diff(after.protocol["time"]) > 0)
    assert np.all(np.diff(after.series["time"]) > 0)
    assert after.protocol["time"][-1] == pytest.approx(t_ckpt + 2e-4)


def test_resume_refuses_a_file_without_checkpoint_or_with_another_protocol(
    tmp_path: Path,
) -> None:
    bare = tmp_path / "bare.h5"
    with h5py.File(bare, "w") as h:
        h["config"] = json.dumps({})
    with pytest.raises(ValueError, match=r"bare\.h5 cannot be continued: it holds no /checkpoint"):
        cd.Simulation.resume(bare, filtration())
    with pytest.raises(ValueError, match="no such file"):
        cd.Simulation.resume(tmp_path / "missing.h5", filtration())

    path = tmp_path / "f.h5"
    pore_sim().run(filtration(), output=cd.Output(path, every=3e-4), stop_at=2e-4)
    other = cd.Filtration(velocity=20e-3, feed_fraction=0.1, duration=1.2e-3, every=1e-4)
    with pytest.raises(ValueError, match=r"f\.h5 cannot be continued: .*different protocol"):
        cd.Simulation.resume(path, other)
    with pytest.raises(ValueError, match="different protocol"):
        cd.Simulation.resume(path, filtration() + cd.Backwash([(0, 0), (1e-4, 1e-3)]))
    wet = cd.Simulation(
        geometry=pore_sim().geometry,
        medium=cd.Water(celsius=30, millimolar=100),
        species=[cd.Species("ps", diameter=D, material=studies.polystyrene("aps", zeta=-37e-3))],
        dt=2e-8,
        seed=1,
        fluid_cell=5e-6,
        coupling=cd.Coupling(every=40, smoothing_length=5e-6),
    )
    with pytest.raises(ValueError, match="different configuration.*medium"):
        wet.run(filtration(), output=cd.Output(path, every=3e-4, resume=True))
    # a checkpoint without a session record (an older file) is refused
    with h5py.File(path, "a") as f:
        del f["checkpoint"].attrs["session"]
    with pytest.raises(ValueError, match="no session record"):
        cd.Simulation.resume(path, filtration())


CASE = ROOT / "tests" / "resume_case.py"


def test_a_killed_case_resumes_from_the_command_line(tmp_path: Path) -> None:
    straight = cd.sweep.run_case(CASE, tmp_path / "straight")
    out = tmp_path / "killed"
    # until a checkpoint 3 records in
    kill_when(
        [sys.executable, str(CASE), "--out", str(out)],
        out / "filtration.h5",
        lambda f: f["checkpoint"].attrs["time"] >= 3e-4,
        poll=0.2,
    )
    assert not (out / "summary.json").exists()  # killed before the end
    r = subprocess.run(
        [sys.executable, "-m", "colloidem.cli", "run", str(CASE), "--out", str(out), "--resume"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text()) == straight
    # a finished run is skipped: its file keeps its rows
    again = cd.sweep.run_case(CASE, out, resume=True)
    assert again == straight
    # without --resume an existing run file is refused; with overwrite the run starts
    # again from scratch (and writes the same)
    with pytest.raises(ValueError, match="exists: continue its run"):
        cd.sweep.run_case(CASE, out)
    assert cd.sweep.run_case(CASE, out, overwrite=True) == straight


def test_a_case_stopped_by_a_full_disk_resumes_to_the_same_run(tmp_path: Path) -> None:
    """The case run in a process whose files may not grow past a fraction of the finished
    run's file (RLIMIT_FSIZE: a write beyond it fails as on a full disk, errno EFBIG
    instead of ENOSPC) stops with an I/O error part way. Where the failed write damaged
    the file's link index while its checkpoint reads intact (as four study runs' files
    were on 2026-12-14 when the disk filled up), the resume continues from an intact copy
    (`colloidem.results.rewrite_intact`, the damaged file kept beside it); otherwise from
    the file itself. Either way it reaches the same final state and protocol table as
    the run done in one go. Which fractions damage the index depends on the file's
    layout, so several are tried and at least one must take the intact-copy path; a
    limit reached before the first checkpoint is refused as not resumable."""
    straight = cd.sweep.run_case(CASE, tmp_path / "straight")
    size = (tmp_path / "straight" / "filtration.h5").stat().st_size
    damaged = 0
    for fraction in (0.6, 0.7, 0.8, 0.9):
        limit = int(fraction * size)
        out = tmp_path / f"full{fraction}"
        script = (
            "import resource, runpy, signal, sys\n"
            "signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
            f"resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))\n"
            f"sys.argv = [{str(CASE)!r}, '--out', {str(out)!r}]\n"
            f"runpy.run_path({str(CASE)!r}, run_name='__main__')\n"
        )
        r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT)
        assert r.returncode != 0 and "I/O error" in r.stderr, r.stderr[-2000:]
        assert not (out / "summary.json").exists()
        assert cd.sweep.run_case(CASE, out, resume=True) == straight, fraction
        damaged += (out / "filtration.h5.damaged").exists()
        assert_same_rows(tmp_path / "straight" / "filtration.h5", out / "filtration.h5")
    assert damaged >= 1


@contextlib.contextmanager
def carried(out: Path, carry: Path, resume: bool = False) -> Iterator[None]:
    """The cases' runs carried from ``out`` into ``carry`` (and continued, ``resume``),
    as ``--carry`` (and ``--resume``) set them."""
    token, again = studies.CARRY.set((out, carry)), studies.RESUME.set(resume)
    try:
        yield
    finally:
        studies.RESUME.reset(again)
        studies.CARRY.reset(token)


def test_a_carried_run_continues_on_another_machine(tmp_path: Path) -> None:
    """A run written with a carry folder keeps a compact copy of its checkpoint there while
    under way (no frames; much smaller than the file); with the run's file gone (another
    machine: only the repository survives) it continues from that copy to the same state,
    protocol table and events as the run done in one go; the finished run's copy is kept,
    so that a third machine takes the run as it ended. Checked to fail with the packed
    layout left at the file's frames (the continued file then refuses: "frames recorded
    by its checkpoint are missing")."""
    whole = pore_sim()
    whole.run(filtration(), output=cd.Output(tmp_path / "whole.h5", every=3e-4))

    out, carry = tmp_path / "out", tmp_path / "repo" / "in_progress"
    path = out / "part.h5"
    out.mkdir()
    with carried(out, carry):
        pore_sim().run(filtration(), output=studies.output(path, 2e-4), stop_at=0.55e-3)
    packed = carry / "part.h5.xz"
    assert packed.exists() and packed.stat().st_size < 0.5 * path.stat().st_size
    path.unlink()  # the machine is gone; the repository's copy is not
    with carried(out, carry, resume=True):
        sim = pore_sim()
        sim.run(filtration(), output=studies.output(path, 2e-4))
    assert_same_state(sim, whole)
    assert_same_rows(path, tmp_path / "whole.h5")
    run = cd.open(path)
    assert run.finished is True
    np.testing.assert_array_equal(run.events()["step"], whole.events()["step"])
    # the continued file's frames start with the first one due after the stop at 0.55 ms
    assert run.frame(0)["time"] == pytest.approx(0.6e-3)
    # the finished run stays carried: on yet another machine it is taken as it ended
    path.unlink()
    with carried(out, carry, resume=True):
        again = pore_sim()
        again.run(filtration(), output=studies.output(path, 2e-4))
    assert_same_state(again, whole)


def six() -> cd.Simulation:
    return small_sim(count=6, seed=3)


def test_chunked_runs_append_and_a_resume_extends_a_plain_run(tmp_path: Path) -> None:
    """``run(until=...)`` in chunks into one file appended nothing before (the second
    call was refused, or with overwrite rewrote the file); now the chunks of one
    simulation append, and a resume to a later ``until`` extends the run: frames every
    50 ns from 0 to 400 ns, none twice, and the state of the run made in one go. Checked
    to fail with the append turned off (the second chunk is refused: the file exists)."""
    whole = six()
    whole.run(until=4e-7, output=cd.Output(tmp_path / "whole.h5", every=5e-8))
    expected = np.arange(9) * 5e-8

    chunked = six()
    for until in (2e-7, 3e-7, 4e-7):
        chunked.run(until=until, output=cd.Output(tmp_path / "chunked.h5", every=5e-8))
    np.testing.assert_array_equal(chunked.positions, whole.positions)

    first = six()
    first.run(until=2e-7, output=cd.Output(tmp_path / "extended.h5", every=5e-8))
    resumed = six()
    resumed.run(until=4e-7, output=cd.Output(tmp_path / "extended.h5", every=5e-8, resume=True))
    np.testing.assert_array_equal(resumed.positions, whole.positions)
    for name in ("whole", "chunked", "extended"):
        run = cd.open(tmp_path / f"{name}.h5")
        np.testing.assert_allclose(run.frame_times, expected, rtol=0, atol=1e-15, err_msg=name)
        assert run.finished is True
    # another simulation into the file is still refused (no silent overwrite)
    with pytest.raises(ValueError, match="exists: continue its run"):
        six().run(until=5e-7, output=cd.Output(tmp_path / "chunked.h5", every=5e-8))


def test_a_callback_runs_at_its_interval_and_its_error_stops_the_run(tmp_path: Path) -> None:
    """A Python function called during a run every ``callback_every`` s (none could be
    before): at 200, 400, ..., 1000 ns; an exception it raises stops the run and is
    re-raised, the frames written so far kept in a readable file."""
    times: list[float] = []
    six().run(until=1e-6, callback=lambda s: times.append(s.time), callback_every=2e-7)
    np.testing.assert_allclose(times, [2e-7, 4e-7, 6e-7, 8e-7, 1e-6], rtol=1e-9)

    def fails(sim: cd.Simulation) -> None:
        if sim.time > 5e-7:
            raise RuntimeError("analysis failed")

    path = tmp_path / "failed.h5"
    with pytest.raises(RuntimeError, match="analysis failed"):
        six().run(
            until=1e-6, output=cd.Output(path, every=1e-7), callback=fails, callback_every=2e-7
        )
    assert len(cd.open(path).frame_names) >= 6
    with pytest.raises(ValueError, match="callback and callback_every"):
        six().run(until=1e-7, callback=fails)
