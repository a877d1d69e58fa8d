"""The stable step is stable (SPEC §1.5): a bonded pack at 0.9 × the stable bound of
``suggest_timestep`` keeps its kinetic energy within a factor 2 of the same pack at a step
ten times smaller, for hard spheres under each colloid model and for microgels.

The pack: 27 spheres on a cubic lattice 2 nm apart (jittered by ±0.5 nm), at rest, in a
periodic box without fluid; the attraction pulls them into contact and the pack rings
down (restitution 0.6). The measure is the mean kinetic energy over the second half of
200 stable bounds, averaged over four jittered packs (one pack is chaotic). Microgels are
tested under DLVO at 0.4 nm: under xDLVO at 0.158 nm the 4e-7 N adhesion crushes the
shells to their cores (the species' overlap limit) at any step.

Before the bound included the adhesive contact
(`colloidem_core::timestep::adhesive_contact_bound`) the reduced-modulus xDLVO pack at 0.9
× the plain Hertz bound t_c/10 ended with 870 × the energy of the small step (5.4 × over
the whole window); with it, 0.90. The last test keeps that failure in view."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import colloidem as cd
from colloidem import studies

A = 2.1e-6
#: Jittered packs per step and system: one pack's trajectory is chaotic (27 bodies in
#: contact), its kinetic energy late in the ring-down scatters by ±30 % between steps.
REALIZATIONS = 4
#: The window, in stable bounds (about 20 contact durations).
SPAN = 200
WATER = cd.Water(celsius=20, millimolar=100)
XDLVO = cd.XDLVO(closest_approach=0.158e-9, hamaker_pp=1.4e-20, hamaker_pw=0.6e-20)
SYSTEMS: dict[str, tuple[str, float, Any]] = {
    "hard, xDLVO": ("ps", 3.6e9, XDLVO),
    "hard, DLVO": ("ps", 3.6e9, cd.DLVO(closest_approach=0.158e-9, hamaker_pp=1.4e-20)),
    "reduced, xDLVO": ("ps", 3.6e6, XDLVO),
    "reduced, DLVO at 0.4 nm (study 1)": (
        "ps",
        3.6e6,
        cd.DLVO(closest_approach=0.4e-9, hamaker_pp=1.4e-20, hamaker_pw=1.4e-20),
    ),
    "hard, xDLVO + steric": (
        "ps",
        3.6e9,
        cd.XDLVO(
            closest_approach=0.158e-9, hamaker_pp=1.4e-20, steric=(1e-16, 2 * A + 10e-9, 12.0)
        ),
    ),
    "microgel, DLVO at 0.4 nm": (
        "gel",
        0.0,
        cd.DLVO(closest_approach=0.4e-9, hamaker_pp=1.4e-20, hamaker_pw=1.4e-20),
    ),
}


def make(kind: str, young: float, interactions: Any, dt: float) -> cd.Simulation:
    if kind == "gel":
        species = cd.Species(
            "gel",
            material=cd.materials.get("aps").with_(restitution=0.6),
            microgel=cd.Microgel(),
        )
    else:
        material = studies.polystyrene("aps", zeta=-37e-3, young=young, restitution=0.6)
        species = cd.Species("ps", diameter=2 * A, material=material)
    return cd.Simulation(
        medium=WATER,
        species=[species],
        domain=cd.Domain((0, 0, 0), (40e-6, 40e-6, 40e-6), (True, True, True)),
        interactions=interactions,
        dt=dt,
        seed=1,
        allow_unstable_dt=True,
    )


def pack_energy(kind: str, young: float, interactions: Any, dt: float, span: float) -> float:
    """Mean kinetic energy (J) over the second half of ``span`` s at ``dt``, averaged over
    :data:`REALIZATIONS` packs whose lattice positions are jittered by ±0.5 nm."""
    probe = make(kind, young, interactions, 1e-12)
    probe.add_particles(0, [[20e-6, 20e-6, 20e-6]])
    a = float(probe.radii[0])
    g = np.arange(3) * (2 * a + 2e-9)
    lattice = np.array([[i, j, k] for i in g for j in g for k in g]) + 10e-6
    m = 1000.0 * 4 / 3 * np.pi * a**3
    n = max(40, round(span / dt))
    means = []
    for seed in range(REALIZATIONS):
        sim = make(kind, young, interactions, dt)
        jitter = np.random.default_rng(seed).uniform(-0.5e-9, 0.5e-9, lattice.shape)
        sim.add_particles(0, lattice + jitter)
        energies = []
        for c in range(40):
            sim.step(n // 40)
            if c >= 20:
                energies.append(0.5 * m * float((sim.velocities**2).sum()))
        means.append(np.mean(energies))
    return float(np.mean(means))


def ratio_at(name: str, bound: float) -> float:
    kind, young, interactions = SYSTEMS[name]
    span = SPAN * bound
    big = pack_energy(kind, young, interactions, 0.9 * bound, span)
    small = pack_energy(kind, young, interactions, 0.09 * bound, span)
    assert big > 0 and small > 0
    return big / small


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_a_bonded_pack_at_the_stable_step_keeps_its_energy(name: str) -> None:
    kind, young, interactions = SYSTEMS[name]
    stable = make(kind, young, interactions, 1e-12).suggest_timestep(speed=0.045)["stable"]
    r = ratio_at(name, stable)
    assert 0.5 < r < 2.0, r


def test_without_the_adhesive_contact_the_reduced_pack_loses_its_energy() -> None:
    """The same measure at 0.9 × the plain Hertz bound t_c/10 (what the stable bound was
    before it included the adhesive contact): the reduced-modulus xDLVO pack leaves the
    factor 2, so the test above can fail."""
    kind, young, interactions = SYSTEMS["reduced, xDLVO"]
    report = make(kind, young, interactions, 1e-12).suggest_timestep(speed=0.045)
    assert report["limited_by"] == "adhesive_contact"
    r = ratio_at("reduced, xDLVO", report["hertz_collision"] / 10)
    assert not 0.5 < r < 2.0, r
