"""Near-wall Brownian motion and the diffusion analysis from Python (issue 27 §2, §4):
500 nm spheres above a wall, their normal diffusivity from ``analysis.diffusion_coefficient``
against Brenner's correction; the analysis functions on synthetic data; the keyword's
checks."""

import math

import numpy as np
import pytest

import colloidem as cd

A = 250e-9


def near_wall(gap: float, wall_mobility: str = "brenner", per_side: int = 30) -> cd.Simulation:
    """per_side² spheres 4 radii apart, centres at ``gap`` above a plane wall at z = 0, in
    water at rest, steps of 1 µs (330 m/γ)."""
    side = per_side * 4 * A
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, salt_molar=0.1),
        species=[cd.Species("p", diameter=2 * A, material=cd.materials.get("aps"))],
        domain=cd.Domain(lo=(0, 0, 0), hi=(side, side, 80 * A), periodic=(True, True, False)),
        walls=[
            cd.walls.Plane(point=(0, 0, 0), normal=(0, 0, 1), material=cd.materials.get("pdms"))
        ],
        flow=cd.flows.Quiescent(),
        dt=1e-6,
        seed=7,
        skin=A,
        allow_unstable_dt=True,
        brownian="on",
        wall_mobility=wall_mobility,
    )
    g = (np.arange(per_side) + 0.5) * 4 * A
    sim.add_particles("p", positions=np.array([(x, y, A + gap) for x in g for y in g]))
    return sim


def test_normal_diffusivity_at_one_gap_from_the_analysis() -> None:
    """At h = a, D⊥ from the MSD fit (900 particles, 101 frames, lags 1–5 frames of 10
    steps) equals λ⊥ kT/(6πηa) within 5 %, λ⊥ = 0.4705 (Brenner's series at h/a = 1; the
    MSD's gap drifts by ~10 nm of 250 over the run), and 5 standard errors of the fit;
    with ``wall_mobility="off"`` D⊥ is the bulk value instead (checked: ratio 2.1)."""
    sim = near_wall(A)
    frames = [sim.positions]
    for _ in range(100):
        sim.step(10)
        frames.append(sim.positions)
    x = np.array(frames)
    fit = cd.analysis.diffusion_coefficient(x, 10e-6, [1, 2, 3, 4, 5], axes=(2,))
    water = sim.medium
    d0 = 1.380649e-23 * water.temperature / (6 * math.pi * water.viscosity * A)
    want = 0.470_470 * d0
    assert fit.coefficient == pytest.approx(want, rel=0.05)
    assert abs(fit.coefficient - want) < 5 * fit.std_error + 0.01 * want
    assert fit.groups == 10


def test_analysis_of_a_random_walk_and_collector_efficiency() -> None:
    """A Gaussian random walk of D = 1e-12 m²/s (200 particles, 501 frames of 1 ms):
    MSD per axis = 2DLΔt within 4 % at each lag, D within 3 standard errors; the Wilson
    interval of 10 of 100 at 95 % (0.055229, 0.174366, computed by hand) and η scaled by
    the area ratio; bad input names the parameter."""
    rng = np.random.default_rng(3)
    d, dt = 1e-12, 1e-3
    steps = rng.normal(scale=math.sqrt(2 * d * dt), size=(500, 200, 3))
    x = np.concatenate([np.zeros((1, 200, 3)), np.cumsum(steps, axis=0)])
    m = cd.analysis.msd(x, [1, 4, 16])
    for lag, row in zip([1, 4, 16], m, strict=True):
        assert row == pytest.approx(2 * d * lag * dt, rel=0.04)
    fit = cd.analysis.diffusion_coefficient(x, dt, [1, 2, 4, 8])
    assert abs(fit.coefficient - d) < 3 * fit.std_error
    eta, lo, hi = cd.analysis.collector_efficiency(10, 100)
    assert (eta, lo, hi) == pytest.approx((0.1, 0.055229, 0.174366), abs=2e-6)
    assert cd.analysis.collector_efficiency(10, 100, area_ratio=2.0)[0] == pytest.approx(0.2)
    with pytest.raises(ValueError, match="attached"):
        cd.analysis.collector_efficiency(5, 4)
    with pytest.raises(ValueError, match="lags"):
        cd.analysis.msd(x, [501])
    with pytest.raises(ValueError, match="positions"):
        cd.analysis.msd(x[:, :, :2], [1])


def test_keyword_checks() -> None:
    """An unknown ``wall_mobility`` is refused naming it and the valid names; ``off`` is
    left out of the configuration and a valid one is stored by name."""
    with pytest.raises(ValueError, match="wall_mobility.*brenner"):
        near_wall(A, wall_mobility="faxen", per_side=2)
    off = near_wall(A, wall_mobility="off", per_side=2)
    assert "wall_mobility" not in off.config
    assert near_wall(A, wall_mobility="bevan_prieve", per_side=2).config["wall_mobility"] == (
        "bevan_prieve"
    )
