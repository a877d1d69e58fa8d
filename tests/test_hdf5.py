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
