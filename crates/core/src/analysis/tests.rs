//! Engine-level checks of the analysis: the attached set and backwash efficiency of a
//! constructed state in a live simulation, thresholds read off the profiles, primary vs
//! secondary attachment with them, gliding in a run, identical events after a restart and
//! for one and two threads.

use super::contacts::{State, contact_graph};
use super::events::{DEFAULT_CAUSE_WINDOW, Event, EventDetector, EventKind, EventSpec};
use super::thresholds::{default_rules, rules_with};
use super::{backwash_efficiency, clusters};
use crate::Vec3;
use crate::colloid::Family;
use crate::domain::Domain;
use crate::interactions::InteractionSpec;
use crate::materials;
use crate::profile::{ProfileRequest, profile};
use crate::properties::{WaterConfig, ZetaModel};
use crate::simulation::{Simulation, SimulationConfig, WallSpec};
use crate::species::Species;
use crate::units::kelvin;
use crate::walls::WallShape;

const A: f64 = 2.1e-6;

fn config(dt: f64, events: Option<EventSpec>) -> SimulationConfig {
    let mut ps = materials::get("aps").unwrap();
    ps.mechanical.restitution = 0.6;
    let mut pdms = materials::get("pdms").unwrap();
    pdms.mechanical.restitution = 0.6;
    SimulationConfig {
        medium: WaterConfig::new(kelvin(20.0), 100.0),
        species: vec![Species::hard("ps", 2.0 * A, ps).unwrap()],
        walls: vec![WallSpec {
            name: "floor".into(),
            shape: WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::z(),
            },
            material: pdms,
            contact_only: false,
        }],
        domain: Domain::new(
            Vec3::zeros(),
            Vec3::new(120e-6, 120e-6, 60e-6),
            [true, true, false],
        )
        .unwrap(),
        interactions: None,
        lubrication: None,
        flow: None,
        gravity: Vec3::zeros(),
        dt,
        seed: 1,
        skin: None,
        allow_unstable_dt: false,
        inertia_scale: 1.0,
        events,
        brownian: Default::default(),
        wall_mobility: Default::default(),
    }
}

/// PS on PDMS with van der Waals and double layer at 100 mM: a barrier and a secondary
/// minimum against the wall (the configuration of the DEM's secondary-minimum test).
fn secondary_minimum_config(events: Option<EventSpec>) -> SimulationConfig {
    let mut cfg = config(1.0, events);
    cfg.species[0].material.zeta = ZetaModel::Fixed(-37e-3);
    cfg.walls[0].material.zeta = ZetaModel::Fixed(-23e-3);
    cfg.interactions = Some(InteractionSpec {
        families: vec![Family::Vdw, Family::Edl],
        hamaker_pw: Some(0.6e-20),
        ..Default::default()
    });
    cfg.allow_unstable_dt = true;
    let dt = Simulation::new(cfg.clone())
        .unwrap()
        .suggest_timestep(0.01)
        .unwrap()
        .suggested;
    cfg.dt = dt;
    cfg.allow_unstable_dt = false;
    cfg
}

/// A chain of three touching the floor, a free pair, a single on the floor: 4 attached,
/// 2 clusters of ≥ 2. Removing the chain (as a backwash would) leaves 1: η = 0.75.
#[test]
fn attached_set_and_backwash_efficiency_of_a_constructed_state() {
    let mut sim = Simulation::new(config(2e-10, None)).unwrap();
    let x = [
        Vec3::new(20e-6, 20e-6, A),
        Vec3::new(20e-6, 20e-6, 3.0 * A),
        Vec3::new(20e-6, 20e-6 + 2.0 * A, 3.0 * A),
        Vec3::new(60e-6, 60e-6, 20e-6),
        Vec3::new(60e-6 + 2.0 * A, 60e-6, 20e-6),
        Vec3::new(90e-6, 30e-6, A),
    ];
    sim.add_particles(0, &x, None).unwrap();
    let rules = rules_with(&sim, None, None).unwrap();
    let count = |sim: &Simulation| {
        let state = State::of(&sim.config().domain, sim.particles(), sim.walls());
        let g = contact_graph(&state, &rules).unwrap();
        let c = clusters(&sim.particles().id, &g).unwrap();
        (c.attached.clone(), c.n_attached(), c.n_clusters())
    };
    let (attached, n0, clusters0) = count(&sim);
    assert_eq!(attached, vec![true, true, true, false, false, true]);
    assert_eq!((n0, clusters0), (4, 2));
    sim.delete_in(Vec3::new(10e-6, 10e-6, 0.0), Vec3::new(30e-6, 30e-6, 10e-6));
    let (_, n1, clusters1) = count(&sim);
    assert_eq!((n1, clusters1), (1, 1));
    let eta = backwash_efficiency(&[n0 as f64, n1 as f64]).unwrap();
    assert_eq!(eta, vec![0.0, 0.75]);
}

/// The default wall threshold lies beyond the secondary minimum and the barrier is the
/// profile's (same law and medium; the two profiles differ only in resolution and range,
/// hence 1 %); no colloid forces mean touching contacts. Particles placed at half the
/// barrier gap and at the secondary minimum attach in the primary and the secondary one.
#[test]
fn profile_thresholds_tell_primary_from_secondary() {
    let cfg = secondary_minimum_config(None);
    let sim = Simulation::new(cfg.clone()).unwrap();
    let rules = default_rules(&sim).unwrap();
    let p = profile(&ProfileRequest {
        particle: cfg.species[0].material.clone(),
        radius: A,
        other: cfg.walls[0].material.clone(),
        other_radius: None,
        medium: cfg.medium.clone(),
        interactions: cfg.interactions.clone().unwrap(),
        d_max: 100e-9,
        points: 20000,
    })
    .unwrap();
    let barrier = p.barrier.expect("a barrier").distance;
    let secondary = p.secondary_minimum.expect("a secondary minimum").distance;
    let wall = rules.wall(0, 0);
    assert!((wall.barrier.unwrap() / barrier - 1.0).abs() < 0.01);
    assert!(wall.gap > secondary * 1.01, "{} vs {secondary}", wall.gap);
    let bare = default_rules(&Simulation::new(config(2e-10, None)).unwrap()).unwrap();
    assert_eq!((bare.pair(0, 0).gap, bare.wall(0, 0).gap), (0.0, 0.0));

    let spec = EventSpec {
        every: 1,
        bond_gap: None,
        wall_gap: None,
        glide_speed: 1e-4,
        cause_window: DEFAULT_CAUSE_WINDOW,
    };
    let mut detector = EventDetector::new(spec, rules).unwrap();
    let observe = |d: &mut EventDetector, step: u64, gaps: [f64; 2]| {
        let x = [
            Vec3::new(20e-6, 20e-6, A + gaps[0]),
            Vec3::new(60e-6, 20e-6, A + gaps[1]),
        ];
        let state = State {
            domain: &sim.config().domain,
            ids: &[0, 1],
            species: &[0, 0],
            positions: &x,
            radii: &[A, A],
            walls: sim.walls(),
        };
        d.after_step(step, 0.0, &state, &[Vec3::zeros(); 2])
            .unwrap();
    };
    observe(&mut detector, 1, [10.0 * A, 10.0 * A]);
    observe(&mut detector, 2, [0.5 * barrier, secondary]);
    let kinds: Vec<EventKind> = detector.events().iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        vec![EventKind::AttachPrimary, EventKind::AttachSecondary]
    );
}

/// A particle held in the wall's secondary minimum and pushed along the wall by a body
/// force speeds up past the glide speed: one glide event in the whole run, nothing else.
#[test]
fn glide_is_logged_once_in_a_run() {
    let spec = EventSpec {
        every: 20,
        bond_gap: None,
        wall_gap: None,
        glide_speed: 1e-4,
        cause_window: DEFAULT_CAUSE_WINDOW,
    };
    let mut cfg = secondary_minimum_config(Some(spec));
    cfg.gravity = Vec3::new(1e6, 0.0, 0.0);
    let probe = Simulation::new(cfg.clone()).unwrap();
    let p = profile(&ProfileRequest {
        particle: cfg.species[0].material.clone(),
        radius: A,
        other: cfg.walls[0].material.clone(),
        other_radius: None,
        medium: cfg.medium.clone(),
        interactions: cfg.interactions.clone().unwrap(),
        d_max: 100e-9,
        points: 20000,
    })
    .unwrap();
    drop(probe);
    let gap = p.secondary_minimum.unwrap().distance;
    let mut sim = Simulation::new(cfg).unwrap();
    sim.add_particles(0, &[Vec3::new(20e-6, 20e-6, A + gap)], None)
        .unwrap();
    // buoyant acceleration 1e6 · (1 − ρ_f/ρ_p) ≈ 2e3 m/s² for PS: past 1e-4 m/s after ≈ 0.1 µs
    sim.run_until(2e-6).unwrap();
    assert!(sim.particles().v[0].x > 1e-3, "{}", sim.particles().v[0].x);
    let events = sim.events().unwrap().events();
    let kinds: Vec<EventKind> = events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, vec![EventKind::Glide]);
    let g = events[0].gap.unwrap();
    assert!(
        (g / gap - 1.0).abs() < 0.05,
        "glides at {g:e}, minimum at {gap:e}"
    );
}

/// 24 × 24 × 4 spheres on a lattice over the floor, moving in different directions (speeds
/// of 1–6 cm/s, so 0.1–0.4 nm per 25 steps), with the bond gap 0.3 nm above the lattice
/// gap along y (chains of 24 along y start bonded, x and z are spaced 5 % wider; separating
/// neighbours break the chains) and the wall gap 0.3 nm below the bottom layer's (it
/// attaches after ≈ 150 steps).
fn lattice_run(threads: usize, restart_at: Option<u64>) -> Vec<Event> {
    let s = 2.2 * A;
    let spec = EventSpec {
        every: 25,
        bond_gap: Some(s - 2.0 * A + 3e-10),
        wall_gap: Some(0.05 * A - 3e-10),
        glide_speed: 1e-4,
        cause_window: DEFAULT_CAUSE_WINDOW,
    };
    let cfg = config(2e-10, Some(spec));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(cfg.clone()).unwrap();
        let mut x = Vec::new();
        for i in 0..24 {
            for j in 0..24 {
                for k in 0..4 {
                    x.push(Vec3::new(
                        (i as f64 + 0.5) * s * 1.05,
                        (j as f64 + 0.5) * s,
                        1.05 * A + k as f64 * s * 1.05,
                    ));
                }
            }
        }
        let v: Vec<Vec3> = (0..x.len())
            .map(|i| {
                Vec3::new(
                    ((i % 7) as f64 - 3.0) * 1e-2,
                    ((i % 5) as f64 - 2.0) * 1e-2,
                    -1e-2,
                )
            })
            .collect();
        sim.add_particles(0, &x, Some(&v)).unwrap();
        let total = 300;
        if let Some(at) = restart_at {
            sim.step(at).unwrap();
            let state = sim.checkpoint();
            sim = Simulation::from_checkpoint(cfg.clone(), state).unwrap();
            sim.step(total - at).unwrap();
        } else {
            sim.step(total).unwrap();
        }
        sim.events().unwrap().events().to_vec()
    })
}

/// The event log is the same for one and two threads and after a restart mid-run (the
/// detector state is in the checkpoint); bonds and attachments do change in the run.
#[test]
fn events_identical_across_threads_and_restart() {
    let one = lattice_run(1, None);
    let kinds: std::collections::BTreeSet<EventKind> = one.iter().map(|e| e.kind).collect();
    assert!(kinds.contains(&EventKind::AttachPrimary), "{kinds:?}");
    assert!(kinds.contains(&EventKind::ClusterBreak), "{kinds:?}");
    assert!(one.len() > 20, "{}", one.len());
    assert_eq!(one, lattice_run(2, None));
    assert_eq!(one, lattice_run(1, Some(140)));
}

/// The detector state goes through the HDF5 checkpoint unchanged.
#[cfg(feature = "hdf5")]
#[test]
fn event_state_through_an_hdf5_checkpoint() {
    use crate::io::run::{RunWriter, read_checkpoint};
    let spec = EventSpec {
        every: 1,
        bond_gap: None,
        wall_gap: None,
        glide_speed: 1e-4,
        cause_window: DEFAULT_CAUSE_WINDOW,
    };
    let spec = EventSpec {
        wall_gap: Some(0.01 * A - 1e-9),
        ..spec
    };
    let mut sim = Simulation::new(config(2e-10, Some(spec))).unwrap();
    sim.add_particles(
        0,
        &[Vec3::new(20e-6, 20e-6, 1.01 * A)],
        Some(&[Vec3::new(1e-2, 0.0, -5e-2)]),
    )
    .unwrap();
    sim.step(200).unwrap();
    let state = sim.checkpoint();
    assert!(!state.events.as_ref().unwrap().events.is_empty());
    let path = std::env::temp_dir().join(format!("colloidem-events-{}.h5", std::process::id()));
    let mut w = RunWriter::create(&path, "{}").unwrap();
    w.write_checkpoint(&state).unwrap();
    drop(w);
    let (_, back) = read_checkpoint(&path).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(back.events, state.events);
}
