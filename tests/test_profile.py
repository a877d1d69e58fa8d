"""The profile inspector against hand-written formulas (SPEC §2) and its derived values."""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest

import colloidem as cd

E = 1.602176634e-19
K_B = 1.380649e-23
EPS0 = 8.8541878128e-12
A_PS = 2.1e-6


def ohshima(psi: float, kappa: float, a: float, t: float) -> float:
    tt = math.tanh(E * psi / (4 * K_B * t))
    return 8 * tt / (1 + math.sqrt(1 - (2 * kappa * a + 1) / (kappa * a + 1) ** 2 * tt**2))


def test_dlvo_sphere_plate_matches_formula() -> None:
    # study-2 style inputs: ζ_PS = −37 mV, ζ_PDMS = −23 mV, A = 0.6e-20 J, 100 mM, 20 °C
    w = cd.Water(celsius=20, salt_molar=0.1)
    ps = cd.materials.get("aps").with_(zeta=-37e-3)
    pdms = cd.materials.get("pdms").with_(zeta=-23e-3)
    p = cd.profile(ps, pdms, w, radius=A_PS, hamaker=0.6e-20, families=("vdw", "edl"))
    kappa = 1 / w.debye_length
    t = w.temperature
    pre = 4 * math.pi * EPS0 * w.permittivity * A_PS * (K_B * t / E) ** 2
    ys, yp = ohshima(-37e-3, kappa, A_PS, t), 4 * math.tanh(E * -23e-3 / (4 * K_B * t))
    d = p.distance
    expected = -0.6e-20 * A_PS / (6 * d) + pre * ys * yp * np.exp(-kappa * d)
    np.testing.assert_allclose(p.energy, expected, rtol=1e-10)
    assert set(p.components) == {"vdw", "edl"}
    assert p.hamaker == 0.6e-20


def test_acid_base_sphere_sphere_matches_formula() -> None:
    w = cd.Water(celsius=20, salt_molar=0.05)
    aps = cd.materials.get("aps")
    p = cd.profile(aps, aps, w, radius=A_PS, geometry="sphere-sphere", families=("ab",))
    # ΔG_AB(131) from van Oss with γ_PS = (0.57, 5.27), γ_water(20 °C) = (25.2956, 25.7535) mJ/m²
    gp, gm = 0.57e-3, 5.27e-3
    wp, wm = w.surface_tension[1], w.surface_tension[2]
    dg = 2 * (
        math.sqrt(wp) * (2 * math.sqrt(gm) - math.sqrt(wm))
        + math.sqrt(wm) * (2 * math.sqrt(gp) - math.sqrt(wp))
        - 2 * math.sqrt(gp * gm)
    )
    assert p.parameters["delta_g_ab"] == pytest.approx(dg, rel=1e-12)
    lam, d0 = 0.6e-9, 0.158e-9
    expected = math.pi * A_PS * lam * dg * np.exp((d0 - p.distance) / lam)
    np.testing.assert_allclose(p.energy, expected, rtol=1e-10)


def test_components_sum_and_force_is_minus_gradient() -> None:
    w = cd.Water(celsius=20, salt_molar=0.05)
    p = cd.profile("aps", "pdms", w, radius=A_PS, points=20000)
    total_w = sum(c[0] for c in p.components.values())
    total_f = sum(c[1] for c in p.components.values())
    np.testing.assert_allclose(p.energy, total_w, rtol=1e-12, atol=1e-30)
    np.testing.assert_allclose(p.force, total_f, rtol=1e-12, atol=1e-30)
    # central differences on the log grid; relative to the force scale
    f_num = -np.gradient(p.energy, p.distance)
    scale = np.abs(p.force).max()
    assert np.abs(f_num[1:-1] - p.force[1:-1]).max() < 1e-3 * scale


def test_barrier_and_secondary_minimum_are_the_extrema() -> None:
    w = cd.Water(celsius=20, salt_molar=0.1)
    ps = cd.materials.get("aps").with_(zeta=-37e-3)
    pdms = cd.materials.get("pdms").with_(zeta=-23e-3)
    p = cd.profile(ps, pdms, w, radius=A_PS, hamaker=0.6e-20, families=("vdw", "edl"))
    kt = p.thermal_energy
    i = int(np.argmax(p.energy))
    assert 0 < i < len(p.distance) - 1
    assert p.barrier_kT == pytest.approx(p.energy[i] / kt, rel=1e-3)
    assert p.barrier_distance == pytest.approx(p.distance[i], rel=5e-3)
    j = i + int(np.argmin(p.energy[i:]))
    assert p.secondary_minimum_kT == pytest.approx(p.energy[j] / kt, rel=1e-3)
    assert p.secondary_minimum_kT < 0 < p.barrier_kT
    assert p.primary_minimum_kT == pytest.approx(p.energy[0] / kt, rel=1e-9)
    # bond strength: largest attraction, and the Stokes speed that would supply it
    assert p.max_attractive_force == pytest.approx(-p.force.min(), rel=1e-12)
    assert p.stokes_velocity == pytest.approx(
        p.max_attractive_force / (6 * math.pi * w.viscosity * A_PS), rel=1e-12
    )


def test_no_barrier_is_none_in_python_and_nan_in_the_file(tmp_path: Path) -> None:
    """Without a barrier (CPS on polyamide at 80 °C, 10 mM) ``barrier``, ``barrier_kT``
    and ``barrier_distance`` are None, as is the summary's entry (JSON null); the HDF5
    file holds NaN; the profile still has its primary minimum."""
    p = cd.profile("cps", "pa", cd.Water(celsius=80, millimolar=10), radius=A_PS, points=500)
    assert p.barrier is None and p.barrier_kT is None and p.barrier_distance is None
    assert p.secondary_minimum_kT is None and p.primary_minimum_kT is not None
    summary = p.summary()
    assert summary["barrier_kT"] is None and summary["barrier_distance"] is None
    assert json.loads(json.dumps(summary))["barrier_kT"] is None
    p.save(tmp_path / "p.h5")
    with h5py.File(tmp_path / "p.h5", "r") as f:
        assert np.isnan(f["profile"].attrs["barrier_kT"])
        assert np.isnan(f["profile"].attrs["barrier_distance"])


def test_clamped_below_closest_approach() -> None:
    w = cd.Water(celsius=20, salt_molar=0.1)
    a = cd.profile("aps", "pdms", w, radius=A_PS, closest_approach=0.4e-9)
    b = cd.profile("aps", "pdms", w, radius=A_PS, closest_approach=0.158e-9)
    assert a.distance[0] == pytest.approx(0.4e-9)
    # the smaller closest approach gives a deeper primary minimum (SPEC §9.1)
    assert b.primary_minimum_kT < a.primary_minimum_kT


def test_scale_factors_per_pair_kind() -> None:
    w = cd.Water(celsius=20, salt_molar=0.1)
    full = cd.profile("aps", "pdms", w, radius=A_PS)
    tenth = cd.profile(
        "aps", "pdms", w, radius=A_PS, interactions=cd.XDLVO(scale_pw=0.1, scale_pp=0.5)
    )
    np.testing.assert_allclose(tenth.energy, 0.1 * full.energy, rtol=1e-12)
    pp = cd.profile(
        "aps",
        "aps",
        w,
        radius=A_PS,
        geometry="sphere-sphere",
        interactions=cd.XDLVO(scale_pw=0.1, scale_pp=0.5),
    )
    pp1 = cd.profile("aps", "aps", w, radius=A_PS, geometry="sphere-sphere")
    np.testing.assert_allclose(pp.energy, 0.5 * pp1.energy, rtol=1e-12)
    only_ab = cd.profile(
        "aps", "pdms", w, radius=A_PS, interactions=cd.XDLVO(family_scale={"ab": (1.0, 0.0)})
    )
    np.testing.assert_allclose(only_ab.components["ab"][0], 0.0, atol=0.0)


def test_sphere_sphere_symmetric_in_order() -> None:
    w = cd.Water(celsius=20, salt_molar=0.05)
    a = cd.profile("aps", "cps", w, radius=1e-6, geometry="sphere-sphere", other_radius=2e-6)
    b = cd.profile("cps", "aps", w, radius=2e-6, geometry="sphere-sphere", other_radius=1e-6)
    np.testing.assert_allclose(a.energy, b.energy, rtol=1e-12)


def test_full_hamaker_form_is_selectable() -> None:
    w = cd.Water(celsius=20, salt_molar=0.1)
    der = cd.profile("aps", "pdms", w, radius=A_PS, families=("vdw",))
    full = cd.profile("aps", "pdms", w, radius=A_PS, families=("vdw",), hamaker_form="full")
    # D ≪ a: the two agree; at D = 100 nm = a/21 they differ by several percent
    assert full.energy[0] == pytest.approx(der.energy[0], rel=1e-3)
    assert abs(full.energy[-1] / der.energy[-1] - 1) > 1e-2


def test_surface_element_integration_against_derjaguin() -> None:
    """Surface element integration and Derjaguin agree where the decay lengths are small
    against the radius (the study's 2.1 µm spheres in 100 mM salt, κa ≈ 2200: the
    barrier within 0.2 %; the secondary minimum 1.5–3 % shallower, van der Waals being in
    Hamaker's exact form) and part where they are not: a 50 nm particle in 1 mM
    salt (κa ≈ 5) has a double layer a quarter weaker at its closest approach by SEI
    (0.76 of Derjaguin's: the sphere's true surface recedes faster than Derjaguin's
    paraboloid, 2πCa e^{−κD}/κ × (1 − 1/(κa)) for a plate law).
    Seen failing with the integration left at Derjaguin in the spec passed to the core."""
    aps, pdms = cd.materials.get("aps"), cd.materials.get("pdms")
    big = cd.Water(celsius=20, millimolar=100)
    kinds = {
        name: cd.profile(
            aps, pdms, big, radius=2.1e-6, interactions=cd.DLVO(integration=name), points=400
        )
        for name in ("derjaguin", "surface_element")
    }
    d, s = kinds["derjaguin"], kinds["surface_element"]
    assert s.barrier_kT == pytest.approx(d.barrier_kT, rel=2e-3)
    # van der Waals in Hamaker's exact form is weaker by O(D/a · ln(2a/D)): 1.5 % at the
    # secondary minimum's 4.9 nm
    assert d.secondary_minimum_kT < s.secondary_minimum_kT < 0.97 * d.secondary_minimum_kT

    small = cd.Water(celsius=20, millimolar=1)
    edl = {
        name: cd.profile(
            aps,
            pdms,
            small,
            radius=50e-9,
            interactions=cd.DLVO(integration=name, families=("edl",)),
            points=200,
        )
        for name in ("derjaguin", "surface_element")
    }
    ratio = edl["surface_element"].energy[0] / edl["derjaguin"].energy[0]
    assert 0.6 < ratio < 0.95, ratio
    with pytest.raises(ValueError, match="integration"):
        cd.XDLVO(integration="exact")
