"""Bad input → ValueError naming the parameter, its unit and the valid range."""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import colloidem as cd


def test_negative_or_zero_radius(water20: cd.Water) -> None:
    for r in (-1e-6, 0.0):
        with pytest.raises(ValueError, match=r"radius.*m.*> 0 m"):
            cd.profile("aps", "pdms", water20, radius=r)


def test_second_radius_checked(water20: cd.Water) -> None:
    with pytest.raises(ValueError, match=r"radius.*> 0 m"):
        cd.profile("aps", "aps", water20, radius=1e-6, geometry="sphere-sphere", other_radius=-2e-6)


@pytest.mark.parametrize("kw", [{"salt_molar": 0.0}, {"salt_molar": -0.1}, {"millimolar": 0.0}])
def test_salt_must_be_positive(kw: dict[str, float]) -> None:
    with pytest.raises(ValueError, match=r"salt.*mol/m\^3.*> 0"):
        cd.Water(celsius=20, **kw)


def test_salt_required() -> None:
    with pytest.raises(ValueError, match=r"salt_molar \(mol/L\) is required"):
        cd.Water(celsius=20)


@pytest.mark.parametrize("c", [-5.0, 100.5, 150.0])
def test_temperature_outside_water_correlations(c: float) -> None:
    with pytest.raises(ValueError, match=r"celsius.*°C.*0 to 100 °C"):
        cd.Water(celsius=c, salt_molar=0.1)


def test_kelvin_outside_range() -> None:
    with pytest.raises(ValueError, match=r"temperature.*K.*273.15 to 373.15 K"):
        cd.Water(kelvin=400.0, salt_molar=0.1)


@pytest.mark.parametrize("nu", [0.5, 0.6, -1.0, -2.0])
def test_poisson_ratio_range(nu: float) -> None:
    with pytest.raises(ValueError, match=r"poisson.*strictly between -1 and 0.5"):
        cd.materials.get("aps").with_(poisson=nu)


@pytest.mark.parametrize("e", [0.0, -0.2, 1.01])
def test_restitution_range(e: float) -> None:
    with pytest.raises(ValueError, match=r"restitution.*> 0 and <= 1"):
        cd.materials.get("aps").with_(restitution=e)


def test_unknown_material_name() -> None:
    with pytest.raises(ValueError, match=r"unknown material \"teflon\".*aps, cps, pdms, pa"):
        cd.materials.get("teflon")


def test_water_is_not_a_solid() -> None:
    with pytest.raises(ValueError, match="water is the medium"):
        cd.materials.get("water")


def test_unknown_property_and_family(water20: cd.Water) -> None:
    with pytest.raises(ValueError, match="unknown material property 'stiffness'"):
        cd.materials.get("aps").with_(stiffness=1.0)
    with pytest.raises(ValueError, match="unknown interaction family 'magnetic'"):
        cd.profile("aps", "pdms", water20, radius=1e-6, families=("vdw", "magnetic"))


def test_non_finite_values_rejected() -> None:
    with pytest.raises(ValueError, match=r"aps.young.*Pa.*finite"):
        cd.materials.get("aps").with_(young=float("nan"))
    with pytest.raises(ValueError, match=r"zeta.*finite"):
        cd.materials.get("aps").with_(zeta=float("inf"))


def test_incomplete_user_material() -> None:
    with pytest.raises(ValueError, match="missing"):
        cd.Material("silica", zeta=-0.03, young=7e10)


def test_positions_of_another_shape_are_refused_not_reshaped() -> None:
    """A (3, 2) array of positions was reshaped into two particles at the wrong places;
    now any shape but (N, 3) (or one point (3,)) names the parameter and its shape."""
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))],
        domain=cd.Domain((0, 0, 0), (1e-4, 1e-4, 1e-4)),
        dt=1e-9,
    )
    with pytest.raises(ValueError, match=r"positions: shape \(3, 2\) is not \(N, 3\)"):
        sim.add_particles("ps", [[1e-5, 1e-5], [2e-5, 2e-5], [3e-5, 1e-5]])
    with pytest.raises(ValueError, match="velocities: 1 rows for 2 positions"):
        sim.add_particles("ps", [[1e-5] * 3, [3e-5] * 3], velocities=[[0, 0, 0]])
    assert len(sim.add_particles("ps", [5e-5, 5e-5, 5e-5])) == 1 and len(sim) == 1


def test_a_fluid_of_another_medium_is_refused() -> None:
    """A Simulation at 20 °C coupled a Fluid built for 80 °C: the drag used one viscosity
    and the fluid another. Now attaching it names the property and both media."""
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))],
        domain=cd.Domain((0, 0, 0), (20e-6, 20e-6, 20e-6), (True, True, True)),
        dt=1e-9,
    )
    grid = cd.FluidGrid(
        lo=(0, 0, 0), hi=(20e-6, 20e-6, 20e-6), cells=(4, 4, 4), periodic=(True,) * 3
    )
    hot = cd.Fluid(grid, cd.Water(celsius=80, millimolar=100))
    with pytest.raises(ValueError, match="viscosity .* differs from the simulation's medium"):
        sim.attach_fluid(hot)
    sim.attach_fluid(cd.Fluid(grid, cd.Water(celsius=20, millimolar=100)))
    assert "fluid" in sim.config


@pytest.mark.parametrize("how", ["particle", "flow"])
def test_a_runaway_stops_the_run(how: str) -> None:
    """A particle at 1e10 m/s, or one carried by a prescribed flow of 1e6 m/s (25 box
    lengths per step), ran to the end without error in a periodic box; now the run stops
    at the first step that moves a particle more than half its radius, naming the
    step, particle, speed and limit."""
    kw = {"flow": cd.flows.Uniform((1e6, 0, 0))} if how == "flow" else {}
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))],
        domain=cd.Domain((0, 0, 0), (40e-6, 40e-6, 40e-6), (True, True, True)),
        dt=1e-9,
        **kw,  # type: ignore[arg-type]
    )
    v = [[1e10, 0, 0]] if how == "particle" else None
    sim.add_particles("ps", [[20e-6, 20e-6, 20e-6]], velocities=v)
    with pytest.raises(ValueError, match=r"blew up at step \d+ .*particle id 0 has a speed of"):
        sim.step(1000)
    assert sim.steps < 1000


def _checkpointed(tmp_path: Any) -> Any:
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))],
        domain=cd.Domain((0, 0, 0), (40e-6, 40e-6, 40e-6), (True, True, True)),
        dt=1e-9,
        seed=1,
    )
    sim.insert_random("ps", (0, 0, 0), (40e-6, 40e-6, 40e-6), count=20)
    path = tmp_path / "ok.h5"
    sim.run(until=2e-8, output=cd.Output(path, every=1e-8))
    return path


@pytest.mark.parametrize(
    ("dataset", "change", "message"),
    [
        ("v", lambda a: a[:-1], "checkpoint/v: 19 rows for 20 particle ids"),
        ("x", lambda a: a[:, :2], r"checkpoint/x: shape \[20, 2\], not \(N, 3\)"),
        ("species", lambda a: a + 3, "has species 3, but the configuration defines 1"),
        ("id", lambda a: np.full_like(a, 7), "particle id 7 appears twice"),
        ("x", lambda a: a + [1.0, 0, 0], "a domain length or more outside the domain"),
        ("radius", lambda a: -a, "checkpoint/radius: particle id .* is not > 0"),
        ("v", lambda a: a * np.nan, "checkpoint/v: particle id .*: not finite"),
    ],
)
def test_a_corrupt_checkpoint_is_refused_naming_its_dataset(
    tmp_path: Any, dataset: str, change: Any, message: str
) -> None:
    """A checkpoint whose datasets disagree raised a PanicException (a BaseException that
    ``except Exception`` misses) or was accepted (duplicate ids, after which deleting one
    id deleted them all; a particle 1 m outside the domain); now each is a ValueError
    naming the dataset."""
    import h5py

    path = _checkpointed(tmp_path)
    with h5py.File(path, "r+") as f:
        g = f["checkpoint"]
        data = change(g[dataset][()])
        del g[dataset]
        g[dataset] = data
    with pytest.raises(ValueError, match=message):
        cd.Simulation.from_checkpoint(path)


def test_a_checkpoint_at_a_non_finite_time_is_refused(tmp_path: Any) -> None:
    import h5py

    path = _checkpointed(tmp_path)
    with h5py.File(path, "r+") as f:
        f["checkpoint"].attrs["time"] = np.nan
    with pytest.raises(ValueError, match="checkpoint/time: NaN s is not a finite time"):
        cd.Simulation.from_checkpoint(path)


@pytest.mark.parametrize(
    ("lo", "hi", "periodic", "message"),
    [
        ((0, 0, 0), (4e-6, 20e-6, 20e-6), (False, True, True), "does not cover the domain on x"),
        ((1.0, 0, 0), (1.00002, 20e-6, 20e-6), (False, True, True), "on x"),
        ((0, 0, 0), (20e-6, 20e-6, 20e-6), (True, True, True), "the grid is periodic"),
        ((0, 0, 0), (20e-6, 30e-6, 20e-6), (False, True, True), "another period"),
    ],
)
def test_a_fluid_grid_that_does_not_match_the_domain_is_refused(
    lo: Any, hi: Any, periodic: Any, message: str
) -> None:
    """A grid covering a tenth of the domain, a grid 1 m away, or another periodicity was
    coupled silently (particle volume piled into a few cells or was dropped); now each is
    refused naming the axis and both extents."""
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))],
        domain=cd.Domain((0, 0, 0), (20e-6, 20e-6, 20e-6), (False, True, True)),
        dt=1e-9,
    )
    grid = cd.FluidGrid(lo=lo, hi=hi, cells=(4, 4, 4), periodic=periodic)
    with pytest.raises(ValueError, match=message):
        sim.attach_fluid(cd.Fluid(grid, cd.Water(celsius=20, millimolar=100)))


def test_requests_larger_than_the_memory_are_refused() -> None:
    """profile(points=10**12), FluidGrid(cells=(10**4,)*3), slab_profiles(width=1e-15) and
    insert_random(count=10**9) killed the interpreter with SIGABRT (memory allocation
    failed); now each is a ValueError: the profile's points have a range, the others are
    refused with the memory estimate and what is available."""
    ps = cd.materials.get("aps")
    water = cd.Water(celsius=20, millimolar=100)
    with pytest.raises(ValueError, match="points = 1e12 1 is out of range: valid is 16 to"):
        cd.profile(ps, ps, water, radius=2e-6, points=10**12)
    grid = cd.FluidGrid(lo=(0, 0, 0), hi=(1e-3, 1e-3, 1e-3), cells=(10**4,) * 3)
    with pytest.raises(ValueError, match="grid.cells.*GB of memory"):
        cd.Fluid(grid, water)
    x = np.array([[5e-6, 5e-6, 5e-6]])
    graph = cd.analysis.contacts(x, [2e-6], domain=cd.Domain((0, 0, 0), (1e-5, 1e-5, 1e-5)))
    with pytest.raises(ValueError, match="width.*GB of memory"):
        cd.analysis.slab_profiles(x, [2e-6], graph, axis=2, lo=0.0, hi=1e-5, width=1e-15)
    sim = cd.Simulation(
        medium=water,
        species=[cd.Species("ps", diameter=4e-6, material=ps)],
        domain=cd.Domain((0, 0, 0), (1e-3, 1e-3, 1e-3)),
        dt=1e-9,
    )
    with pytest.raises(ValueError, match="count.*GB of memory"):
        sim.insert_random("ps", (0, 0, 0), (1e-3, 1e-3, 1e-3), count=10**12)


def test_a_run_file_with_damaged_text_is_refused(tmp_path: Any) -> None:
    """A checkpoint whose stored text (here the random generator's state) is not UTF-8
    was handed to Python unchecked and aborted the interpreter ("PyObject pointer is
    null" in a destructor; found by the fuzz suite); now it is a ValueError."""
    import h5py

    path = _checkpointed(tmp_path)
    with h5py.File(path, "r") as f:
        rng = f["checkpoint"].attrs["rng"]
    text = rng.encode() if isinstance(rng, str) else bytes(rng)
    data = path.read_bytes()
    assert text in data
    # every copy (an earlier checkpoint's may remain in the file's free space)
    path.write_bytes(data.replace(text, b"\xff" + text[1:]))
    with pytest.raises(ValueError, match="not UTF-8 text"):
        cd.Simulation.from_checkpoint(path)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (
            lambda w, sp, dom: cd.Simulation(medium=w, species=sp, domain=dom, dt=1e-9, seed=-1),
            r"seed = -1 is out of range: valid is an integer 0 to 2\*\*64 - 1",
        ),
        (
            lambda w, sp, dom: cd.Simulation(medium=w, species=sp, domain=dom, dt=1e-9, seed=1.5),
            r"seed = 1.5 is out of range",
        ),
        (
            lambda w, sp, dom: cd.Simulation(
                medium=w, species=sp, domain=dom, dt=1e-9, gravity=(0, -9.81)
            ),
            r"gravity: invalid length 2, expected",
        ),
        (
            lambda w, sp, dom: cd.Fluid(
                cd.FluidGrid(lo=(0, 0, 0), hi=(1e-5,) * 3, cells=(-8, 4, 4)), w
            ),
            r"grid.cells\[0\]: invalid value: integer `-8`",
        ),
        (
            lambda w, sp, dom: cd.profile("aps", "aps", w, radius=2e-6, points=-5),
            r"points: invalid value: integer `-5`",
        ),
    ],
)
def test_configuration_errors_name_the_field(make: Any, message: str) -> None:
    """Configuration errors named a position in the JSON text ("at line 1 column 846")
    and no parameter; now they name the field, and a fractional seed is refused rather
    than truncated."""
    w = cd.Water(celsius=20, millimolar=100)
    sp = [cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))]
    dom = cd.Domain((0, 0, 0), (1e-5, 1e-5, 1e-5), (True, True, True))
    with pytest.raises(ValueError, match=message) as e:
        make(w, sp, dom)
    assert "line 1 column" not in str(e.value)


def test_contradictory_set_ups_are_refused() -> None:
    """A plane wall across a periodic axis (the particle wrapped into it, and the run
    "blew up … reduce dt") and a sphere placed three quarters inside a wall (the run then
    stopped at step 1 with "reduce dt") are refused when built, naming the wall."""
    w = cd.Water(celsius=20, millimolar=100)
    sp = [cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))]
    floor = cd.walls.Plane(point=(0, 0, 0), normal=(0, 0, 1), material=cd.materials.get("pdms"))
    periodic = cd.Domain((0, 0, 0), (2e-5, 2e-5, 2e-5), (True, True, True))
    with pytest.raises(ValueError, match="periodic axis z"):
        cd.Simulation(medium=w, species=sp, walls=[floor], domain=periodic, dt=1e-9)
    closed = cd.Domain((0, 0, 0), (2e-5, 2e-5, 2e-5), (True, True, False))
    sim = cd.Simulation(medium=w, species=sp, walls=[floor], domain=closed, dt=1e-9)
    with pytest.raises(ValueError, match="particle 0 lies 1.5e-6 m into the wall 'plane'"):
        sim.add_particles("ps", [[1e-5, 1e-5, 0.5e-6]])
    assert len(sim.add_particles("ps", [[1e-5, 1e-5, 2e-6]])) == 1  # touching is fine


@pytest.fixture
def sigint_delivered() -> Iterator[None]:
    """Python's Ctrl-C handler for the test: a process started in the background of a
    non-interactive shell (a CI runner, ``nohup ... &``) inherits SIGINT ignored, and the
    signal the test sends would never arrive (the insertion below then ran its 10**9
    attempts)."""
    import signal

    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)


@pytest.mark.usefixtures("sigint_delivered")
def test_a_long_insertion_stops_on_ctrl_c() -> None:
    """insert_random(count=10**7, max_attempts=10**9) ignored Ctrl-C for over 60 s; now
    the pending signal stops it within milliseconds, with nothing inserted."""
    import os
    import subprocess
    import time

    sim = cd.Simulation(
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))],
        domain=cd.Domain((0, 0, 0), (1e-4, 1e-4, 1e-4), (True, True, True)),
        dt=1e-9,
    )
    # Ctrl-C from outside (a thread of this process would wait for the GIL)
    subprocess.Popen(["sh", "-c", f"sleep 0.5; kill -INT {os.getpid()}"])
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        sim.insert_random("ps", (0, 0, 0), (1e-4, 1e-4, 1e-4), count=10**6, max_attempts=10**9)
    assert time.monotonic() - start < 5.0 and len(sim) == 0


@pytest.mark.usefixtures("sigint_delivered")
def test_a_long_steady_solve_stops_on_ctrl_c() -> None:
    """Fluid.solve_steady reacted only when the solve was done; now Ctrl-C stops it
    within a second, leaving the last complete iterate (a finite field). The tolerance
    cannot be met, so a solve that ignores the signal runs its 10**6 outer iterations and
    the time check fails."""
    import os
    import subprocess
    import time

    grid = cd.FluidGrid((0, 0, 0), (4e-4, 4e-4, 4e-4), cells=(48, 48, 48))
    fluid = cd.Fluid(
        grid,
        cd.Water(celsius=20, millimolar=10),
        inlet=cd.bc.VelocityInlet("x-", 1e-3),
        outlet=cd.bc.PressureOutlet("x+"),
    )
    subprocess.Popen(["sh", "-c", f"sleep 0.5; kill -INT {os.getpid()}"])
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        fluid.solve_steady(tol=1e-300, max_iterations=10**6)
    assert time.monotonic() - start < 3.0
    assert np.isfinite(fluid.velocity).all()


def test_an_outlet_given_as_the_inlet_is_refused() -> None:
    """A PressureOutlet given as inlet= ran at 0.19 m/s while pressure_drop() reported 0;
    now the role is checked, and two outlets at different pressures (the same flow given
    another way) are refused by the solver with the fix."""
    grid = cd.FluidGrid((0, 0, 0), (4e-5, 2e-5, 2e-5), cells=(8, 4, 4))
    w = cd.Water(celsius=20, millimolar=10)
    with pytest.raises(ValueError, match="inlet = PressureOutlet on x-.*VelocityInlet"):
        cd.Fluid(
            grid, w, inlet=cd.bc.PressureOutlet("x-", 100.0), outlet=cd.bc.PressureOutlet("x+")
        )
    with pytest.raises(ValueError, match="outlet = VelocityInlet on x\\+"):
        cd.Fluid(grid, w, outlet=cd.bc.VelocityInlet("x+", 1e-3))  # type: ignore[arg-type]
    cd.Fluid(
        grid, w, inlet=cd.bc.PressureInlet("x-", 100.0), outlet=cd.bc.PressureOutlet("x+")
    ).step(1e-6)  # the valid set-up runs
    config = cd.Fluid(grid, w, outlet=cd.bc.PressureOutlet("x+")).config
    config["boundaries"] = [
        cd.bc.PressureOutlet("x-", 100.0).to_config(),
        cd.bc.PressureOutlet("x+").to_config(),
    ]
    with pytest.raises(ValueError, match="different pressures.*PressureInlet"):
        cd._core.Fluid(json.dumps(config), "[]")


def test_particles_leaving_through_an_open_face_are_deleted_and_counted() -> None:
    """A particle leaving through an open face stayed outside the domain, unmarked; now
    it is deleted and counted per face (3 m/s carries it ~2.8 µm against the drag, the
    face is 1 µm away)."""
    w = cd.Water(celsius=20, millimolar=100)
    sp = [cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))]
    dom = cd.Domain((0, 0, 0), (4e-5, 2e-5, 2e-5), (False, True, True))
    sim = cd.Simulation(medium=w, species=sp, domain=dom, dt=1e-9)
    sim.add_particles(
        "ps", [[3.9e-5, 1e-5, 1e-5], [2e-5, 1e-5, 1e-5]], velocities=[[3.0, 0, 0], [0, 0, 0]]
    )
    sim.run(until=2e-6)
    assert len(sim) == 1 and sim.escaped["x+"] == 1 and sum(sim.escaped.values()) == 1
    assert (sim.positions[:, 0] <= 4e-5).all()


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (
            lambda w, sp, dom: cd.Simulation(medium=w, species=["ps"], domain=dom, dt=1e-9),
            "species\\[0\\] = 'ps'",
        ),
        (
            lambda w, sp, dom: cd.Simulation(medium="water", species=sp, domain=dom, dt=1e-9),
            "medium = 'water'",
        ),
        (
            lambda w, sp, dom: cd.Simulation(medium=w, species=sp, domain=(0, 1), dt=1e-9),
            "domain = \\(0, 1\\)",
        ),
        (
            lambda w, sp, dom: cd.Simulation(medium=w, species=sp, domain=dom, walls=[1], dt=1e-9),
            "walls\\[0\\] = 1",
        ),
        (
            lambda w, sp, dom: cd.FluidGrid((0, 0, 0), (1e-5,) * 3, cells=(4.5, 4, 4)).to_config(),
            "cells\\[0\\] = 4.5",
        ),
    ],
)
def test_a_wrong_type_is_named(make: Any, message: str) -> None:
    """A string for a species, medium or domain gave a bare AttributeError from deep
    inside, and 4.5 cells silently became 4; now each names the parameter and what it
    takes."""
    w = cd.Water(celsius=20, millimolar=100)
    sp = [cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))]
    dom = cd.Domain((0, 0, 0), (2e-5, 2e-5, 2e-5), (True, True, True))
    with pytest.raises(ValueError, match=message):
        make(w, sp, dom)


def test_a_run_file_with_a_damaged_global_heap_is_refused_not_hung(
    tmp_path: Any, small_run: Any
) -> None:
    """The HDF5 library's global-heap decoder loops for ever on an empty object inside a
    collection (the fuzz suite's rare hang: flipped bytes in a run file's texts). Such a
    file is now refused, naming the heap, by every reader: the restart, ``cd.open`` and
    the resume. Run in a child process with a time limit: without the check it hangs."""
    import subprocess
    import sys

    good = small_run(3e-9, 1e-9)
    data = bytearray(good.read_bytes())
    heap = data.find(b"GCOL\x01\x00\x00\x00")
    assert heap > 0
    data[heap + 16 : heap + 32] = bytes(16)  # object 0 of size 0 where the first object was
    bad = tmp_path / "bad.h5"
    bad.write_bytes(bytes(data))
    script = (
        "import colloidem as cd\n"
        "for f in (cd.Simulation.from_checkpoint, cd.open, cd.simulation.stored_session):\n"
        "    try:\n"
        f"        f({str(bad)!r})\n"
        "        print('read')\n"
        "    except ValueError as e:\n"
        "        print('refused', 'global heap' in str(e))\n"
    )
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert r.stdout.split("\n")[:3] == ["refused True"] * 3, r.stdout + r.stderr
    cd.Simulation.from_checkpoint(good)  # the sound file reads
