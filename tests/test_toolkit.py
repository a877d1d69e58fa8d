"""The filtration/backwash toolkit: geometries, protocols, pre-flight checks, results,
CLI, and quick filtrations in every study geometry."""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest
from numpy.typing import NDArray

import colloidem as cd
from colloidem import studies
from colloidem.protocols import schedule, value_at

D = 5e-6
PDMS = cd.materials.get("pdms").with_(zeta=-23e-3, young=8.7e6)


def small_array(topology: str) -> cd.geometry.Geometry:
    return cd.geometry.microchannel_array(
        topology,
        wall=PDMS,
        rows=2,
        passages=2,
        depth=20e-6,
        passage_width=15e-6,
        pillar_width=15e-6,
        feed_length=25e-6,
        outlet_length=20e-6,
    )


def sim_in(
    geom: cd.geometry.Geometry,
    dt: float = 2e-8,
    every: int = 40,
    interactions: cd.XDLVO | None = None,
    **kw: object,
) -> cd.Simulation:
    return cd.Simulation(
        geometry=geom,
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=D, material=studies.polystyrene("aps", zeta=-37e-3))],
        interactions=interactions,
        dt=dt,
        seed=1,
        fluid_cell=5e-6,
        coupling=cd.Coupling(every=every, smoothing_length=5e-6),
        **kw,  # type: ignore[arg-type]
    )


# --- geometry -----------------------------------------------------------------------


def test_topologies_have_the_pillars_they_say() -> None:
    straight, connected, staggered = (small_array(t) for t in cd.geometry.TOPOLOGIES)
    kinds = lambda g: [next(iter(w.shape_config())) for w in g.walls]  # noqa: E731
    # floor + ceiling, then one bar per channel wall / one pillar per row and passage
    assert kinds(straight).count("Plane") == 2 and kinds(straight).count("Pillar") == 2
    assert kinds(connected).count("Pillar") == 2 * 2
    # staggered: the shifted row's pillar straddling the periodic boundary has two images
    assert kinds(staggered).count("Pillar") == 2 + 3
    assert straight.domain.periodic == (False, True, False)
    assert connected.inlet_face == "x-" and connected.outlet_face == "x+"
    # the floor and ceiling carry no colloid forces (SPEC §6.1)
    assert all(w.contact_only for w in connected.walls if w.kind == "Plane")
    assert len(studies.throats(straight)) == 2 and len(studies.throats(staggered)) == 4


def test_fluid_solid_cells_follow_the_pillars() -> None:
    geom = cd.geometry.microchannel_array(
        "connected",
        wall=PDMS,
        rows=2,
        passages=2,
        depth=20e-6,
        passage_width=20e-6,
        pillar_width=10e-6,
        feed_length=25e-6,
        outlet_length=20e-6,
    )
    fluid = geom.fluid(cd.Water(celsius=20, millimolar=100), 5e-6, velocity=4.5e-3)
    solid = fluid.solid
    # pillars 10 µm wide with edges on cell faces, 2 rows × 2 passages, full depth:
    # 2 × 2 cells each
    assert solid.sum() == 4 * 2 * 2 * solid.shape[2]
    report = fluid.solve_steady(tol=1e-8)
    assert report
    assert fluid.superficial_velocity() == pytest.approx(4.5e-3, rel=1e-6)
    assert fluid.pressure_drop() > 0


def test_cake_cell_membrane_is_the_study_darcy_zone() -> None:
    geom = cd.geometry.cake_cell(width=20e-6, height=60e-6, wall=PDMS, particle_radius=2.5e-6)
    water = cd.Water(celsius=20, millimolar=100)
    fluid = geom.fluid(water, 5e-6, pressure=100e2)
    fluid.solve_steady(tol=1e-10)
    # clean membrane: Darcy flux Δp/(η R_M) (SPEC §5), within 1 %
    expected = 100e2 / (water.viscosity * 2.4e9)
    assert abs(fluid.superficial_velocity()) == pytest.approx(expected, rel=1e-2)
    assert geom.inlet_face == "z+" and geom.membrane_resistance == 2.4e9


@pytest.mark.parametrize("kind", ["cake_cell", "single_pore"])
def test_geometry_is_rebuilt_from_what_an_output_stores(kind: str) -> None:
    """from_checkpoint rebuilds the geometry from /run and /config; the cake cell has no
    opening limit (stored as null), which once failed to read back."""
    geom = (
        cd.geometry.cake_cell(width=20e-6, height=60e-6, wall=PDMS, particle_radius=2.5e-6)
        if kind == "cake_cell"
        else cd.geometry.single_pore(20e-6, 60e-6, 20e-6, wall=PDMS, pitch=40e-6)
    )
    sim = sim_in(geom)
    back = cd.geometry.geometry_from_config({"geometry": geom.to_config()}, sim.config["walls"])
    assert back.name == geom.name and back.min_opening == geom.min_opening
    assert back.domain.to_config() == geom.domain.to_config()
    assert back.to_config() == geom.to_config()


def test_pore_narrower_than_a_particle_is_refused() -> None:
    with pytest.raises(ValueError, match="narrowest opening"):
        sim_in(cd.geometry.single_pore(4e-6, 20e-6, 20e-6, wall=PDMS, pitch=30e-6))
    with pytest.raises(ValueError, match="width"):
        cd.geometry.single_pore(-1e-6, 20e-6, 20e-6, wall=PDMS)
    with pytest.raises(ValueError, match="topology"):
        cd.geometry.microchannel_array("hexagonal", wall=PDMS)


def test_open_stl_refused_where_a_closed_one_is_needed(tmp_path: Path) -> None:
    stl = tmp_path / "open.stl"
    stl.write_text(
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
        "endloop\nendfacet\nendsolid t\n"
    )
    with pytest.raises(ValueError, match="closed"):
        cd.geometry.from_stl(str(stl), wall=PDMS, lo=(0, 0, 0), hi=(2, 2, 2))


def test_geometry_pictures_render(tmp_path: Path) -> None:
    for t in cd.geometry.TOPOLOGIES:
        small_array(t).plot(str(tmp_path / f"{t}.png"))
        assert (tmp_path / f"{t}.png").stat().st_size > 10_000


def test_throat_coverage_of_one_particle_is_its_disc() -> None:
    geom = cd.geometry.single_pore(20e-6, 40e-6, 20e-6, wall=PDMS, pitch=40e-6, upstream=20e-6)
    (lo, hi) = studies.throats(geom)[0]
    c = [(lo[k] + hi[k]) / 2 for k in range(3)]
    cov = studies.throat_coverage(geom, [c], [2.5e-6], samples=33)
    # the sampled cross-section through the centre cuts the full disc: π a² / (w h)
    assert cov[0] == pytest.approx(math.pi * 2.5e-6**2 / (20e-6 * 20e-6), rel=1e-12)
    assert studies.throat_coverage(geom, np.zeros((0, 3)), np.zeros(0))[0] == 0.0


# --- schedules, protocols, bad input -----------------------------------------------------


def test_schedules_are_checked_and_interpolated() -> None:
    s = schedule([(0, 0), (1e-3, 4.5e-3), (2e-3, 4.5e-3)], "velocity", "m/s")
    assert value_at(s, 0.5e-3) == pytest.approx(2.25e-3)
    assert value_at(s, 5e-3) == pytest.approx(4.5e-3)
    with pytest.raises(ValueError, match="strictly increasing"):
        schedule([(0, 0), (1e-3, 1.0), (1e-3, 2.0)], "velocity", "m/s")
    with pytest.raises(ValueError, match="strictly increasing"):
        cd.Backwash([(0, 0), (2e-3, 1.0), (1e-3, 2.0)])
    with pytest.raises(ValueError, match="feed_fraction"):
        cd.Filtration(velocity=1e-3, feed_fraction=-0.05, duration=1e-3)
    with pytest.raises(ValueError, match="exactly one"):
        cd.Filtration(velocity=1e-3, pressure=100.0, feed_fraction=0.05, duration=1e-3)


def test_study_backwash_schedule_is_spec_section_7() -> None:
    s = cd.Backwash.STUDY_STEPS
    assert s[0] == (0.0, 0.0) and s[-1] == (15e-3, 450e-3)
    holds = sorted({v for (_, v), (_, w) in zip(s, s[1:], strict=False) if v == w})
    assert holds == pytest.approx([4.5e-3, 22.5e-3, 45e-3, 90e-3, 225e-3, 450e-3])
    assert cd.PressureSteps.DENSE[0][1] == 300e2 and cd.PressureSteps.LOOSE[2][1] == 300e2


def test_backwash_from_a_file_without_a_state(tmp_path: Path) -> None:
    f = tmp_path / "nostate.h5"
    with h5py.File(f, "w") as h:
        h["config"] = json.dumps({})
    with pytest.raises(ValueError, match="checkpoint"):
        cd.Simulation.from_checkpoint(f)


def test_preflight_refuses_a_coupling_interval_beyond_a_cell_of_flow() -> None:
    """The interval is bounded by the fluid CFL number in the narrowest opening; a long
    interval within it (here far beyond the particle relaxation time) passes."""
    proto = cd.Filtration(velocity=4.5e-3, feed_fraction=0.05, duration=1e-4)
    ok = sim_in(small_array("connected"), every=2000)
    report = cd.preflight(ok, proto)
    row = next(c for c in report.checks if c.name == "coupling interval: fluid CFL")
    assert row.ok and row.value < 1
    # the same interval scaled to CFL 2
    every = int(2000 * 2 / row.value)
    sim = sim_in(small_array("connected"), every=every)
    with pytest.raises(ValueError, match="coupling interval") as err:
        sim.run(proto)
    assert f"every = {every} steps" in str(err.value)  # the interval is in the message
    report = cd.preflight(sim, proto, force=True)
    assert not report.ok and "coupling interval" in report.table()


def test_preflight_refuses_an_explicit_lubrication_step_above_its_bound() -> None:
    geom = small_array("connected")
    lub = cd.Lubrication(min_gap=10e-9, explicit=True)
    sim = sim_in(geom, dt=2e-8, lubrication=lub, allow_unstable_dt=True)
    bound = sim.suggest_timestep(0.01)["explicit_lubrication"]
    assert bound < 2e-8
    with pytest.raises(ValueError, match="explicit lubrication") as err:
        sim.run(cd.Filtration(velocity=4.5e-3, feed_fraction=0.05, duration=1e-4))
    assert f"{bound:.4g}" in str(err.value)
    # the same step with the implicit damper is not bound by it
    implicit = sim_in(geom, dt=2e-8, lubrication=cd.Lubrication(min_gap=10e-9))
    assert cd.preflight(
        implicit, cd.Filtration(velocity=4.5e-3, feed_fraction=0.05, duration=1e-4)
    ).ok
    with pytest.raises(ValueError, match="Lubrication"):
        sim_in(geom, dt=2e-8, lubrication=lub)  # refused at construction without the override


# --- protocols running --------------------------------------------------------------------


def test_filtration_feeds_its_flux(tmp_path: Path) -> None:
    """The particles entering over the run are the flux's φ u A t / V_p (to the one
    particle carried), inserted in the inlet slab."""
    geom = cd.geometry.single_pore(
        20e-6, 30e-6, 20e-6, wall=PDMS, pitch=40e-6, upstream=30e-6, downstream=20e-6
    )
    sim = sim_in(geom)
    out = tmp_path / "f.h5"
    u, t = 20e-3, 2e-3
    f = cd.Filtration(velocity=u, feed_fraction=0.05, duration=t, every=1e-4)
    sim.run(f, output=cd.Output(out, every=5e-4))
    run = cd.open(out)
    owed = 0.05 * u * geom.inlet_area * t / (math.pi / 6 * D**3)
    assert 0 <= owed - run.protocol["inserted"].sum() < 1.0
    assert run.protocol["inserted"].sum() - run.protocol["removed"].sum() == len(sim)
    lo, hi = f.inlet_slab(sim)
    assert hi[0] - lo[0] == pytest.approx(cd.protocols.FEED_SLAB_DIAMETERS * D)
    assert run.protocol["superficial_velocity"][-1] == pytest.approx(20e-3, rel=1e-3)
    assert run.run["protocols"][0]["kind"] == "filtration"
    assert "protocol: filtration" in run.info()


def test_the_studies_interval_follows_the_flow_and_the_schedule() -> None:
    # 0.1 of a 5 µm cell at 4.5 mm/s is 1.11e-4 s: 2222 steps of 5e-8 s
    assert studies.coupling_every(5e-8, 5e-6, 4.5e-3) == int(0.1 * 5e-6 / 4.5e-3 / 5e-8)
    # a ramp of 0.5 ms gets 20 fluid steps: 25 µs = 500 steps
    assert studies.coupling_every(5e-8, 5e-6, 4.5e-3, changes=0.5e-3) == 500
    assert studies.coupling_every(1.0, 5e-6, 4.5e-3) == 1  # at least every step
    # the backwash schedule's ramps are 0.5 ms; compressed 20× for the quick size
    assert studies.shortest_change(cd.Backwash.STUDY_STEPS) == pytest.approx(0.5e-3)
    assert studies.shortest_change(cd.Backwash.STUDY_STEPS, 0.05) == pytest.approx(25e-6)
    for bad in ({"speed": 0.0}, {"speed": float("nan")}):
        with pytest.raises(ValueError, match="speed"):
            studies.coupling_every(5e-8, 5e-6, **bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="changes"):
        studies.coupling_every(5e-8, 5e-6, 4.5e-3, changes=-1.0)


def test_the_feed_enters_with_the_flow() -> None:
    """Particles the filtration inserts (the prefilled channel, the refilled feed) start
    with the fluid velocity where they are, not at rest: at the first exchange the
    prefilled suspension moves down the channel at about the mean inlet velocity."""
    geom = small_array("straight")
    sim = sim_in(geom)
    sim.run(cd.Filtration(velocity=4.5e-3, feed_fraction=0.05, duration=sim.dt, prefill=True))
    v = sim.velocities[:, geom.flow_axis]
    assert len(v) > 10
    assert 0.5 * 4.5e-3 < float(np.mean(v)) < 2.5 * 4.5e-3


def feed_lattice(geom: cd.geometry.Geometry, start: float) -> NDArray[np.float64]:
    """Touching spheres on a cubic lattice of pitch D standing on the chip's floor, over
    the feed region's length from ``start`` (m along the flow) on: a deposit (attached)
    grown into it."""
    lo, hi = (np.asarray(c) for c in geom.feed_region)
    axes = [np.arange(lo[k] + 0.5 * D, hi[k] - 0.5 * D + 1e-12, D) for k in range(3)]
    axes[0] = axes[0][axes[0] - 0.5 * D >= start]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def test_a_deposit_in_the_feed_region_does_not_change_the_feed() -> None:
    """The feed is a flux (SPEC §10): a deposit standing in the feed region downstream of
    the inlet slab (attached through the floor) changes nothing of what enters, the
    particles φ u A t / V_p owed by the flow (the old top-up counted the region's
    suspension and inserted by the deposit's gaps instead)."""
    geom = cd.geometry.microchannel_array(
        "straight", wall=PDMS, rows=2, passages=2, depth=20e-6, passage_width=15e-6,
        pillar_width=15e-6, feed_length=60e-6, outlet_length=20e-6,
    )  # fmt: skip
    slab = cd.protocols.FEED_SLAB_DIAMETERS * D
    assert geom.feed_region[1][0] > slab + D
    u, t = 0.045, 2e-4
    counts = []
    for deposit in (False, True):
        sim = sim_in(geom)
        if deposit:
            sim.add_particles("ps", feed_lattice(geom, slab))
            assert len(sim) > 0 and sim.contacts().attached.all()
        n0 = len(sim)
        f = cd.Filtration(velocity=u, feed_fraction=0.05, duration=t, every=t / 4)
        sim.run(f)
        counts.append(len(sim) - n0)
    owed = int(0.05 * u * geom.inlet_area * t / (math.pi / 6 * D**3))
    assert counts == [owed, owed], (counts, owed)


def test_a_feed_that_does_not_fit_warns_and_records_the_shortfall(tmp_path: Path) -> None:
    """When the feed owed no longer fits into the inlet slab (the engine's insertion
    gives up: region too full, as when a deposit reaches the inlet), the filtration goes
    on: the particles that fit one by one enter, the rest is recorded as shortfall at
    every interval (inserted + shortfall is the feed owed), and it warns once. Here a
    feed of 0.5 at 0.3 m/s owes the slab (3 diameters deep) 0.5 × 30 µm / 15 µm = 1.0 of
    its volume per interval, more than random placement fills. Checked to fail with the
    all-or-nothing insertion (nothing inserted, every particle recorded as shortfall)."""
    geom = small_array("straight")
    sim = sim_in(geom)
    lo, hi = geom.feed_region
    # the engine's refusal, as the stage recognises it
    with pytest.raises(ValueError, match="region too full"):
        sim.insert_random("ps", lo, hi, count=10_000, max_attempts=1000)
    assert len(sim) == 0
    out = tmp_path / "full.h5"
    u, every = 0.3, 1e-4
    with pytest.warns(RuntimeWarning, match="do not fit into the inlet slab") as caught:
        sim.run(
            cd.Filtration(velocity=u, feed_fraction=0.5, duration=3 * every, every=every),
            output=cd.Output(out, every=every),
            force=True,  # the pre-flight check refuses so dense a feed
        )
    assert len([w for w in caught if "inlet slab" in str(w.message)]) == 1
    table = cd.open(out).protocol
    owed = 0.5 * u * geom.inlet_area * 3 * every / (math.pi / 6 * D**3)
    inserted, shortfall = table["inserted"], table["feed_shortfall"]
    assert len(shortfall) == 3 and (shortfall > 0).all() and inserted.sum() > 0
    assert abs(inserted.sum() + shortfall.sum() - owed) < 1.0, (inserted, shortfall, owed)


@pytest.mark.parametrize("topology", cd.geometry.TOPOLOGIES)
def test_quick_filtration_in_each_topology_deposits(tmp_path: Path, topology: str) -> None:
    geom = small_array(topology)
    dlvo = cd.DLVO(closest_approach=0.4e-9, hamaker_pp=1.4e-20, hamaker_pw=1.4e-20)
    sim = sim_in(geom, interactions=dlvo)
    out = tmp_path / "f.h5"
    sim.run(
        cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=2e-3),
        output=cd.Output(out, every=5e-4),
    )
    table = cd.open(out).protocol
    attached = table["n_attached"]
    assert attached[-1] > attached[0]  # the deposit grows
    assert attached[-1] >= 3
    if topology == "connected":
        # particles entering and depositing inside the array raise its resistance
        assert table["pressure_drop"][-1] > table["pressure_drop"][0]


def test_quick_filtration_in_the_single_pore_deposits(tmp_path: Path) -> None:
    geom = cd.geometry.single_pore(
        15e-6, 30e-6, 20e-6, wall=PDMS, pitch=35e-6, upstream=30e-6, downstream=15e-6
    )
    dlvo = cd.DLVO(closest_approach=0.4e-9, hamaker_pp=1.4e-20, hamaker_pw=1.4e-20)
    sim = sim_in(geom, interactions=dlvo)
    sim.run(cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=2e-3))
    assert np.count_nonzero(sim.contacts().attached) >= 3


def test_chained_filtration_backwash_filtration_in_one_run(tmp_path: Path) -> None:
    geom = cd.geometry.single_pore(
        15e-6, 30e-6, 20e-6, wall=PDMS, pitch=35e-6, upstream=30e-6, downstream=15e-6
    )
    dlvo = cd.DLVO(closest_approach=0.4e-9, hamaker_pp=1.4e-20, hamaker_pw=1.4e-20)
    sim = sim_in(geom, interactions=dlvo)
    out = tmp_path / "chain.h5"
    filt = cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=1.5e-3)
    wash = cd.Backwash([(0, 0), (2e-4, 30e-3), (5e-4, 30e-3)], every=1e-4)
    sim.run(
        filt + wash + cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=3e-4),
        output=cd.Output(out, every=5e-4),
    )
    run = cd.open(out)
    assert [p["kind"] for p in run.run["protocols"]] == ["filtration", "backwash", "filtration"]
    assert len(run.protocol["time"]) > 5
    # the backwash kept only attached particles: none of the loose feed survived its start
    assert wash.n0 == wash.history[0][2] and wash.n0 > 0
    eff = [h[3] for h in wash.history]
    assert all(0.0 <= e <= 1.0 for e in eff)
    assert sim.time == pytest.approx(1.5e-3 + 5e-4 + 3e-4, rel=1e-6)


def test_backwash_from_a_saved_clog_with_scaled_adhesion(tmp_path: Path) -> None:
    geom = cd.geometry.single_pore(
        15e-6, 30e-6, 20e-6, wall=PDMS, pitch=35e-6, upstream=30e-6, downstream=15e-6
    )
    dlvo = cd.DLVO(closest_approach=0.4e-9, hamaker_pp=1.4e-20, hamaker_pw=1.4e-20)
    sim = sim_in(geom, interactions=dlvo)
    clog = tmp_path / "clog.h5"
    sim.run(
        cd.Filtration(velocity=30e-3, feed_fraction=0.1, duration=1.5e-3),
        output=cd.Output(clog, every=5e-4),
    )
    n_att = int(np.count_nonzero(sim.contacts().attached))
    weak = cd.DLVO(closest_approach=0.4e-9, hamaker_pp=1.4e-20, hamaker_pw=1.4e-20, scale_pw=0.1)
    again = cd.Simulation.from_checkpoint(
        clog, fluid_cell=5e-6, coupling=cd.Coupling(every=40), interactions=weak
    )
    assert again.geometry is not None and again.geometry.name == "single_pore"
    assert again.config["interactions"]["scale_pw"] == 0.1
    wash = cd.Backwash([(0, 0), (1e-4, 50e-3), (4e-4, 50e-3)], every=1e-4)
    again.run(wash, output=cd.Output(tmp_path / "wash.h5", every=2e-4))
    assert wash.n0 == n_att
    steps = wash.efficiency_by_step()
    assert len(steps) == 1 and steps[0]["velocity"] == 50e-3


def test_cli_info_and_plot(tmp_path: Path) -> None:
    from colloidem.cli import main

    geom = small_array("staggered")
    sim = sim_in(geom)
    out = tmp_path / "run.h5"
    sim.run(
        cd.Filtration(velocity=20e-3, feed_fraction=0.05, duration=3e-4, every=1e-4),
        output=cd.Output(out, every=1e-4),
    )
    assert main(["info", str(out)]) == 0
    for what in ("pressure", "snapshot", "geometry", "coordination"):
        png = tmp_path / f"{what}.png"
        assert main(["plot", str(out), what, "--out", str(png)]) == 0
        assert png.stat().st_size > 5_000


def fixed_packing() -> tuple[cd.Simulation, NDArray[np.float64]]:
    """Four simple-cubic layers (φ = π/6) of immobile (ρ = 1e9 kg/m³) 5 µm spheres on the
    membrane of a 20 µm cake cell, coupled with the Gidaspow drag; and their centres."""
    a = D / 2
    pa = cd.materials.get("pa")
    geom = cd.geometry.cake_cell(width=20e-6, height=60e-6, wall=pa, particle_radius=a)
    heavy = studies.polystyrene("aps", density=1e9)
    sim = cd.Simulation(
        geometry=geom,
        medium=cd.Water(celsius=20, millimolar=100),
        species=[cd.Species("ps", diameter=D, material=heavy)],
        dt=1e-7,
        seed=1,
        fluid_cell=5e-6,
        coupling=cd.Coupling(every=10, drag="gidaspow"),
        allow_unstable_dt=True,
    )
    z0 = geom.parameters["membrane_surface"] + a + 1e-9
    g = (np.arange(4) + 0.5) * D
    x = np.array([(i, j, z0 + k * D * 1.0001) for i in g for j in g for k in range(4)])
    sim.add_particles("ps", x)
    return sim, x


def test_cake_resistance_of_a_fixed_packing_matches_the_solver_and_kozeny() -> None:
    """The fixed packing at 100 mbar: R_C = Δp/(η u_s) − R_M from the coupled solver
    against the Ergun–Kozeny viscous resistance 150 (1−ε)² L/(ε³ d²) that the Gidaspow
    drag encodes. Tolerance 10 %: one cell per diameter with the divided voidage resolves
    the packing only to the cell (measured: +6.5 %)."""
    sim, x = fixed_packing()
    sim.run(cd.PressureSteps([(0.0, 100e2)], duration=1e-4, every=1e-5), force=True)
    assert np.abs(sim.positions - x).max() < 1e-9  # the packing stayed put
    obs = sim.fluid_observables()
    assert obs is not None and obs["pressure_drop"] == pytest.approx(100e2, rel=1e-9)
    r_c = studies.cake_resistance(
        obs["pressure_drop"], obs["superficial_velocity"], sim.medium.viscosity, 2.4e9
    )
    eps = 1 - math.pi / 6
    ergun = 150 * (1 - eps) ** 2 * (4 * D) / (eps**3 * D**2)
    assert r_c == pytest.approx(ergun, rel=0.10)


def test_a_following_filtration_stage_continues_the_flow_through_the_cake(
    tmp_path: Path,
) -> None:
    """A stage that follows another on the same geometry (pressure steps after the cake
    filtration, SPEC §7) takes over the coupled fluid's state and changes only its
    boundary schedule: on the fixed packing held at the same 100 mbar, its first record
    has the flux the stage before ended with (to 1e-6: nothing changed). Started from the
    clean membrane's steady flow instead, it began at the clean flux Δp/(η R_M) and the
    cake was hit by that flow's drag."""
    sim, _ = fixed_packing()
    filtration = cd.Filtration(pressure=100e2, feed_fraction=0.0, duration=1e-4, every=1e-5)
    sim.run(filtration, force=True)
    before = sim.fluid_observables()
    assert before is not None
    steps = cd.PressureSteps([(0.0, 100e2)], duration=1e-5, every=1e-6)
    sim.run(steps, output=cd.Output(tmp_path / "steps.h5", every=1e-5), force=True)
    first = cd.open(tmp_path / "steps.h5").protocol["superficial_velocity"][0]
    assert first == pytest.approx(before["superficial_velocity"], rel=1e-6)


def test_attempt_records_a_blow_up_and_raises_other_errors() -> None:
    def blows_up() -> dict[str, float]:
        raise ValueError("invalid simulation: blew up at step 7 (t = 1e-6 s): particle id 3")

    def bad_input() -> dict[str, float]:
        raise ValueError("invalid dt: must be positive (s)")

    assert studies.attempt(lambda x: {"x": x}, 2.0) == {"x": 2.0}
    failed = studies.attempt(blows_up)
    assert set(failed) == {"failed"} and "step 7" in failed["failed"]
    with pytest.raises(ValueError, match="dt"):
        studies.attempt(bad_input)
