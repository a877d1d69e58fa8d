//! Brownian motion near a plane wall (issue 27 §2, `colloidem_core::walls::mobility`):
//! 500 nm spheres in water at rest above a wall at z = 0, no colloid forces, on a lattice
//! spaced wide enough that none meets another over a run.

use std::f64::consts::PI;

use colloidem_core::Vec3;
use colloidem_core::brownian::Brownian;
use colloidem_core::domain::Domain;
use colloidem_core::flow::Flow;
use colloidem_core::materials;
use colloidem_core::properties::WaterConfig;
use colloidem_core::simulation::{Simulation, SimulationConfig, WallSpec};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;
use colloidem_core::walls::WallShape;
use colloidem_core::walls::mobility::{self, WallMobility};

/// Radius of the spheres, m.
const A: f64 = 250e-9;

/// A wall at z = 0 under a periodic box of side `per_side` × 4a in x and y, 80a high,
/// water at 20 °C at rest, steps of `dt` s, the correction `law`.
fn config(law: WallMobility, per_side: usize, dt: f64, seed: u64) -> SimulationConfig {
    let species = Species::hard("p", 2.0 * A, materials::get("aps").unwrap()).unwrap();
    let side = per_side as f64 * 4.0 * A;
    SimulationConfig {
        medium: WaterConfig::new(kelvin(20.0), 100.0),
        species: vec![species],
        walls: vec![WallSpec {
            name: "floor".into(),
            shape: WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::z(),
            },
            material: materials::get("pdms").unwrap(),
            contact_only: false,
        }],
        domain: Domain::new(
            Vec3::zeros(),
            Vec3::new(side, side, 80.0 * A),
            [true, true, false],
        )
        .unwrap(),
        interactions: None,
        lubrication: None,
        flow: Some(Flow::Quiescent),
        gravity: Vec3::zeros(),
        dt,
        seed,
        skin: Some(A),
        // the Hertz bound is far below these steps; no particle meets another or the wall
        allow_unstable_dt: true,
        inertia_scale: 1.0,
        events: None,
        brownian: Brownian::On,
        wall_mobility: law,
    }
}

/// Lattice sites (i, j) at 4a spacing, the centre at gap `gaps[(i + j) % gaps.len()]`.
fn lattice(per_side: usize, gaps: &[f64]) -> Vec<Vec3> {
    let mut x = Vec::new();
    for i in 0..per_side {
        for j in 0..per_side {
            let h = gaps[(i + j) % gaps.len()];
            x.push(Vec3::new(
                (i as f64 + 0.5) * 4.0 * A,
                (j as f64 + 0.5) * 4.0 * A,
                A + h,
            ));
        }
    }
    x
}

/// Normal and parallel diffusivity against the correction at three gaps, h/a = 0.25, 1
/// and 4 (λ⊥ = 0.196, 0.470, 0.754 by Brenner's series; λ∥ = 0.588, 0.721, 0.880), within
/// 5 % each. 3 × 1200 particles, 40 windows of 10 steps of 1 µs (330 m/γ: every step's
/// displacement independent); a window's mean-squared displacement per direction is
/// compared with the exact Ornstein–Uhlenbeck one, 2D(t − τ(1 − e^{−t/τ})), τ = m/γ_d,
/// at the gap where the window starts (the gap changes by 1–4 nm over a window, 0.6–6 %
/// of the gap, whose first-order effect averages out). 48 000 windows per gap: standard
/// error 0.65 % normal, 0.46 % parallel, so 5 % is over 7 standard errors (measured/
/// predicted 1.008, 1.003, 0.995 normal; 0.998, 1.003, 1.003 parallel). Checked to fail
/// with the run's `wall_mobility = "off"` (over 4 windows D⊥ comes out 5.2 times the
/// prediction at h/a = 0.25; over 40 some particles reach the wall and the run stops) and
/// with the normal and parallel factors swapped in `WallDrag::new` (D⊥ 2.79, D∥ 0.36
/// times the prediction at h/a = 0.25).
#[test]
fn normal_and_parallel_diffusivity_follow_brenner_at_three_gaps() {
    let gaps = [0.25 * A, A, 4.0 * A];
    let per_side = 60;
    let dt = 1e-6;
    let law = WallMobility::Brenner;
    let mut sim = Simulation::new(config(law, per_side, dt, 3)).unwrap();
    sim.add_particles(0, &lattice(per_side, &gaps), None)
        .unwrap();
    let water = sim.water().clone();
    let (kt, gamma) = (water.thermal_energy(), 6.0 * PI * water.viscosity * A);
    let m = sim.species(0).unwrap().mass();
    let d0 = kt / gamma;
    let (window, windows) = (10, 40);
    let t = window as f64 * dt;
    let ou = |lambda: f64| {
        let tau = m * lambda / gamma;
        2.0 * d0 * lambda * (t - tau * (-(-t / tau).exp_m1()))
    };
    let domain = sim.config().domain;
    // per gap: Σ Δz², Σ predicted; Σ (Δx² + Δy²)/2, Σ predicted
    let mut sums = [[0.0; 4]; 3];
    let n = sim.particles().len();
    // every particle's lattice gap index, by id (ids are 0..n in insertion order)
    let layer: Vec<usize> = (0..per_side * per_side)
        .map(|k| (k / per_side + k % per_side) % 3)
        .collect();
    let by_id = |sim: &Simulation| {
        let p = sim.particles();
        let mut x = vec![Vec3::zeros(); n];
        for k in 0..p.len() {
            x[p.id[k] as usize] = p.x[k];
        }
        x
    };
    for _ in 0..windows {
        let start = by_id(&sim);
        let mut disp = vec![Vec3::zeros(); n];
        let mut before = start.clone();
        for _ in 0..window {
            sim.step(1).unwrap();
            let now = by_id(&sim);
            for k in 0..n {
                disp[k] += domain.minimum_image(now[k] - before[k]);
            }
            before = now;
        }
        for k in 0..n {
            let g = (start[k].z - A) / A;
            let s = &mut sums[layer[k]];
            s[0] += disp[k].z * disp[k].z;
            s[1] += ou(law.normal(g));
            s[2] += 0.5 * (disp[k].x * disp[k].x + disp[k].y * disp[k].y);
            s[3] += ou(law.parallel(g));
        }
    }
    assert_eq!(sim.particles().len(), n, "a particle left the box");
    for (i, s) in sums.iter().enumerate() {
        let (normal, parallel) = (s[0] / s[1], s[2] / s[3]);
        println!(
            "h/a = {}: D⊥ measured/predicted {normal:.4}, D∥ {parallel:.4}",
            gaps[i] / A
        );
        assert!((normal - 1.0).abs() < 0.05, "gap {i}: normal {normal}");
        assert!(
            (parallel - 1.0).abs() < 0.05,
            "gap {i}: parallel {parallel}"
        );
    }
}

fn bits(sim: &Simulation) -> Vec<u64> {
    let p = sim.particles();
    (0..p.len())
        .flat_map(|k| [p.x[k], p.v[k], p.w[k]])
        .flat_map(|v| [v.x, v.y, v.z])
        .map(f64::to_bits)
        .chain(p.id.iter().copied())
        .collect()
}

/// Particles beyond the range of every wall move exactly as with the correction off
/// (bit-identical over 50 steps), and near the wall the trajectory is the same for 1 and
/// 2 threads (4900 particles, reordered along the Morton curve at the first step).
/// Checked to fail with the kick's bulk test dropped (the per-axis path rounds
/// differently from the isotropic one).
#[test]
fn bulk_unchanged_and_independent_of_threads() {
    let run = |law: WallMobility, h: f64, threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut sim = Simulation::new(config(law, 70, 1e-7, 4)).unwrap();
                sim.add_particles(0, &lattice(70, &[h, 2.0 * h]), None)
                    .unwrap();
                sim.step(50).unwrap();
                bits(&sim)
            })
    };
    let far = 1.01 * mobility::RANGE * A;
    assert!(run(WallMobility::Off, far, 1) == run(WallMobility::Brenner, far, 1));
    let near = run(WallMobility::Brenner, 0.3 * A, 1);
    assert!(near != run(WallMobility::Off, 0.3 * A, 1));
    assert!(near == run(WallMobility::Brenner, 0.3 * A, 2));
}

/// `wall_mobility` is left out of a configuration when off, read back by name, refused
/// naming the parameter when unknown, and refused without a fluid (naming it).
#[test]
fn setting_is_named_and_checked() {
    let mut c = config(WallMobility::Off, 4, 1e-7, 1);
    assert!(!serde_json::to_string(&c).unwrap().contains("wall_mobility"));
    c.wall_mobility = WallMobility::BevanPrieve;
    let json = serde_json::to_string(&c).unwrap();
    assert!(json.contains("\"wall_mobility\":\"bevan_prieve\""));
    let back: SimulationConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back.wall_mobility, WallMobility::BevanPrieve);
    let bad = json.replace("bevan_prieve", "faxen");
    let err = serde_json::from_str::<SimulationConfig>(&bad)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("wall_mobility") && err.contains("brenner"),
        "{err}"
    );
    c.flow = None;
    c.brownian = Brownian::Off;
    let mut dry = Simulation::new(c).unwrap();
    dry.add_particles(0, &[Vec3::new(A, A, 2.0 * A)], None)
        .unwrap();
    let err = dry.step(1).unwrap_err().to_string();
    assert!(err.contains("wall_mobility"), "{err}");
}
