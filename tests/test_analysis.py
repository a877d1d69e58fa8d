"""The analysis layer and the event log from Python: constructed states with known
answers, slab profiles of an FCC packing, solid fractions, events in a run, in the HDF5
file and after a restart, bad input."""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest

import colloidem as cd

A = 2.1e-6


def pdms() -> cd.Material:
    return cd.materials.get("pdms")


def floor() -> cd.walls.Plane:
    return cd.walls.Plane(point=(0, 0, 0), normal=(0, 0, 1), material=pdms())


def constructed() -> tuple[np.ndarray, float]:
    """A chain of three touching the floor (0, 1, 2), a free pair (3, 4), a single on the
    floor (5)."""
    x = np.array(
        [
            (20e-6, 20e-6, A),
            (20e-6, 20e-6, 3 * A),
            (20e-6, 20e-6 + 2 * A, 3 * A),
            (60e-6, 60e-6, 20e-6),
            (60e-6 + 2 * A, 60e-6, 20e-6),
            (90e-6, 30e-6, A),
        ]
    )
    return x, A


def test_attached_set_clusters_and_backwash_efficiency() -> None:
    x, a = constructed()
    domain = cd.Domain(lo=(0, 0, 0), hi=(120e-6, 120e-6, 60e-6), periodic=(True, True, False))
    g = cd.analysis.contacts(x, a, domain=domain, walls=[floor()])
    np.testing.assert_array_equal(g.pairs, [[0, 1], [1, 2], [3, 4]])
    np.testing.assert_array_equal(g.wall_pairs, [[0, 0], [5, 0]])
    np.testing.assert_array_equal(g.attached, [True, True, True, False, False, True])
    np.testing.assert_array_equal(g.clusters, [0, 0, 0, 3, 3, 5])
    np.testing.assert_array_equal(g.cluster_labels, [0, 3, 5])
    np.testing.assert_array_equal(g.cluster_sizes, [3, 2, 1])
    np.testing.assert_array_equal(g.coordination, [1, 2, 1, 1, 1, 0])
    np.testing.assert_allclose(g.coordination_histogram(), [1 / 6, 4 / 6, 1 / 6])
    assert (g.n_attached, g.n_clusters) == (4, 2)
    # the same state after a backwash removed the chain: one attached particle of four
    rest = cd.analysis.contacts(x[3:], a, domain=domain, walls=[floor()], ids=[3, 4, 5])
    np.testing.assert_array_equal(rest.clusters, [3, 3, 5])
    eta = cd.analysis.backwash_efficiency([g.n_attached, rest.n_attached])
    np.testing.assert_array_equal(eta, [0.0, 0.75])


def test_fcc_slab_profiles() -> None:
    """Periodic FCC of touching spheres with lattice constant = slab width (5 µm): every
    slab holds whole lattice periods, so the expected values are exact (tolerance 1e-9,
    rounding)."""
    a = 5e-6
    d = a / math.sqrt(2)
    cells = 4
    basis = np.array([(0, 0, 0), (0.5, 0.5, 0), (0.5, 0, 0.5), (0, 0.5, 0.5)])
    grid = np.array([(i, j, k) for i in range(cells) for j in range(cells) for k in range(cells)])
    x = ((grid[:, None, :] + basis[None, :, :]).reshape(-1, 3) + 0.25) * a
    side = cells * a
    domain = cd.Domain(lo=(0, 0, 0), hi=(side, side, side), periodic=(True, True, True))
    g = cd.analysis.contacts(x, d / 2, domain=domain)
    assert (g.coordination == 12).all()
    p = cd.analysis.slab_profiles(x, d / 2, g, axis=2, lo=0.0, hi=side)
    np.testing.assert_allclose(p["centre"], (np.arange(cells) + 0.5) * a)
    np.testing.assert_allclose(p["coordination"], 12, rtol=1e-12)
    np.testing.assert_allclose(p["contact_distance"], d, rtol=1e-9)
    np.testing.assert_allclose(p["solid_fraction"], math.pi / (3 * math.sqrt(2)), rtol=1e-9)
    assert p["solid_fraction"][0] == pytest.approx(0.7405, abs=1e-4)
    # the whole box: the slab method along z, and a box not spanning it agrees
    phi, method = cd.analysis.solid_fraction_method(x, d / 2, (0, 0, 0), (side,) * 3, domain)
    assert method.startswith("slab along axis")  # all three axes are periodic
    assert phi == pytest.approx(math.pi / (3 * math.sqrt(2)), rel=1e-9)
    box, method = cd.analysis.solid_fraction_method(x, d / 2, (0, 0, 0), (a, a, a), domain)
    assert method == "box"
    assert box == pytest.approx(math.pi / (3 * math.sqrt(2)), rel=1e-9)


def test_solid_fraction_of_sphere_pieces() -> None:
    # a unit sphere centred on a box corner: one eighth inside
    phi = cd.analysis.solid_fraction([[0.0, 0.0, 0.0]], 1.0, (0, 0, 0), (2, 2, 2))
    assert phi * 8 == pytest.approx(4 / 3 * math.pi / 8, rel=1e-12)


def chain_split_sim(**events: object) -> cd.Simulation:
    """Four spheres in a touching row along x far from the floor; the right two move
    away at 0.1 m/s (the bond of 1 nm breaks after 50 steps); one more sphere, 2 nm above
    the floor, approaches it at 1 cm/s while sliding along it (attaches after ≈ 500
    steps, touches after 1000)."""
    ps = cd.materials.get("aps")
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, salt_molar=0.1),
        species=[cd.Species("ps", diameter=2 * A, material=ps)],
        walls=[floor()],
        domain=cd.Domain(lo=(0, 0, 0), hi=(120e-6, 120e-6, 60e-6), periodic=(True, True, False)),
        dt=2e-10,
        events=cd.Events(every=10, bond_gap=1e-9, wall_gap=1e-9, **events),  # type: ignore[arg-type]
    )
    x = np.array([(20e-6 + 2 * A * k, 60e-6, 30e-6) for k in range(4)])
    v = np.array([(0.0, 0.0, 0.0)] * 2 + [(0.1, 0.0, 0.0)] * 2)
    sim.add_particles("ps", x, v)
    sim.add_particles("ps", [(90e-6, 30e-6, A + 2e-9)], [(1e-2, 0.0, -0.01)])
    return sim


def test_split_cluster_gives_exactly_one_break_event() -> None:
    sim = chain_split_sim()
    sim.step(600)
    ev = sim.events()
    breaks = ev[ev["kind"] == "cluster_break"]
    assert len(breaks) == 1
    assert (breaks["particle"][0], breaks["other"][0]) == (0, 2)
    assert math.isnan(breaks["gap"][0])
    # the falling sphere attached (primary: no barrier without colloid forces) and glides
    kinds = list(ev["kind"])
    assert kinds.count("attach_primary") == 1 and kinds.count("glide") == 1
    att = ev[ev["kind"] == "attach_primary"][0]
    assert (att["particle"], att["other"]) == (4, 0) and att["gap"] <= 1e-9
    counts = cd.analysis.event_counts(ev)
    assert counts["cluster_break"] == 1 and counts["detach"] == 0
    binned = cd.analysis.event_counts(ev, bins=[0.0, 6e-8, 1.2e-7])
    assert binned["cluster_break"].sum() == 1 and len(binned["edges"]) == 3
    g = sim.contacts()
    assert g.n_clusters == 2 and g.n_attached == 1
    np.testing.assert_array_equal(g.clusters, [0, 0, 2, 2, 4])


def assert_same_events(a: np.ndarray, b: np.ndarray) -> None:
    """Field by field, bit for bit (NaN gaps compare equal)."""
    assert a.dtype == b.dtype and len(a) == len(b)
    for field in a.dtype.names or ():
        np.testing.assert_array_equal(a[field], b[field])


def test_events_in_the_file_and_identical_after_restart(tmp_path: Path) -> None:
    straight = chain_split_sim()
    straight.run(until=600 * 2e-10, output=cd.Output(tmp_path / "all.h5", every=4e-8))
    first = chain_split_sim()
    first.run(until=250 * 2e-10, output=cd.Output(tmp_path / "a.h5", every=4e-8))
    resumed = cd.Simulation.from_checkpoint(tmp_path / "a.h5")
    resumed.run(until=600 * 2e-10, output=cd.Output(tmp_path / "b.h5", every=4e-8))
    assert_same_events(resumed.events(), straight.events())
    logged = cd.analysis.read_events(tmp_path / "all.h5")
    assert_same_events(logged, straight.events())
    # each file logs the events of its own run; together they are the whole log
    both = np.concatenate(
        [cd.analysis.read_events(tmp_path / "a.h5"), cd.analysis.read_events(tmp_path / "b.h5")]
    )
    assert_same_events(both, straight.events())
    with h5py.File(tmp_path / "all.h5") as f:
        names = f["events/kind"].attrs["names"]
        assert str(names).split(",")[4] == "cluster_break"
        n_frames = len(f["series/time"])
        assert len(f["series/n_attached"]) == len(f["series/n_clusters"]) == n_frames
        last = f["frames"][sorted(f["frames"])[-1]]["particles"]
        np.testing.assert_array_equal(last["cluster"][:], [0, 0, 2, 2, 4])
        np.testing.assert_array_equal(last["attached"][:], [0, 0, 0, 0, 1])
        np.testing.assert_array_equal(last["coordination"][:], [1, 1, 1, 1, 0])
        assert f["series/n_attached"][-1] == 1 and f["series/n_clusters"][-1] == 2


def test_live_contacts_use_profile_defaults() -> None:
    sim = chain_split_sim()
    g = sim.contacts()  # the event spec's gaps (1 nm)
    np.testing.assert_array_equal(g.pairs, [[0, 1], [1, 2], [2, 3]])
    assert sim.contacts(bond_gap=0.0).pairs.shape == (3, 2)
    assert len(sim.events()) == 0


def test_bad_input_is_refused_with_the_parameter() -> None:
    x, a = constructed()
    with pytest.raises(ValueError, match="bond_gap"):
        cd.analysis.contacts(x, a, bond_gap=-1e-9)
    with pytest.raises(ValueError, match="positions"):
        cd.analysis.contacts(np.zeros((3, 2)), a)
    with pytest.raises(ValueError, match="radii"):
        cd.analysis.contacts(x, -a)
    with pytest.raises(ValueError, match="events.every"):
        cd.Events(every=0).to_config()
    with pytest.raises(ValueError, match="glide_speed"):
        cd.Events(glide_speed=0.0).to_config()
    g = cd.analysis.contacts(x, a)
    with pytest.raises(ValueError, match="width"):
        cd.analysis.slab_profiles(x, a, g, lo=0.0, hi=1e-5, width=0.0)
    with pytest.raises(ValueError, match="n_attached"):
        cd.analysis.backwash_efficiency([0.0, 1.0])
    with pytest.raises(ValueError, match="region"):
        cd.analysis.solid_fraction(x, a, (0, 0, 1), (1, 1, 0))
    with pytest.raises(ValueError, match="bins"):
        cd.analysis.event_counts(np.zeros(0, dtype=cd.analysis.EVENT_DTYPE), bins=[1.0, 0.0])


def test_wilson_interval_and_the_attributed_share() -> None:
    """The Wilson score interval against hand-computed values (5 of 10: 0.2366–0.7634 at
    95 %; none of 0: the whole range), and the share of wall attachments into the primary
    minimum that followed a contact: a secondary attachment, an attachment through a
    particle (other = −1) and a later detach are not counted."""
    from colloidem import analysis

    lo, hi = analysis.wilson_interval(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)
    assert analysis.wilson_interval(0, 0) == (0.0, 1.0)
    table = analysis.events_table(
        {
            "time": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            "step": [1, 2, 3, 4, 5, 6],
            "kind": [0, 0, 7, 1, 0, 2],
            "particle": [1, 2, 3, 4, 5, 1],
            "other": [0, 0, 1, 0, -1, -1],
            "gap": [np.nan] * 6,
            "partner": [9, -1, 8, 7, 6, -1],
            "partner_time": [0.5, np.nan, 2.5, 3.5, 4.5, np.nan],
        }
    )
    assert list(table["kind"][:3]) == ["attach_primary", "attach_primary", "secondary_to_primary"]
    a = analysis.attributed(table)
    assert (a["n"], a["caused"], a["fraction"]) == (3, 2, pytest.approx(2 / 3))
    assert a["interval"] == pytest.approx(analysis.wilson_interval(2, 3))
    # a log written before attachments were attributed reads with no causes
    old = analysis.events_table(
        {k: table[k] for k in ("time", "step", "particle", "other", "gap")} | {"kind": [0] * 6}
    )
    assert (old["partner"] == -1).all() and np.isnan(old["partner_time"]).all()
