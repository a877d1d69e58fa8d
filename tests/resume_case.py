"""A test case for resuming cases: a short coupled filtration in a small pore written
through :func:`colloidem.studies.output`, summarised by a digest of its final state (equal
digests: the same positions, velocities and ids, bit for bit). It prints ``started`` when
its run begins, for a test that kills it."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import colloidem as cd
from colloidem import studies

PARAMETERS = {
    "duration": cd.sweep.Parameter(1.2e-3, "s", "filtration time", valid=(1e-5, 10.0)),
}


def run(out: Path, quick: bool = False, *, duration: float) -> dict[str, Any]:
    pdms = cd.materials.get("pdms").with_(zeta=-23e-3, young=8.7e6)
    geom = cd.geometry.single_pore(
        15e-6, 30e-6, 20e-6, wall=pdms, pitch=35e-6, upstream=30e-6, downstream=15e-6
    )
    sim = cd.Simulation(
        geometry=geom,
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=5e-6, material=studies.polystyrene("aps"))],
        interactions=cd.DLVO(closest_approach=0.4e-9, hamaker_pp=1.4e-20, hamaker_pw=1.4e-20),
        dt=2e-8,
        seed=1,
        fluid_cell=5e-6,
        coupling=cd.Coupling(every=40, smoothing_length=5e-6),
    )
    h5 = out / "filtration.h5"
    print("started", flush=True)
    filt = cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=duration, every=1e-4)
    sim.run(filt, output=studies.output(h5, every=1e-4), progress=False)
    digest = hashlib.sha256()
    for a in (sim.ids, sim.positions, sim.velocities):
        digest.update(a.tobytes())
    return studies.write_summary(
        out,
        {
            "state": digest.hexdigest(),
            "n_particles": len(sim),
            "rows": len(cd.open(h5).protocol["time"]),
        },
    )


if __name__ == "__main__":
    cd.cli.case_main(__file__)
