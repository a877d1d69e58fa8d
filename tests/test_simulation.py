"""The DEM engine from Python: construction, stepping, output, restart, errors, Ctrl-C."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import colloidem as cd

A = 2.1e-6


def make(dt: float = 2e-10, n_side: int = 4, **kw: object) -> cd.Simulation:
    """n_side² × 2 PS particles 10 µm apart over a PDMS floor, falling under 1e4 g."""
    side = n_side * 10e-6
    ps = cd.materials.get("aps").with_(
        young=3.6e9,
        poisson=0.45,
        restitution=0.6,
        friction=0.5,
        rolling_friction=0.01,
        density=1000,
    )
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, salt_molar=0.1),
        species=[cd.Species("ps", diameter=2 * A, material=ps)],
        walls=[
            cd.walls.Plane(point=(0, 0, 0), normal=(0, 0, 1), material=cd.materials.get("pdms"))
        ],
        domain=cd.Domain(lo=(0, 0, 0), hi=(side, side, 40e-6), periodic=(True, True, False)),
        gravity=(0, 0, -9.81e4),
        dt=dt,
        seed=1,
        **kw,  # type: ignore[arg-type]
    )
    g = (np.arange(n_side) + 0.5) * 10e-6
    x = np.array([(a, b, A * 1.2 + 5e-6 * k) for a in g for b in g for k in range(2)])
    sim.add_particles("ps", positions=x, velocities=np.zeros_like(x))
    return sim


def test_state_arrays_and_stepping() -> None:
    sim = make()
    assert len(sim) == 32
    assert sim.positions.shape == (32, 3) and sim.velocities.shape == (32, 3)
    assert sim.angular_velocities.shape == (32, 3)
    assert sim.ids.dtype == np.uint64 and list(sim.ids) == list(range(32))
    z0 = sim.positions[:, 2].copy()
    sim.step(1000)
    assert sim.steps == 1000 and sim.time == pytest.approx(2e-7)
    # falling under gravity (buoyant): every particle moved down
    assert (sim.positions[:, 2] < z0).all()


def test_suggest_timestep_reports_bounds() -> None:
    sim = make()
    b = sim.suggest_timestep(speed=0.01)
    for key in ("rayleigh", "hertz_collision", "stable", "suggested", "limited_by"):
        assert key in b
    assert b["suggested"] < b["stable"] <= b["rayleigh"]
    # Rayleigh time of a 4.2 µm PS sphere: π a √(ρ/G) / (0.1631 ν + 0.8766), G = Y/(2(1+ν))
    g = 3.6e9 / (2 * 1.45)
    t_r = np.pi * A * np.sqrt(1000 / g) / (0.1631 * 0.45 + 0.8766)
    assert b["rayleigh"] == pytest.approx(t_r, rel=1e-9)


def test_inertia_scale_passes_to_the_engine_and_to_a_restart(tmp_path: Path) -> None:
    """S = 100: the Rayleigh bound grows by √S = 10 (t_R ∝ √ρ), and a checkpoint
    restored at S = 100 keeps its positions while its step may grow; out-of-range S is
    refused naming it. Seen failing with the keyword dropped on the way to the config."""
    one = make().suggest_timestep(speed=0.01)["rayleigh"]
    hundred = make(inertia_scale=100.0).suggest_timestep(speed=0.01)["rayleigh"]
    assert hundred / one == pytest.approx(10.0, rel=1e-12)
    with pytest.raises(ValueError, match="inertia_scale"):
        make(inertia_scale=0.5)
    sim = make()
    sim.run(until=100 * 2e-10, output=cd.Output(tmp_path / "a.h5", every=1e-8), progress=False)
    back = cd.Simulation.from_checkpoint(tmp_path / "a.h5", inertia_scale=100.0, dt=1e-9)
    assert back.config["inertia_scale"] == 100.0 and back.config["dt"] == 1e-9
    np.testing.assert_array_equal(back.positions, sim.positions)


def test_unstable_step_is_refused_unless_forced() -> None:
    with pytest.raises(ValueError, match=r"dt = .* s is out of range.*allow_unstable_dt"):
        make(dt=1e-7)
    make(dt=1e-7, allow_unstable_dt=True)


def test_bad_particles_are_refused() -> None:
    sim = make()
    with pytest.raises(ValueError, match="overlaps"):
        sim.add_particles("ps", positions=[[1e-6, 1e-6, 30e-6], [1.5e-6, 1e-6, 30e-6]])
    with pytest.raises(ValueError, match="outside the domain"):
        sim.add_particles("ps", positions=[[1e-6, 1e-6, 50e-6]])
    with pytest.raises(ValueError, match="non-finite"):
        sim.add_particles("ps", positions=[[np.nan, 1e-6, 30e-6]])
    with pytest.raises(ValueError, match="unknown species"):
        sim.add_particles("pdms", positions=[[1e-6, 1e-6, 30e-6]])
    with pytest.raises(ValueError, match="at least one species"):
        cd.Simulation(
            medium=cd.Water(celsius=20, salt_molar=0.1),
            species=[],
            domain=cd.Domain((0, 0, 0), (1, 1, 1)),
            dt=1e-9,
        )


def test_output_file_layout(tmp_path: Path) -> None:
    sim = make()
    path = tmp_path / "run.h5"
    sim.run(until=1e-7, output=cd.Output(path, every=2.5e-8), progress=False)
    with h5py.File(path, "r") as f:
        assert f.attrs["units"] == "SI"
        assert "medium" in f["config"][()].decode()
        frames = sorted(f["frames"])
        assert len(frames) == 5  # t = 0, 25, 50, 75, 100 ns
        last = f["frames"][frames[-1]]
        assert last.attrs["time"] == pytest.approx(1e-7)
        np.testing.assert_array_equal(last["particles/position"][:], sim.positions)
        assert last["particles/radius"].attrs["unit"] == "m"
        assert len(f["series/time"]) == 5
        assert "checkpoint" in f
    assert (tmp_path / "run.xdmf").read_text().count('GridType="Uniform"') == 5


def test_restart_continues_the_same_trajectory(tmp_path: Path) -> None:
    straight = make()
    straight.step(3000)
    first = make()
    first.run(until=1000 * 2e-10, output=cd.Output(tmp_path / "a.h5", every=1e-7), progress=False)
    resumed = cd.Simulation.from_checkpoint(tmp_path / "a.h5")
    assert resumed.steps == 1000
    resumed.step(2000)
    np.testing.assert_array_equal(resumed.positions, straight.positions)
    np.testing.assert_array_equal(resumed.velocities, straight.velocities)


def test_blow_up_stops_with_diagnostic_and_keeps_frames(tmp_path: Path) -> None:
    sim = make(dt=2e-10)
    # two particles 0.1 µm apart closing at 8 km/s: after one step of 0.2 ns they
    # overlap by 1.5 µm, 70 % of a radius, which no elastic contact reaches
    sim.add_particles(
        "ps",
        positions=[[3e-6, 3e-6, 30e-6], [7.3e-6, 3e-6, 30e-6]],
        velocities=[[4e3, 0, 0], [-4e3, 0, 0]],
    )
    path = tmp_path / "boom.h5"
    with pytest.raises(ValueError, match=r"blew up at step \d+ .*particle id \d+"):
        sim.run(until=1e-6, output=cd.Output(path, every=1e-9), progress=False)
    with h5py.File(path, "r") as f:
        assert len(f["frames"]) >= 1


def test_gil_released_during_step() -> None:
    sim = make()
    ticks = 0
    stop = threading.Event()

    def count() -> None:
        nonlocal ticks
        while not stop.is_set():
            ticks += 1
            time.sleep(0)

    t = threading.Thread(target=count)
    t.start()
    before = ticks
    sim.step(20000)
    during = ticks - before
    stop.set()
    t.join()
    assert during > 100


def start_long_run(path: Path, every: float) -> subprocess.Popen[str]:
    """A run writing frames to `path` in a subprocess, 2 s into its loop."""
    script = textwrap.dedent(f"""
        import signal, sys
        # a process started in the background by a shell without job control (a CI
        # runner) inherits SIGINT ignored; the test needs it delivered, as on a terminal
        signal.signal(signal.SIGINT, signal.default_int_handler)
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_simulation import make
        import colloidem as cd
        sim = make()
        print("started", flush=True)
        sim.run(until=1.0, output=cd.Output({str(path)!r}, every={every!r}), progress=False)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "started"
    time.sleep(2.0)
    return proc


def test_ctrl_c_leaves_a_complete_file(tmp_path: Path) -> None:
    path = tmp_path / "int.h5"
    proc = start_long_run(path, every=2e-8)
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=60)
    assert proc.returncode != 0
    with h5py.File(path, "r") as f:
        assert len(f["frames"]) >= 2
        assert "checkpoint" in f
    resumed = cd.Simulation.from_checkpoint(path)
    assert resumed.steps > 0


RUN_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
from test_simulation import make
import colloidem as cd
sim = make(n_side=33)  # 2178 particles: above the parallel threshold
sim.run(until=400 * 2e-10, output=cd.Output({path!r}, every=1e-7), progress=False)
"""


def test_identical_hdf5_state_for_one_and_two_threads(tmp_path: Path) -> None:
    import os

    out = {}
    for threads in (1, 2):
        path = tmp_path / f"t{threads}.h5"
        env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
        subprocess.run(
            [
                sys.executable,
                "-c",
                RUN_SCRIPT.format(tests=str(Path(__file__).parent), path=str(path)),
            ],
            check=True,
            env=env,
        )
        with h5py.File(path, "r") as f:
            last = f["frames"][sorted(f["frames"])[-1]]["particles"]
            out[threads] = {k: last[k][:] for k in ("id", "position", "velocity", "omega")}
    for k in out[1]:
        np.testing.assert_array_equal(out[1][k], out[2][k])


def test_killed_run_leaves_a_readable_file(tmp_path: Path) -> None:
    path = tmp_path / "killed.h5"
    proc = start_long_run(path, every=1e-8)
    proc.kill()
    proc.wait(timeout=30)
    with h5py.File(path, "r") as f:
        n = len(f["frames"])
        assert n >= 2
        # every frame but possibly the one being written when killed is complete
        for name in sorted(f["frames"])[:-1]:
            assert f["frames"][name]["particles/position"].shape[1] == 3
        assert len(f["series/time"]) >= n - 1


def test_insertion_deletion_and_grid_flow() -> None:
    sim = make(
        flow=cd.flows.Grid(
            lo=(0, 0, 0),
            spacing=(40e-6, 40e-6, 40e-6),
            velocity=np.tile([1e-3, 0.0, 0.0], (2, 2, 2, 1)),
        )
    )
    n0 = len(sim)
    ids = sim.insert_random("ps", lo=(0, 0, 20e-6), hi=(40e-6, 40e-6, 40e-6), count=20)
    assert len(ids) == 20 and len(sim) == n0 + 20
    x = sim.positions
    gaps = [np.linalg.norm(x[i] - x[j]) - 2 * A for i in range(len(x)) for j in range(i)]
    assert min(gaps) > -1e-12
    # the uniform grid flow drags particles along +x (Stokes, quiescent → 1 mm/s)
    sim.step(2000)
    assert sim.velocities[:, 0].mean() > 0
    removed = sim.delete_in(lo=(0, 0, 20e-6), hi=(40e-6, 40e-6, 40e-6))
    assert removed > 0 and len(sim) == n0 + 20 - removed
    with pytest.raises(ValueError, match="region too full"):
        sim.insert_random("ps", lo=(0, 0, 0), hi=(10e-6, 10e-6, 10e-6), count=50, max_attempts=2000)


def test_microgel_species_runs() -> None:
    gel = cd.Species(
        "gel", material=cd.materials.get("aps").with_(restitution=0.6), microgel=cd.Microgel()
    )
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, salt_molar=0.1),
        species=[gel],
        walls=[cd.walls.Plane((0, 0, 0), (0, 0, 1), cd.materials.get("pdms"))],
        domain=cd.Domain((0, 0, 0), (40e-6, 40e-6, 40e-6), (True, True, False)),
        gravity=(0, 0, -9.81e4),
        dt=1e-9,
        allow_unstable_dt=True,
    )
    dt = sim.suggest_timestep()["suggested"]
    assert dt > 1e-9  # soft shells allow a larger step than hard PS
    sim.add_particles("gel", positions=[[20e-6, 20e-6, 2.6e-6]])
    sim.step(100)
    assert np.isfinite(sim.positions).all()


@pytest.mark.parametrize(("microgel", "stops"), [(True, False), (False, True)])
def test_interpenetrating_microgels_are_not_a_blow_up(microgel: bool, stops: bool) -> None:
    """Two particles of 2.5 µm radius 0.1 µm apart, closing at 16 km/s, overlap by 60 % of
    their radius after one step of 0.1 ns: microgels' shells may (their cores overlap by
    31 % of the core radius, below Species::blow_up_overlap's 75.5 %), hard spheres
    there have blown up."""
    material = cd.materials.get("aps").with_(restitution=0.6)
    kind = (
        cd.Species("p", material=material, microgel=cd.Microgel())
        if microgel
        else cd.Species("p", diameter=5e-6, material=material)
    )
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, salt_molar=0.1),
        species=[kind],
        domain=cd.Domain((0, 0, 0), (40e-6, 40e-6, 40e-6), (True, True, True)),
        dt=1e-10,
        allow_unstable_dt=True,
    )
    sim.add_particles(
        "p",
        positions=[[18e-6, 20e-6, 20e-6], [23.1e-6, 20e-6, 20e-6]],
        velocities=[[8e3, 0, 0], [-8e3, 0, 0]],
    )
    if stops:
        limit = r"overlap of 60 % of its radius \(its species' limit: 50 %\)"
        with pytest.raises(ValueError, match=limit):
            sim.step(1)
    else:
        sim.step(1)
        gap = np.diff(sim.positions[:, 0])[0]
        assert gap == pytest.approx(3.5e-6, rel=1e-9)


def test_the_core_decides_the_hydrodynamic_radius_and_contact_radius() -> None:
    """The hydrodynamic factor (1 for a hard sphere, 0.975 for a microgel, SPEC §1.4) and
    the contact radius come from the core, not from a Python copy: a configuration without
    the factor gets the body's; one with it keeps it."""
    import json

    w = cd.Water(celsius=20, millimolar=10)
    gel = cd.Species("gel", material=cd.materials.get("aps"), microgel=cd.Microgel())
    hard = cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))

    def build(species: cd.Species) -> cd.Simulation:
        dom = cd.Domain((0, 0, 0), (4e-5,) * 3, (True,) * 3)
        return cd.Simulation(medium=w, species=[species], domain=dom, dt=1e-9)

    factors, radii = [], []
    for species in (hard, gel):
        sim = build(species)
        factors.append(json.loads(sim._sim.config_json())["species"][0]["hydrodynamic_factor"])
        radii += sim._sim.species_radii()
    assert factors == [1.0, 0.975] and radii == [2e-6, 2.5e-6]
    config = json.loads(sim._sim.config_json())
    config["species"][0]["hydrodynamic_factor"] = 0.9
    again = json.loads(cd._core.Simulation(json.dumps(config)).config_json())
    assert again["species"][0]["hydrodynamic_factor"] == 0.9
