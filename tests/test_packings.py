"""Packings from other codes: a LIGGGHTS data file with 3 % overlaps imports, relaxes
below 0.5 % of a radius and then runs without a blow-up; tables read; bad files and
mismatched sizes give errors naming the fault."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import colloidem as cd

A = 2.5e-6
L = 60e-6
OVERLAP = 0.03  # of a radius


def bed() -> tuple[np.ndarray, np.ndarray]:
    """Rows of 8 spheres pressed 3 % of a radius into each other along x, 3 rows deep and
    2 layers high, the bottom layer 3 % into the floor (z = 0): a bed as a softer code
    leaves it (positions, velocities)."""
    pitch = 2 * A - OVERLAP * A
    x = []
    for layer in range(2):
        for row in range(3):
            for k in range(8):
                x.append(
                    (
                        5e-6 + k * pitch,
                        10e-6 + row * 2.4 * A,
                        A - OVERLAP * A + layer * 2.4 * A,
                    )
                )
    x = np.array(x)
    v = np.zeros_like(x)
    v[:, 0] = 1e-4
    return x, v


def write_liggghts(path: Path, x: np.ndarray, v: np.ndarray) -> None:
    """A data file as LIGGGHTS' ``write_data`` writes it for ``atom_style granular``."""
    n = len(x)
    lines = [
        "LAMMPS data file via write_data, version LIGGGHTS-PUBLIC 3.8.0, timestep = 1000",
        "",
        f"{n} atoms",
        "1 atom types",
        "",
        f"0 {L:.16e} xlo xhi",
        f"0 {L:.16e} ylo yhi",
        f"0 {L:.16e} zlo zhi",
        "",
        "Atoms # granular",
        "",
    ]
    # ids out of order, as a parallel write leaves them
    for i in reversed(range(n)):
        lines.append(
            f"{i + 1} 1 {2 * A:.16e} 1050 {x[i, 0]:.16e} {x[i, 1]:.16e} {x[i, 2]:.16e} 0 0 0"
        )
    lines += ["", "Velocities", ""]
    for i in range(n):
        lines.append(f"{i + 1} {v[i, 0]:.16e} {v[i, 1]:.16e} {v[i, 2]:.16e} 0 0 0")
    path.write_text("\n".join(lines) + "\n")


def sim() -> cd.Simulation:
    def build(dt: float) -> cd.Simulation:
        ps = cd.Species("ps", diameter=2 * A, material=cd.materials.get("aps"))  # 3.6 GPa
        return cd.Simulation(
            medium=cd.Water(celsius=20, salt_molar=0.1),
            species=[ps],
            walls=[cd.walls.Plane((0, 0, 0), (0, 0, 1), cd.materials.get("pdms"))],
            domain=cd.Domain((0, 0, 0), (L, L, L), (True, True, False)),
            dt=dt,
        )

    return build(0.5 * build(1e-12).suggest_timestep()["stable"])


def test_liggghts_bed_with_three_percent_overlaps_relaxes_and_runs(tmp_path: Path) -> None:
    """The file's 3 % overlaps (particles and floor) come down below 0.5 %, checked on the
    positions independently of the engine's report, and the bed then stays at rest.
    Unrelaxed, the same bed explodes: its overlaps at 3.6 GPa throw particles apart at
    about 8 m/s within 500 steps (so the relaxation is what keeps it; checked)."""
    x, v = bed()
    path = tmp_path / "bed.data"
    write_liggghts(path, x, v)
    p = cd.packings.read_lammps_data(path)
    assert len(p) == len(x)
    np.testing.assert_allclose(p.positions, x, rtol=0, atol=1e-18)
    np.testing.assert_allclose(p.radii, A)
    assert p.velocities is not None
    np.testing.assert_allclose(p.velocities, v)
    assert p.max_overlap() == pytest.approx(OVERLAP, rel=1e-6)

    s = sim()
    ids, report = s.add_packing(p, "ps", max_overlap=0.05, relax_to=0.005)
    assert len(ids) == len(x)
    assert report is not None
    assert report["initial_max_overlap"] == pytest.approx(OVERLAP, rel=1e-3)
    assert report["final_max_overlap"] <= 0.005
    relaxed = cd.packings.Packing(
        positions=s.positions, radii=np.full(len(s), A), types=np.ones(len(s), np.int64)
    )
    assert relaxed.max_overlap() <= 0.005 + 1e-9
    assert s.positions[:, 2].min() >= A * (1 - 0.005) - 1e-12  # the floor
    # velocities kept; no particle moved farther than its row's seven overlaps add up to
    np.testing.assert_allclose(s.velocities, v)
    assert report["max_displacement"] < 7.5 * OVERLAP * A
    s.step(500)
    assert np.abs(s.velocities).max() < 2e-4  # at rest but for the file's 0.1 mm/s

    raw = sim()
    raw.add_particles("ps", p.positions, p.velocities, max_overlap=0.05)
    raw.step(500)
    assert np.abs(raw.velocities).max() > 1.0  # the stored elastic energy explodes the bed


def test_relaxation_that_cannot_reach_its_target_says_so_and_keeps_the_packing() -> None:
    x, v = bed()
    s = sim()
    s.add_particles("ps", x, v, max_overlap=0.05)
    before = s.positions.copy()
    with pytest.raises(ValueError, match="max_iterations"):
        s.relax_overlaps(0.005, max_iterations=3)
    np.testing.assert_array_equal(s.positions, before)
    with pytest.raises(ValueError, match="max_overlap"):
        s.add_particles("ps", x + 1e-6, max_overlap=0.6)


def test_tables_and_bad_files(tmp_path: Path) -> None:
    x, _ = bed()
    csv = tmp_path / "bed.csv"
    np.savetxt(
        csv,
        np.column_stack([x, np.full(len(x), 2 * A)]),
        delimiter=",",
        header="x,y,z,diameter",
        comments="",
    )
    p = cd.packings.read_table(csv)
    np.testing.assert_allclose(p.positions, x)
    np.testing.assert_allclose(p.radii, A)
    npy = tmp_path / "bed.npy"
    np.save(npy, x)
    with pytest.raises(ValueError, match="radius"):
        cd.packings.read_table(npy)
    q = cd.packings.read_table(npy, radius=A)
    np.testing.assert_allclose(q.radii, A)

    wrong = cd.packings.read_table(npy, radius=2 * A)
    with pytest.raises(ValueError, match="radii"):
        sim().add_packing(wrong, "ps")
    with pytest.raises(ValueError, match="no species for the file's particle types"):
        sim().add_packing(q, {7: "ps"})

    bad = tmp_path / "bad.data"
    bad.write_text("LAMMPS data file\n\n3 atoms\n\nAtoms # granular\n\n1 1 5e-6 1050 0 0 0\n")
    with pytest.raises(ValueError, match="the header says 3 atoms"):
        cd.packings.read_lammps_data(bad)
    with pytest.raises(ValueError, match="no such file"):
        cd.packings.read_lammps_data(tmp_path / "none.data")
