"""HDF5 written from Rust (hdf5-metno, static HDF5) and read back with h5py."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

import colloidem as cd


def test_profile_round_trip(tmp_path: Path) -> None:
    w = cd.Water(celsius=20, salt_molar=0.1)
    p = cd.profile("aps", "pdms", w, radius=2.1e-6, points=500)
    path = tmp_path / "profile.h5"
    p.save(path)
    with h5py.File(path, "r") as f:
        assert f.attrs["units"] == "SI"
        assert int(f.attrs["format_version"]) == 1
        assert f.attrs["colloidem_version"] == cd.__version__
        config = json.loads(f["config"][()].decode())
        assert config["radius"] == 2.1e-6
        assert config["medium"]["salt"] == pytest.approx(100.0)
        g = f["profile"]
        np.testing.assert_array_equal(g["distance"][:], p.distance)
        np.testing.assert_array_equal(g["energy"][:], p.energy)
        np.testing.assert_array_equal(g["force"][:], p.force)
        assert g["force"].attrs["unit"] == "N"
        assert set(g["components"]) == set(p.components)
        np.testing.assert_array_equal(g["components/ab/energy"][:], p.components["ab"][0])
        assert g.attrs["max_attractive_force"] == p.max_attractive_force
        if p.barrier is None:
            assert np.isnan(g.attrs["barrier_kT"])
        else:
            assert g.attrs["barrier_kT"] == pytest.approx(p.barrier_kT)


def test_unwritable_path_is_os_error(tmp_path: Path) -> None:
    p = cd.profile("aps", "pdms", cd.Water(celsius=20, salt_molar=0.1), radius=2.1e-6, points=100)
    with pytest.raises(OSError, match="no_such_dir"):
        p.save(tmp_path / "no_such_dir" / "x.h5")


def _datasets(g: h5py.Group) -> list[h5py.Dataset]:
    out: list[h5py.Dataset] = []
    g.visititems(lambda _, obj: out.append(obj) if isinstance(obj, h5py.Dataset) else None)
    return out


def test_run_file_units_and_xdmf_fields(tmp_path: Path) -> None:
    """A small run with events: every numeric dataset of the file carries a ``unit``;
    the XDMF lists, per frame, every per-particle dataset (``position`` as the points, the
    others as attributes, ``attached`` and ``cluster`` included), each pointing at a
    dataset of the XDMF's shape; :attr:`Run.units` has the tables' units."""
    import xml.etree.ElementTree as ET

    a = 2.1e-6
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, salt_molar=0.1),
        species=[cd.Species("ps", diameter=2 * a, material=cd.materials.get("aps"))],
        walls=[
            cd.walls.Plane(point=(0, 0, 0), normal=(0, 0, 1), material=cd.materials.get("pdms"))
        ],
        domain=cd.Domain(lo=(0, 0, 0), hi=(20e-6, 20e-6, 20e-6), periodic=(True, True, False)),
        dt=2e-10,
        events=cd.Events(every=50, bond_gap=5e-9, wall_gap=5e-9),
    )
    sim.add_particles("ps", positions=[(5e-6, 5e-6, a * 1.0001), (15e-6, 15e-6, 10e-6)])
    path = tmp_path / "run.h5"
    sim.run(until=4e-8, output=cd.Output(path, every=2e-8), progress=False)
    with h5py.File(path, "r") as f:
        numeric = [d for d in _datasets(f) if d.dtype.kind != "O"]
        assert len(numeric) > 30
        missing = [d.name for d in numeric if "unit" not in d.attrs]
        assert not missing, missing
        assert f["frames/000000/particles/velocity"].attrs["unit"] == "m/s"
        assert f["checkpoint/f"].attrs["unit"] == "N"
        root = ET.parse(tmp_path / "run.xdmf").getroot()
        frames = [g for g in root.iter("Grid") if g.get("GridType") == "Uniform"]
        assert len(frames) == len(f["frames"]) == 3
        for grid in frames:
            particles = f[f"frames/{grid.get('Name')}/particles"]
            names = {a.get("Name") for a in grid.findall("Attribute")}
            assert names == set(particles) - {"position"}, names
            assert {"id", "species", "attached", "cluster", "coordination"} <= names
            for item in grid.iter("DataItem"):
                dataset = (item.text or "").split(":", 1)[1]
                dims = tuple(int(d) for d in item.get("Dimensions", "").split())
                assert f[dataset].shape == dims, dataset
        assert int(particles["attached"][:].sum()) == 1  # the particle on the floor
    run = cd.open(path)
    assert run.units["series/kinetic_energy"] == "J"
    assert run.units["series/n_attached"] == "1"
