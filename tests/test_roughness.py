"""Rough walls (``cd.roughness``): surface element integration over a wall's heights, over
placements of the sphere, against the smooth wall."""

from __future__ import annotations

import numpy as np
import pytest

import colloidem as cd

SEI = cd.XDLVO(integration="surface_element")
A = 2.1e-6


def test_a_flat_height_map_is_the_smooth_wall() -> None:
    """A map of zeros gives the smooth surface-element profile at every placement, to
    rounding (the wall's correction is summed only where it has height): the plumbing,
    the same separations and laws as the smooth path and no contact offset. The next test
    is the one that tells rough from smooth."""
    w = cd.Water(celsius=20, millimolar=10)
    flat = cd.roughness.HeightMap(np.zeros((8, 8)), spacing=20e-9)
    rough = cd.roughness.profile(
        "cps", "pa", w, radius=A, surface=flat, interactions=SEI, placements=3, points=64
    )
    smooth = cd.profile("cps", "pa", w, radius=A, interactions=SEI, points=64)
    np.testing.assert_allclose(rough.distance, smooth.distance, rtol=1e-12)
    for row in rough.energy:
        np.testing.assert_allclose(row, smooth.energy, rtol=1e-9)
    np.testing.assert_array_equal(rough.touch, 0.0)
    assert np.allclose(rough.barrier_kT, smooth.barrier_kT, rtol=1e-6)


def test_asperities_lower_the_barrier_and_the_bond() -> None:
    """Protrusions of 20 nm at 2e13 per m² hold the sphere's bulk off the wall: against
    the smooth polyamide wall's barrier of 1102 kT (CPS, 10 mM), most placements have
    none and their mean (none counted as 0) is below half of it; against PDMS in 100 mM
    the largest attractive force falls from 8.2e-7 N to about 1e-8 N (placements 8e-9 to
    1.6e-8) — the reductions Hoek and Elimelech (2003) report for rough membranes. The
    same seeds give the same numbers; another placement seed other placements. Seen
    failing with the separations taken from the base plane instead of from first contact
    (the sphere then sinks among the asperities and the bond force is twice the smooth
    wall's)."""
    bumps = cd.roughness.Asperities(radius=20e-9, density=2e13, seed=1)
    w10 = cd.Water(celsius=20, millimolar=10)
    smooth = cd.profile("cps", "pa", w10, radius=A, interactions=SEI, points=100)
    rough = cd.roughness.profile(
        "cps", "pa", w10, radius=A, surface=bumps, interactions=SEI, placements=8, points=60
    )
    barrier = np.nan_to_num(rough.barrier_kT, nan=0.0)
    assert smooth.barrier_kT is not None and smooth.barrier_kT > 1000
    assert barrier.mean() < 0.5 * smooth.barrier_kT
    assert np.all(rough.touch > 0)  # the sphere rests on asperities

    w100 = cd.Water(celsius=20, millimolar=100)
    smooth_pw = cd.profile("aps", "pdms", w100, radius=A, interactions=SEI, points=100)
    kwargs = dict(surface=bumps, interactions=SEI, placements=8, points=60)
    pw = cd.roughness.profile("aps", "pdms", w100, radius=A, **kwargs)  # type: ignore[arg-type]
    assert pw.bond_force.max() < 0.1 * smooth_pw.max_attractive_force
    again = cd.roughness.profile("aps", "pdms", w100, radius=A, **kwargs)  # type: ignore[arg-type]
    np.testing.assert_array_equal(again.energy, pw.energy)
    other = cd.roughness.profile("aps", "pdms", w100, radius=A, seed=5, **kwargs)  # type: ignore[arg-type]
    assert not np.array_equal(other.placements, pw.placements)
    s = pw.summary()
    assert s["bond_force_min"] <= s["bond_force_mean"] <= s["bond_force_max"]
    assert "RoughProfile(8 placements" in repr(pw)


def test_rough_walls_refuse_what_they_cannot_integrate() -> None:
    w = cd.Water(celsius=20, millimolar=10)
    bumps = cd.roughness.Asperities(radius=20e-9, density=2e13)
    steric = cd.XDLVO(steric=(1e-20, 1e-9, 6.0))
    with pytest.raises(ValueError, match="steric"):
        cd.roughness.profile("cps", "pa", w, radius=A, surface=bumps, interactions=steric)
    with pytest.raises(ValueError, match="asperity density"):
        cd.roughness.profile("cps", "pa", w, radius=A, surface=cd.roughness.Asperities(20e-9, 1e16))
    with pytest.raises(ValueError, match="square"):
        cd.roughness.HeightMap(np.zeros((3, 4)), spacing=1e-9).to_config()
    with pytest.raises(ValueError, match="placements"):
        cd.roughness.profile("cps", "pa", w, radius=A, surface=bumps, placements=0)


def test_charge_patches_lower_the_barrier_with_their_coverage() -> None:
    """Patches of the opposite sign (−30 mV, 20 nm) on the polyamide wall (+21.5 mV at
    10 mM; the CPS particle +65.5 mV) open holes in the barrier of the uniform wall
    (1102 kT): over 12 placements the mean barrier (none counted as 0) is about 720 kT at
    10 % coverage (275 to 1002) and about 150 kT at 30 % (a third of the placements with
    none), while patches of the wall's sign and more charge (+60 mV) raise it. Checked to
    fail with the patches' potential ignored (every placement then has the uniform
    barrier). Patches of the wall's own potential give the uniform wall to round-off
    (``crates/core/src/colloid/patchy.rs``)."""
    w = cd.Water(celsius=20, millimolar=10)
    smooth = cd.profile("cps", "pa", w, radius=A, interactions=SEI, points=100)
    assert smooth.barrier_kT is not None and smooth.barrier_kT > 1000

    def mean_barrier(fraction: float, zeta: float) -> float:
        patches = cd.roughness.Patches(radius=20e-9, fraction=fraction, zeta=zeta, seed=2)
        p = cd.roughness.profile(
            "cps", "pa", w, radius=A, surface=patches, interactions=SEI, placements=12, points=60
        )
        np.testing.assert_array_equal(p.touch, 0.0)  # a flat wall
        return float(np.nan_to_num(p.barrier_kT, nan=0.0).mean())

    low, high = mean_barrier(0.1, -30e-3), mean_barrier(0.3, -30e-3)
    assert high < 0.3 * smooth.barrier_kT < low < 0.8 * smooth.barrier_kT
    assert mean_barrier(0.1, 60e-3) > smooth.barrier_kT
    with pytest.raises(ValueError, match="patch fraction"):
        mean_barrier(0.99, -30e-3)
