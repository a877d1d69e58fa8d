"""Brownian motion from Python (issue 27 §1): free diffusion of 500 nm spheres in water at
rest in a periodic box, at steps of 100 relaxation times m/γ, and the keyword's checks."""

import math

import numpy as np
import pytest

import colloidem as cd

KB = 1.380649e-23
D = 500e-9
RHO = 1050.0


def free(per_side: int = 8, brownian: str = "on", flow: cd.flows.Flow | None = None) -> tuple:
    """per_side³ spheres 8 radii apart at rest, steps of 100 m/γ; (sim, m, γ, kT)."""
    a = D / 2
    water = cd.Water(celsius=20, salt_molar=0.1)
    m = 4 / 3 * math.pi * a**3 * RHO
    gamma = 6 * math.pi * water.viscosity * a
    spacing = 8 * a
    side = per_side * spacing
    sim = cd.Simulation(
        medium=water,
        species=[cd.Species("p", diameter=D, material=cd.materials.get("aps").with_(density=RHO))],
        domain=cd.Domain(lo=(0, 0, 0), hi=(side, side, side), periodic=(True, True, True)),
        flow=flow,
        dt=100 * m / gamma,
        seed=4,
        skin=2 * a,
        allow_unstable_dt=True,
        brownian=brownian,
    )
    g = (np.arange(per_side) + 0.5) * spacing
    sim.add_particles("p", positions=np.array([(x, y, z) for x in g for y in g for z in g]))
    return sim, m, gamma, KB * water.temperature


def test_equipartition_and_diffusion_at_long_steps() -> None:
    """⟨m v_i²⟩ = kT within 1 % (512 particles × 300 steps × 3 components, every step
    independent at 100 m/γ: standard error 0.21 %) and D = kT/(6πηa) within 2 % (50
    windows of 10 steps, 7.7e4 samples: standard error 0.51 %). Checked to fail with
    ``brownian="off"`` (the particles stay at rest)."""
    sim, m, gamma, kt = free(flow=cd.flows.Quiescent())
    sim.step(2)
    energy = []
    for _ in range(300):
        sim.step(1)
        energy.append(m * np.mean(sim.velocities**2) / kt)
    assert np.mean(energy) == pytest.approx(1.0, abs=0.01)
    side = sim.config["domain"]["hi"][0]
    msd = []
    for _ in range(50):
        moved = np.zeros_like(sim.positions)
        before = sim.positions
        for _ in range(10):
            sim.step(1)
            step = sim.positions - before
            moved += step - side * np.round(step / side)
            before = sim.positions
        msd.append(np.mean(moved**2))
    t = 10 * sim.config["dt"]
    assert np.mean(msd) / (2 * kt / gamma * t) == pytest.approx(1.0, abs=0.02)


def test_keyword_checks_and_default() -> None:
    """A bad value is refused naming the keyword; the default ``auto`` leaves the
    configuration as it was (no key) and is on for 500 nm spheres with a flow; ``on``
    without a fluid stops naming ``brownian``. Checked to fail with the keyword not passed
    to the configuration."""
    with pytest.raises(ValueError, match="brownian"):
        free(brownian="sometimes")
    sim, *_ = free(per_side=2, brownian="auto", flow=cd.flows.Quiescent())
    assert "brownian" not in sim.config
    sim.step(3)
    assert np.any(sim.velocities != 0)
    off, *_ = free(per_side=2, brownian="off", flow=cd.flows.Quiescent())
    assert off.config["brownian"] == "off"
    off.step(3)
    assert np.all(off.velocities == 0)
    dry, *_ = free(per_side=2, brownian="on")
    with pytest.raises(ValueError, match="brownian"):
        dry.step(1)
