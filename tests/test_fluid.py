"""The coupled fluid from Python: fluid frames in the run file, the XDMF fluid grid, the
fluid series, the coupling options, and bad input."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

import colloidem as cd

D = 10e-6
H = 2 * D
CELLS = (4, 4, 6)


def coupled(**coupling: object) -> cd.Simulation:
    """Two heavy spheres settling in a closed water box of 4 × 4 × 6 cells of 2 d."""
    water = cd.Water(celsius=20, salt_molar=0.1)
    hi = tuple(n * H for n in CELLS)
    grid = cd.FluidGrid(lo=(0, 0, 0), hi=hi, cells=CELLS)
    fluid = cd.Fluid(grid, water)
    m = cd.materials.get("aps").with_(young=1e4, friction=0.0, rolling_friction=0.0, density=1e4)
    sim = cd.Simulation(
        medium=water,
        species=[cd.Species("s", diameter=D, material=m)],
        domain=cd.Domain(lo=(0, 0, 0), hi=hi),
        gravity=(0, 0, -9.81),
        dt=5e-6,
        allow_unstable_dt=True,
        fluid=fluid,
        coupling=cd.Coupling(every=20, drag="stokes", **coupling),  # type: ignore[arg-type]
    )
    sim.add_particles("s", positions=[(1.3 * H, 2.1 * H, 4.2 * H), (2.6 * H, 1.7 * H, 3.1 * H)])
    return sim


def test_fluid_frames_series_and_xdmf(tmp_path: Path) -> None:
    sim = coupled()
    path = tmp_path / "run.h5"
    sim.run(until=1e-3, output=cd.Output(path, every=2e-4, fluid_every=4e-4), progress=False)
    with h5py.File(path, "r") as f:
        frames = sorted(f["frames"])
        assert len(frames) == 6  # t = 0, 0.2, …, 1 ms
        with_fluid = [n for n in frames if "fluid" in f["frames"][n]]
        assert with_fluid == [frames[0], frames[2], frames[4]]  # t = 0, 0.4, 0.8 ms
        g = f["frames"][with_fluid[-1]]["fluid"]
        nx, ny, nz = CELLS
        assert g["velocity"].shape == (nz, ny, nx, 3)  # x fastest, as XDMF expects
        assert g["pressure"].shape == (nz, ny, nx)
        assert g["velocity"].attrs["unit"] == "m/s"
        np.testing.assert_allclose(g.attrs["spacing"], [H, H, H], rtol=1e-12)
        # the particles drag the water down around them
        w = g["velocity"][..., 2]
        assert w.min() < 0
        eps = g["voidage"][:]
        assert eps.min() < 1.0 and eps.max() <= 1.0
        # the particles' solid volume is in the voidage field (divided method: exact)
        solid = ((1 - eps) * H**3).sum()
        assert solid == pytest.approx(2 * np.pi / 6 * D**3, rel=1e-10)
        for name in ("fluid_time", "pressure_drop", "superficial_velocity", "mean_voidage"):
            assert len(f["series"][name]) == 3
        np.testing.assert_allclose(f["series/fluid_time"][:], [0, 4e-4, 8e-4], atol=1e-12)
        assert f["series/mean_voidage"][-1] == pytest.approx(eps.mean(), rel=1e-12)
    xdmf = (tmp_path / "run.xdmf").read_text()
    assert xdmf.count("3DCoRectMesh") == 3
    assert f'Dimensions="{nz + 1} {ny + 1} {nx + 1}"' in xdmf
    assert "/fluid/voidage" in xdmf


def test_fluid_every_without_fluid_is_refused(tmp_path: Path) -> None:
    water = cd.Water(celsius=20, salt_molar=0.1)
    sim = cd.Simulation(
        medium=water,
        species=[cd.Species("s", diameter=D, material=cd.materials.get("aps"))],
        domain=cd.Domain(lo=(0, 0, 0), hi=(1e-4, 1e-4, 1e-4)),
        dt=1e-9,
    )
    with pytest.raises(ValueError, match="fluid_every"):
        sim.run(until=1e-8, output=cd.Output(tmp_path / "x.h5", every=1e-9, fluid_every=1e-9))
    with pytest.raises(ValueError, match="fluid_every"):
        coupled().run(until=1e-5, output=cd.Output(tmp_path / "y.h5", every=1e-5, fluid_every=0))


def test_coupling_options_reach_the_engine() -> None:
    cfg = cd.Coupling(self_induced_correction=True, smoothing_length=H).to_config()
    assert cfg["self_induced_correction"] is True
    assert cd.Coupling().to_config()["self_induced_correction"] is False
    auto = cd.Coupling(every=None)
    assert auto.to_config()["every"] == 0  # automatic
    assert cd.Coupling().to_config()["every"] == 100
    # the Rust rule: a tenth of ρh²/η ≈ 1e3 · (2e-5)² / 1e-3 = 4e-4 s, i.e. ~40 steps of 1 µs
    grid = cd.FluidGrid(lo=(0, 0, 0), hi=(8e-5, 8e-5, 8e-5), cells=(4, 4, 4))
    fl = cd.Fluid(grid, cd.Water(celsius=20, salt_molar=0.1))
    rho, eta = fl.config["density"], fl.config["viscosity"]
    assert auto.interval(fl.config, 1e-6) == int(0.1 * rho * 4e-10 / eta / 1e-6) == 39
    with pytest.raises(ValueError, match="every = 0 DEM steps"):
        cd.Coupling(every=0).to_config()
    follow = cd.Coupling(every=20, follow_inlet=(0.1, 2.5e-5))
    assert follow.to_config()["follow_inlet"] == {"cfl": 0.1, "max_interval": 2.5e-5}
    assert "follow_inlet" not in cd.Coupling().to_config()
    from colloidem.simulation import _coupling_from_config

    assert _coupling_from_config(follow.to_config()) == follow


def test_smoothing_schemes_reach_the_engine_and_keep_the_settling() -> None:
    """Both smoothing schemes run the coupled box; the explicit one is stored in the
    configuration and read back; an unknown scheme is refused naming the parameter."""
    z = {}
    for scheme in ("implicit", "explicit"):
        sim = coupled(smoothing_length=H, smoothing_scheme=scheme)
        assert sim.config["fluid"]["coupling"]["smoothing_scheme"] == scheme
        sim.step(200)
        z[scheme] = sim.positions[:, 2].copy()
    # the two spheres settle the same way to within the kernels' difference
    start = np.array([4.2 * H, 3.1 * H])
    drop = {k: start - v for k, v in z.items()}
    assert np.all(drop["implicit"] > 0)
    assert np.allclose(drop["explicit"], drop["implicit"], rtol=0.05)
    with pytest.raises(ValueError, match="smoothing_scheme"):
        cd.Coupling(smoothing_length=H, smoothing_scheme="spectral").to_config()


def test_timings_break_the_step_down() -> None:
    """`sim.timings`: the parts are non-negative, within the total, and the coupling's
    overhead is a ratio to the pair loop (None without a solved fluid)."""
    sim = coupled()
    sim.step(100)
    t = sim.timings
    assert t["steps"] == 100 and t["total"] > 0
    assert 0 <= t["pairs"] + t["exchange"] + t["fluid_forces"] + t["neighbors"] <= t["total"]
    c = t["coupling"]
    assert c["exchanges"] == 5  # every = 20
    assert 0 <= c["fluid_solve"] <= t["exchange"]
    assert t["coupling_overhead"] is None or t["coupling_overhead"] >= 0
    bare = cd.Simulation(
        medium=cd.Water(celsius=20, salt_molar=0.1),
        species=[cd.Species("s", diameter=D, material=cd.materials.get("aps"))],
        domain=cd.Domain(lo=(0, 0, 0), hi=(1e-4, 1e-4, 1e-4)),
        dt=1e-9,
    )
    bare.step(3)
    assert bare.timings["coupling"] is None and bare.timings["coupling_overhead"] is None


def too_large_for_the_cells() -> cd.Simulation:
    """A sphere of d = 2 h: its self-induced velocity β g exceeds the valid 0.8."""
    water = cd.Water(celsius=20, salt_molar=0.1)
    grid = cd.FluidGrid(lo=(0, 0, 0), hi=(8 * D, 8 * D, 8 * D), cells=(16, 16, 16))
    m = cd.materials.get("aps").with_(young=1e4, density=1e4)
    sim = cd.Simulation(
        medium=water,
        species=[cd.Species("s", diameter=D, material=m)],
        domain=cd.Domain(lo=(0, 0, 0), hi=(8 * D, 8 * D, 8 * D)),
        gravity=(0, 0, -9.81),
        dt=5e-6,
        allow_unstable_dt=True,
        fluid=cd.Fluid(grid, water),
        coupling=cd.Coupling(every=1, drag="stokes", self_induced_correction=True),
    )
    sim.add_particles("s", positions=[(4.1 * D, 3.9 * D, 4.2 * D)])
    return sim


def test_particle_too_large_for_the_cells_is_refused_and_the_file_kept(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="self_induced_correction.*too large for the cells"):
        too_large_for_the_cells().step(2)
    path = tmp_path / "run.h5"
    with pytest.raises(ValueError, match="too large"):
        too_large_for_the_cells().run(
            until=1e-3, output=cd.Output(path, every=1e-4, fluid_every=1e-4), progress=False
        )
    with h5py.File(path, "r") as f:  # the frame written before the error is readable
        assert "fluid" in f["frames/000000"]
        assert len(f["series/pressure_drop"]) == 1


def test_coupled_restart_continues_the_same_trajectory(tmp_path: Path) -> None:
    straight = coupled()
    straight.step(130)
    first = coupled()
    path = tmp_path / "a.h5"
    first.run(until=50 * first.dt, output=cd.Output(path, every=1e-3), progress=False)
    resumed = cd.Simulation.from_checkpoint(path)
    assert resumed.steps == 50 and "fluid" in resumed.config
    resumed.step(80)
    np.testing.assert_array_equal(resumed.positions, straight.positions)
    np.testing.assert_array_equal(resumed.velocities, straight.velocities)
    with h5py.File(path, "r") as f:
        assert "fluid" in f["checkpoint"]
        assert "coupling" in f["config"][()].decode()
