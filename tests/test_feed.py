"""The feed as a flux (SPEC §10): a suspension of volume fraction φ entering with the flow
carries φ u A of particle volume per second through the inlet plane, and the channel
downstream holds φ along its length. Checked on a plain channel (periodic across, so the
flow is a plug) for a constant and a stepped inlet velocity, and across a channel between
two no-slip walls, where the feed is placed by the local flux.

Each test was run once against the feed it replaced (the feed region topped up to φ with
particles placed uniformly, which delivers up to 2 φ u A): the crossing volume came out
1.77× the flux at 8 ms."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

import colloidem as cd
from colloidem import studies
from colloidem.geometry import Geometry
from colloidem.protocols import FEED_SLAB_DIAMETERS, integral

D = 5e-6
A_P = 0.5 * D
V_P = 4.0 / 3.0 * math.pi * A_P**3
PHI = 0.05
L, W, H = 300e-6, 40e-6, 40e-6
PLANE = 200e-6
U = 0.05


def channel(walls: bool) -> tuple[cd.Simulation, Geometry]:
    """A plain channel along x, periodic in y and (without ``walls``) in z; feed region
    the first 40 µm, outlet region the last 20 µm. Soft particles without colloid forces
    (the feed is under test, not the contacts)."""
    water = cd.Water(celsius=20, millimolar=100)
    m = cd.materials.get("aps").with_(young=1e5, rolling_friction=0.0)
    domain = cd.Domain(lo=(0, 0, 0), hi=(L, W, H), periodic=(False, True, not walls))
    planes = (
        [
            cd.walls.Plane((0, 0, 0), (0, 0, 1), m, name="bottom"),
            cd.walls.Plane((0, 0, H), (0, 0, -1), m, name="top"),
        ]
        if walls
        else []
    )
    geom = Geometry(
        name="channel",
        domain=domain,
        walls=planes,
        flow_axis=0,
        flow_sign=1,
        feed_region=((0.0, 0.0, 0.0), (40e-6, W, H)),
        outlet_region=((L - 20e-6, 0.0, 0.0), (L, W, H)),
    )

    def build(dt: float) -> cd.Simulation:
        return cd.Simulation(
            geometry=geom,
            medium=water,
            species=[cd.Species("p", diameter=D, material=m)],
            dt=dt,
            seed=3,
            fluid_cell=5e-6,
            coupling=studies.coupling(dt, 5e-6, speed=2 * U),
        )

    return build(studies.stable_dt(build, speed=2 * U)), geom


def crossed(run: cd.results.Run, frame: int) -> int:
    """Particles beyond the plane at a frame plus those deleted at the outlet by then."""
    fr = run.frame(frame)
    t = fr["time"]
    rows = run.protocol
    removed = int(np.sum(rows["removed"][rows["time"] <= t + 1e-12]))
    return int(np.count_nonzero(fr["position"][:, 0] > PLANE)) + removed


@pytest.mark.parametrize(
    "velocity",
    [U, [(0.0, U), (3e-3, U), (3.2e-3, 0.4 * U), (5e-3, 0.4 * U), (5.2e-3, 1.5 * U)]],
    ids=["constant", "stepped"],
)
def test_the_feed_delivers_its_flux_and_a_flat_concentration(
    tmp_path: Path, velocity: float | list[tuple[float, float]]
) -> None:
    """Particle volume past a plane 200 µm downstream equals φ ∫ u A dt within 3 %, read
    at three late times (≥ 180 particles past it); the concentration in 40 µm bins
    between the inlet slab and the plane, averaged over frames after the front has
    passed, is φ within 5 % in every bin. The flux is counted from the time the fluid
    parcel crossing the plane left the feed's mean entry plane (the middle of the inlet
    slab, the particles' mean placement), so the stepped schedule's lag is exact in the
    plug flow."""
    sim, geom = channel(walls=False)
    schedule = cd.protocols.schedule(velocity, "velocity", "m/s")
    duration = 12e-3
    path = tmp_path / "feed.h5"
    sim.run(
        cd.Filtration(velocity=velocity, feed_fraction=PHI, duration=duration),
        output=cd.Output(path, every=duration / 30),
        progress=False,
    )
    run = cd.open(path)
    entry = 0.5 * FEED_SLAB_DIAMETERS * D
    area = W * H
    times = np.array([run.frame(k)["time"] for k in range(len(run.frame_names))])
    checked = 0
    for k in (2 * len(times) // 3, 5 * len(times) // 6, len(times) - 1):
        t = times[k]
        # the fluid displacement beyond the one from the entry plane to the plane
        behind = integral(schedule, 0.0, t) - (PLANE - entry)
        assert behind > 150e-6  # ≥ 180 particles: the count's edge noise is ~2 of them
        expected = PHI * area * behind / V_P
        got = crossed(run, k)
        assert abs(got / expected - 1) < 0.03, (t, got, expected)
        checked += 1
    assert checked == 3
    # concentration along the channel, frames after the front reached the outlet
    edges = np.arange(2 * entry + 10e-6, PLANE + 1e-9, 40e-6)
    counts = []
    for k in range(len(times)):
        front = integral(schedule, 0.0, times[k])
        if front < L:
            continue
        xs = run.frame(k)["position"][:, 0]
        counts.append(np.histogram(xs, bins=edges)[0])
    assert len(counts) >= 5
    phi_bins = np.mean(counts, axis=0) * V_P / (np.diff(edges) * area)
    assert np.all(np.abs(phi_bins / PHI - 1) < 0.05), phi_bins


def test_the_feed_is_placed_by_the_local_flux(tmp_path: Path) -> None:
    """Between no-slip walls 40 µm apart the flow is slow near them: a flux-weighted
    insertion (``along``) places centres with a density proportional to the local
    velocity u(z), and a plain one uniformly. Forty batches of 100 particles (1.6 vol %,
    so that the placement's exclusion barely shapes the density) in the developed flow
    60–280 µm downstream; per 5 µm layer the density over u is constant within 15 %
    (the layers' counts, ~500 each, scatter by 4.5 %), and the near-wall layer holds u_wall/
    u_core of the core's density, where the uniform one holds as many. Swapping the two
    calls (weighting off) fails the first assertion."""
    sim, geom = channel(walls=True)
    sim.run(cd.Filtration(velocity=U, feed_fraction=0.0, duration=2e-5), progress=False)
    edges = np.array([2.5, 7.5, 12.5, 17.5, 22.5, 27.5, 32.5, 37.5]) * 1e-6
    lo, hi = (60e-6, 0.0, 0.0), (280e-6, W, H)

    def layers(along: list[float] | None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        z, u = [], []
        for _ in range(40):
            ids = sim.insert_random("p", lo, hi, count=100, along=along)
            z.append(sim.positions[:, 2])
            u.append(sim.velocities[:, 0])
            sim.delete_ids(ids)
        zz, uu = np.concatenate(z), np.concatenate(u)
        k = np.digitize(zz, edges) - 1
        n = np.array([np.count_nonzero(k == j) for j in range(len(edges) - 1)], dtype=float)
        mean_u = np.array([uu[k == j].mean() for j in range(len(edges) - 1)])
        return n / np.diff(edges), mean_u

    density, u = layers([1.0, 0.0, 0.0])
    ratio = density / u
    assert np.all(np.abs(ratio / ratio.mean() - 1) < 0.15), ratio
    assert u[0] < 0.8 * u[3]  # the near-wall flow is slow: the test can tell
    plain, _ = layers(None)
    assert abs(plain[0] / plain[3] - 1) < 0.15, plain
    assert density[0] / density[3] < 0.85 * plain[0] / plain[3]
