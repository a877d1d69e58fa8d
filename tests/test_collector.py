"""The clean-bed single-collector efficiency η₀ (issue 27 §3): Happel's flow from Python,
the Tufenkji–Elimelech correlation's groups, and a small trajectory benchmark at
d_p = 1 µm (d_c = 0.3 mm, ε = 0.4, U = 4 m/day, 298 K, ρ_p = 1050 kg/m³). The size
sweep is ``scripts/collector_efficiency.py`` (not run here)."""

import math

import numpy as np
import pytest

import colloidem as cd
import colloidem.collector as cc


def test_happel_builder_and_checks() -> None:
    """The builder's configuration, cell radius and refusals name the parameter; the
    engine accepts the field in a simulation with the collector as a sphere wall, whose
    gap the contact analysis reads back."""
    f = cd.flows.Happel(radius=150e-6, porosity=0.4, velocity=(0, 0, -4 / 86400))
    assert f.to_config()["Happel"]["porosity"] == 0.4
    assert f.cell_radius == pytest.approx(150e-6 / 0.6 ** (1 / 3))
    with pytest.raises(ValueError, match="porosity"):
        cd.flows.Happel(radius=150e-6, porosity=1.0, velocity=(0, 0, 1))
    with pytest.raises(ValueError, match="velocity"):
        cd.flows.Happel(radius=150e-6, porosity=0.4, velocity=(0, 0, 0))
    with pytest.raises(ValueError, match="radius"):
        cd.flows.Happel(radius=-1.0, porosity=0.4, velocity=(0, 0, 1))
    pdms = cd.materials.get("pdms")
    sim_walls = [cd.walls.Sphere(centre=(0, 0, 0), radius=150e-6, material=pdms)]
    sim = cd.Simulation(
        medium=cd.Water(celsius=25, salt_molar=1e-3),
        species=[cd.Species("p", diameter=1e-6, material=cd.materials.get("aps"))],
        domain=cd.Domain(lo=(-2e-4,) * 3, hi=(2e-4,) * 3),
        walls=sim_walls,
        flow=f,
        dt=1e-3,
        allow_unstable_dt=True,
        brownian="on",
    )
    sim.add_particles("p", positions=[(0.0, 1.6e-4, 0.0)])
    sim.step(3)
    assert len(sim) == 1
    g = cd.analysis.contacts(sim.positions, sim.radii, walls=sim_walls, wall_gap=20e-6)
    assert g.wall_gaps[0] == pytest.approx(np.linalg.norm(sim.positions[0]) - 150.5e-6)


def test_correlation_groups_by_hand() -> None:
    """A_s = 37.979 at ε = 0.4 and the three terms at 1 µm, evaluated by hand from the
    printed formulas (D∞ = 4.904e-13 m²/s, N_Pe = 2.832e4, N_A = 0.02575, N_G = 6.82e-3):
    η_D = 8.79e-3, η_I = 9.38e-4, η_G = 2.86e-4; the ideal limit's 0.01462, 6.33e-4,
    7.01e-4."""
    assert cc.happel_parameter(0.4) == pytest.approx(37.979, abs=2e-3)
    c = cc.Conditions(particle_diameter=1e-6)
    te = cc.tufenkji_elimelech(c)
    assert (te.diffusion, te.interception, te.gravity) == pytest.approx(
        (8.79e-3, 9.38e-4, 2.86e-4), rel=5e-3
    )
    ideal = cc.ideal_limit(c)
    assert (ideal.diffusion, ideal.interception, ideal.gravity) == pytest.approx(
        (0.01462, 6.33e-4, 7.01e-4), rel=5e-3
    )
    with pytest.raises(ValueError, match="particle_diameter"):
        cc.Conditions(particle_diameter=0.0)
    with pytest.raises(ValueError, match="release_radius"):
        cc.deposit(c, 10, release_radius=1.0)
    with pytest.raises(ValueError, match="wall_mobility"):
        cc.deposit(c, 10, wall_mobility="faxen")


def test_eta0_at_one_micron() -> None:
    """40 000 particles of 1 µm released over the whole cell section, twice (10–20 s,
    release build). Without retardation or van der Waals η₀ = 0.0150 (0.0137–0.0165, 427
    reached), 0.94 × the ideal limit (Levich + Yao + settling, 0.0160; eight other seeds
    of 20 000 pool to 0.0164, 1.03 ×, and halving or quartering Δt moves η₀ by < 3 %):
    the test asks for 25 %, the interval's ±10 % and the ideal sum's neglect of the
    coupling of interception and diffusion. With Bevan–Prieve retardation and A = 1e-20 J,
    η₀ = 0.0115 (0.0103–0.0128, 326 reached), 1.14 × Tufenkji–Elimelech (0.0100): the
    test asks for 35 %, the interval and the model's retardation (the collector as its
    tangent plane, a particle carried at λ·u rather than by the Goren–O'Neill universal
    functions of their numerical model; 1.12–1.19 × over Δt, Δt/2, Δt/4 at another
    seed), and for retardation plus attraction to lower η₀ below the ideal run (0.76 ×;
    the correlation's own ratio to the ideal limit is 0.63).

    Break check: with the kicks' kT set to 0 in ``collector.rs`` (no Brownian motion) the
    first run gave η₀ = 1.41e-3 (1.03e-3–1.91e-3), 0.09 × the ideal limit, and failed."""
    c = cc.Conditions(particle_diameter=1e-6)
    ideal = cc.ideal_limit(c).total
    off = cc.deposit(c, 40_000, seed=11)
    assert off.released == off.reached + off.passed + off.remaining
    assert off.remaining == 0
    assert off.eta == pytest.approx(ideal, rel=0.25), off
    # no particle from the outer tenth of the section reached it: the release covers it
    assert max(off.reached_from) < 0.9 * c.cell_radius
    te = cc.tufenkji_elimelech(c).total
    full = cc.deposit(c, 40_000, seed=11, wall_mobility="bevan_prieve", hamaker=1e-20)
    assert full.eta == pytest.approx(te, rel=0.35), full
    assert full.eta < off.eta
    assert math.isclose(off.area_ratio, 1 / 0.6 ** (2 / 3), rel_tol=1e-12)
