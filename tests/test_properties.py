"""SPEC §3 correlations through the Python API (values hand-checked in the comments)."""

from __future__ import annotations

import pytest

import colloidem as cd


def test_water_at_20_and_80_celsius() -> None:
    w20 = cd.Water(celsius=20, salt_molar=0.1)
    w80 = cd.Water(celsius=80, salt_molar=0.1)
    # SPEC §3 check values: ≈ 1.00 mPa s at 20 °C and 0.355 mPa s at 80 °C (Vogel fit, 0.5 %)
    assert w20.viscosity == pytest.approx(1.0017e-3, rel=5e-3)
    assert w80.viscosity == pytest.approx(0.355e-3, rel=5e-3)
    # Malmberg–Maryott at 20 °C: 80.0886
    assert w20.permittivity == pytest.approx(80.0886, rel=1e-5)
    # Kell: 998.204 kg/m³ at 20 °C
    assert w20.density == pytest.approx(998.204, rel=1e-5)
    # IAPWS refractive index at 589 nm, 20 °C, relative to vacuum: 1.33336 (the handbook's
    # 1.33299 is relative to air, n_air = 1.000272)
    assert w20.refractive_index == pytest.approx(1.333357, rel=1e-6)
    assert w80.celsius == pytest.approx(80.0)


def test_debye_length_nacl_25c() -> None:
    # Israelachvili: 0.304 nm / sqrt(c / M) at 25 °C → 9.61 nm (1 mM), 0.961 nm (100 mM)
    assert cd.Water(celsius=25, millimolar=1).debye_length == pytest.approx(9.61e-9, rel=5e-3)
    assert cd.Water(celsius=25, salt_molar=0.1).debye_length == pytest.approx(0.961e-9, rel=5e-3)


def test_units_helpers_are_equivalent() -> None:
    a = cd.Water(celsius=30, millimolar=50)
    b = cd.Water(kelvin=303.15, salt_molar=0.05)
    c = cd.Water(celsius=30, salt=50.0)
    assert a.debye_length == pytest.approx(b.debye_length, rel=1e-12)
    assert a.debye_length == pytest.approx(c.debye_length, rel=1e-12)


def test_water_overrides() -> None:
    w = cd.Water(celsius=20, salt_molar=0.1, viscosity=2e-3)
    assert w.viscosity == 2e-3
    w2 = w.with_(celsius=80)
    assert w2.viscosity == 2e-3  # the override is kept
    assert w2.permittivity < w.permittivity
    # same temperature, 100× less salt: κ⁻¹ ∝ 1/√c exactly
    assert w.with_(salt_molar=0.001).debye_length == pytest.approx(10 * w.debye_length, rel=1e-9)


def test_acid_base_components_of_water() -> None:
    lw, plus, minus = cd.Water(celsius=20, salt_molar=0.1).surface_tension
    assert lw == pytest.approx(21.8e-3)
    assert plus == pytest.approx(25.2959e-3, rel=1e-5)  # 19.08 exp(0.282)
    assert minus == pytest.approx(25.7535e-3, rel=1e-5)  # 36.913 exp(−0.36)
    assert cd.Water(celsius=80, salt_molar=0.1).acid_base_decay_length == pytest.approx(0.3e-9)


def test_lifshitz_hamaker_ps_ps(water20: cd.Water) -> None:
    # ¾kT((2.55−80.09)/(82.64))² + 3hν_e/(16√2)(n1²−n3²)²/(n1²+n3²)^{3/2}
    # = 2.67e-21 + 1.08e-20 = 1.35e-20 J (the study quotes 1.4e-20 J for PS–PS)
    a = cd.hamaker_constant("aps", "aps", water20)
    assert a == pytest.approx(1.35e-20, rel=1e-2)
    assert cd.hamaker_constant("aps", "pdms", water20) == pytest.approx(
        cd.hamaker_constant("pdms", "aps", water20), rel=1e-14
    )
