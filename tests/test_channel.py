"""Channel-wall deposition from Python (``colloidem.channel``): the binding's counts,
bins and Lévêque values, and errors naming the parameter. The 10 % check against
Lévêque is the engine's own test (``crates/core/tests/leveque.rs``)."""

from __future__ import annotations

import numpy as np
import pytest

from colloidem import channel as ch

CHANNEL = ch.Channel(height=20e-6, length=100e-6, mean_velocity=5e-3, particle_diameter=40e-9)


def test_counts_bins_and_leveque() -> None:
    """Every particle is accounted for; the bins' Sherwood numbers are the module's
    formula applied to the deposits' x (the flux per plate, (ΔN/2Δx) Q/n) and lie near
    Lévêque (within 5 Poisson errors of a few hundred deposits: a check of the binding,
    not of the physics, which the engine's test holds to 10 %)."""
    r = ch.deposit(CHANNEL, released=20_000, dt=5e-5, edges=[20e-6, 60e-6, 100e-6], seed=3)
    assert r["reached"] + r["passed"] + r["remaining"] == 20_000
    assert len(r["deposited_at"]) == r["reached"] > 0
    x = np.asarray(r["deposited_at"])
    d, q, n = r["diffusivity"], r["inlet_flux"], r["released"]
    for k, (lo, hi) in enumerate([(20e-6, 60e-6), (60e-6, 100e-6)]):
        count = np.count_nonzero((x >= lo) & (x < hi))
        xc = 0.5 * (lo + hi)
        assert r["sherwood"][k] == pytest.approx(count * q / n * xc / (2 * (hi - lo) * d))
        s = r["shear_rate"]
        leveque = (s * xc**2 / (9 * d)) ** (1 / 3) / 0.8929795115692492
        assert r["leveque"][k] == pytest.approx(leveque, rel=1e-12)
        assert abs(r["sherwood"][k] - leveque) < 5 * r["sherwood_error"][k]


def test_bad_inputs_name_the_parameter() -> None:
    with pytest.raises(ValueError, match="particle_radius"):
        ch.deposit(
            ch.Channel(height=1e-6, length=1e-5, mean_velocity=1e-3, particle_diameter=2e-6),
            released=10,
            dt=1e-4,
        )
    with pytest.raises(ValueError, match="edges"):
        ch.deposit(CHANNEL, released=10, dt=1e-4, edges=[5e-5, 1e-5])
