"""A small simulation for the file and run tests: spheres of 4 µm in a periodic 20 µm box
of 100 mM water at 20 °C, steps of 1 ns."""

from __future__ import annotations

import colloidem as cd


def small_sim(count: int = 5, seed: int = 0) -> cd.Simulation:
    """The box with ``count`` spheres placed at random (seeded)."""
    sim = cd.Simulation(
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))],
        domain=cd.Domain((0, 0, 0), (2e-5, 2e-5, 2e-5), (True, True, True)),
        dt=1e-9,
        seed=seed,
    )
    sim.insert_random("ps", (0, 0, 0), (2e-5, 2e-5, 2e-5), count=count)
    return sim
