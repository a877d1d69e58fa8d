"""The public API's surface: what ``from colloidem import *`` brings, the time-step bounds
before a ``dt``, readable reprs, and the typed shapes of the fixed-layout results."""

from __future__ import annotations

import builtins
import typing
from pathlib import Path
from typing import Any

import pytest

import colloidem as cd
from colloidem import reports

A = 2.1e-6


def test_star_import_leaves_the_builtin_open() -> None:
    namespace: dict[str, Any] = {}
    exec("from colloidem import *", namespace)
    assert namespace.get("open", builtins.open) is builtins.open
    assert "open" not in cd.__all__ and callable(cd.open)
    missing = [name for name in cd.__all__ if not hasattr(cd, name)]
    assert not missing, missing
    assert {"Simulation", "suggest_timestep", "profile"} <= set(namespace)


def setup(**changes: Any) -> dict[str, Any]:
    """The keywords of a small simulation: PS over a PDMS floor, without ``dt``."""
    ps = cd.materials.get("aps").with_(young=3.6e9, poisson=0.45, density=1000)
    return {
        "medium": cd.Water(celsius=20, salt_molar=0.1),
        "species": [cd.Species("ps", diameter=2 * A, material=ps)],
        "walls": [
            cd.walls.Plane(point=(0, 0, 0), normal=(0, 0, 1), material=cd.materials.get("pdms"))
        ],
        "domain": cd.Domain((0, 0, 0), (40e-6, 40e-6, 40e-6), periodic=(True, True, False)),
        "interactions": cd.XDLVO(),
    } | changes


def test_suggest_timestep_needs_no_dt() -> None:
    """The bounds of a configuration before it has a step equal those of the simulation
    built with one, so the suggestion can choose the step; a ``dt`` given along is not
    used; the report has the keys of :class:`colloidem.reports.TimestepReport`."""
    report = cd.suggest_timestep(**setup(), speed=0.05)
    assert set(report) == set(typing.get_type_hints(reports.TimestepReport))
    assert report["suggested"] < report["stable"]
    sim = cd.Simulation(**setup(), dt=0.5 * report["suggested"])
    assert sim.suggest_timestep(0.05) == report
    assert cd.suggest_timestep(**setup(dt=1.0), speed=0.05) == report
    with pytest.raises(ValueError, match="out of range"):
        cd.Simulation(**setup(), dt=10 * report["stable"])


def test_typed_results_have_the_runtime_keys() -> None:
    sim = cd.Simulation(**setup(), dt=1e-10)
    sim.add_particles("ps", positions=[(20e-6, 20e-6, 10e-6)])
    sim.step(5)
    assert set(sim.timings) == set(typing.get_type_hints(reports.Timings))
    p = cd.profile("aps", "pdms", cd.Water(celsius=20, millimolar=50), radius=A, points=300)
    assert set(p.summary()) == set(typing.get_type_hints(reports.ProfileSummary))


def test_fluid_observables_have_the_typed_keys() -> None:
    water = cd.Water(celsius=20, salt_molar=0.1)
    cells = (4, 4, 4)
    hi = (40e-6, 40e-6, 40e-6)
    fluid = cd.Fluid(cd.FluidGrid((0, 0, 0), hi, cells), water)
    sim = cd.Simulation(
        medium=water,
        species=[cd.Species("s", diameter=10e-6, material=cd.materials.get("aps"))],
        domain=cd.Domain((0, 0, 0), hi),
        dt=1e-6,
        allow_unstable_dt=True,
        fluid=fluid,
        coupling=cd.Coupling(every=5, drag="stokes"),
    )
    sim.step(10)
    obs = sim.fluid_observables()
    assert obs is not None
    assert set(obs) == set(typing.get_type_hints(reports.FluidObservables))


def test_reprs_name_the_object_and_its_parameters_with_units(tmp_path: Path) -> None:
    """No public object shows as ``<... object at 0x...>``; each repr names its class and
    key parameters with units."""
    pdms = cd.materials.get("pdms")
    geom = cd.geometry.single_pore(wall=pdms)
    water = cd.Water(celsius=20, millimolar=10)
    sim = cd.Simulation(**setup(), dt=1e-10)
    sim.add_particles("ps", positions=[(20e-6, 20e-6, A * 1.0001)])
    sim.run(until=2e-9, output=cd.Output(tmp_path / "run.h5", every=1e-9), progress=False)
    expected = {
        "Water(": water,
        "Material('pdms'": pdms,
        "XDLVO(": cd.XDLVO(),
        "Plane(point=(0, 0, 0) µm": geom.walls[0],
        "Box(lo=": geom.walls[2],
        "Pillar(axis=2": cd.walls.Pillar((1e-5, 1e-5), 2e-6, 0, 2e-5, pdms),
        "Cylinder(base=": cd.walls.Cylinder((0, 0, 0), (0, 0, 1), 1e-5, 2e-5, pdms),
        "Geometry('single_pore'": geom,
        "FluidGrid(lo=": geom.fluid_grid(10e-6),
        "Fluid(FluidGrid": geom.fluid(water, 10e-6, velocity=1e-3),
        "Coupling(every=100 DEM steps": cd.Coupling(),
        "PorousZone(": cd.PorousZone((0, 0, 0), (1e-5, 1e-5, 1e-6), 2.4e9),
        "VelocityInlet('x-', 0.001 m/s)": cd.bc.VelocityInlet("x-", 1e-3),
        "Uniform(velocity=": cd.flows.Uniform((1e-3, 0, 0)),
        "Run(": cd.open(tmp_path / "run.h5"),
        "Profile(aps–pdms sphere-plate": cd.profile("aps", "pdms", water, radius=A, points=300),
        "ContactGraph(1 particles": sim.contacts(),
    }
    units = {"µm", "nm", "m/s", "Pa", "kT", "J", " s", "1/m", " V", "steps"}
    for start, obj in expected.items():
        text = repr(obj)
        assert text.startswith(start), (start, text)
        assert " at 0x" not in text
        if not start.startswith("ContactGraph"):
            assert any(u in text for u in units), text
    assert "frames" in repr(expected["Run("]) and len(repr(expected["Run("])) < 200
