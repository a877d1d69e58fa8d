//! Brownian motion in the bulk (issue 27 §1, `colloidem_core::brownian`): free diffusion
//! in a periodic box, in fluid at rest, no colloid forces, the particles on a lattice
//! spaced wide enough that none meets another over a run.

use std::f64::consts::PI;

use colloidem_core::Vec3;
use colloidem_core::brownian::Brownian;
use colloidem_core::domain::Domain;
use colloidem_core::flow::Flow;
use colloidem_core::materials;
use colloidem_core::properties::WaterConfig;
use colloidem_core::simulation::{LubricationSpec, Simulation, SimulationConfig};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;

/// A free-diffusion case: the simulation and its particles' m, I, γ and kT.
struct Case {
    sim: Simulation,
    m: f64,
    inertia: f64,
    gamma: f64,
    kt: f64,
}

impl Case {
    /// `per_side`³ particles of diameter `d` on a cubic lattice of spacing 8 radii in a
    /// periodic box of water at 20 °C at rest, steps of `dt_over_tau` × m/γ, at rest.
    fn new(d: f64, per_side: usize, dt_over_tau: f64, seed: u64) -> Self {
        let a = 0.5 * d;
        let species = Species::hard("p", d, materials::get("aps").unwrap()).unwrap();
        let medium = WaterConfig::new(kelvin(20.0), 100.0);
        let water = medium.resolve().unwrap();
        let (m, inertia) = (species.mass(), species.inertia());
        let gamma = 6.0 * PI * water.viscosity * a;
        let spacing = 8.0 * a;
        let side = per_side as f64 * spacing;
        let config = SimulationConfig {
            medium,
            species: vec![species],
            walls: Vec::new(),
            domain: Domain::new(Vec3::zeros(), Vec3::repeat(side), [true; 3]).unwrap(),
            interactions: None,
            lubrication: None,
            flow: Some(Flow::Quiescent),
            gravity: Vec3::zeros(),
            dt: dt_over_tau * m / gamma,
            seed,
            skin: Some(2.0 * a),
            // the Hertz bound is far below these steps; no two particles meet
            allow_unstable_dt: true,
            inertia_scale: 1.0,
            events: None,
            brownian: Brownian::Auto,
            wall_mobility: Default::default(),
        };
        let mut sim = Simulation::new(config).unwrap();
        let mut x = Vec::new();
        for i in 0..per_side {
            for j in 0..per_side {
                for k in 0..per_side {
                    x.push((Vec3::new(i as f64, j as f64, k as f64) + Vec3::repeat(0.5)) * spacing);
                }
            }
        }
        sim.add_particles(0, &x, None).unwrap();
        let kt = sim.water().thermal_energy();
        Self {
            sim,
            m,
            inertia,
            gamma,
            kt,
        }
    }

    /// ⟨m v_i²⟩/kT and ⟨I ω_i²⟩/kT over all particles and components after each of
    /// `steps` steps (after `warm` steps), with the standard errors of batch means over
    /// batches of `batch` steps (longer than the correlation times).
    fn equipartition(&mut self, warm: u64, steps: usize, batch: usize) -> [(f64, f64); 2] {
        self.sim.step(warm).unwrap();
        let mut sums = [Vec::new(), Vec::new()];
        let (mut acc, mut count) = ([0.0; 2], 0);
        for _ in 0..steps {
            self.sim.step(1).unwrap();
            let p = self.sim.particles();
            acc[0] += p.v.iter().map(|v| v.norm_squared()).sum::<f64>() * self.m / self.kt;
            acc[1] += p.w.iter().map(|w| w.norm_squared()).sum::<f64>() * self.inertia / self.kt;
            count += 1;
            if count == batch {
                let n = (3 * p.len() * batch) as f64;
                for k in 0..2 {
                    sums[k].push(acc[k] / n);
                }
                (acc, count) = ([0.0; 2], 0);
            }
        }
        sums.map(|b| mean_and_error(&b))
    }

    /// D/(kT/γ) from the displacements over windows of `window` steps (`windows` of
    /// them, one after the other, per particle and component), each mean-squared
    /// displacement divided by the exact Ornstein–Uhlenbeck 2D(t − τ(1 − e^{−t/τ})), with
    /// the standard error over windows.
    fn diffusion(&mut self, window: usize, windows: usize) -> (f64, f64) {
        let tau = self.m / self.gamma;
        let dt = self.sim.config().dt;
        let t = window as f64 * dt;
        let domain = self.sim.config().domain;
        let scale = 2.0 * self.kt / self.gamma * (t - tau * (-(-t / tau).exp_m1()));
        let mut estimates = Vec::new();
        for _ in 0..windows {
            let mut disp = vec![Vec3::zeros(); self.sim.particles().len()];
            let mut before = self.sim.particles().x.clone();
            for _ in 0..window {
                self.sim.step(1).unwrap();
                let p = self.sim.particles();
                for (k, d) in disp.iter_mut().enumerate() {
                    *d += domain.minimum_image(p.x[k] - before[k]);
                }
                before.clone_from(&p.x);
            }
            let msd = disp.iter().map(|d| d.norm_squared()).sum::<f64>() / (3 * disp.len()) as f64;
            estimates.push(msd / scale);
        }
        mean_and_error(&estimates)
    }
}

fn mean_and_error(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Equipartition ⟨½ m v_i²⟩ = ½ kT and ⟨½ I ω_i²⟩ = ½ kT within 1 % (the test's own
/// tolerance), at steps 0.1 and 100 times m/γ (rotation: 0.33 and 333 × I/γ_r), 500 nm
/// spheres. 1000 particles: at 0.1 m/γ 3000 steps (velocity correlation time 10 steps),
/// at 100 m/γ 300 steps (every step independent): each batch-means standard error is
/// asserted below 0.25 %, so 1 % is at least 4 standard errors. Checked to fail (ratio
/// 0.51 at 0.1 m/γ) with 1 − e^{−x} in place of 1 − e^{−2x} in the noise variances.
#[test]
fn equipartition_at_short_and_long_steps() {
    for (dt_over_tau, warm, steps, batch) in [(0.1, 200, 3000, 100), (100.0, 2, 300, 10)] {
        let mut case = Case::new(500e-9, 10, dt_over_tau, 3);
        let [(trans, e_t), (rot, e_r)] = case.equipartition(warm, steps, batch);
        println!(
            "dt = {dt_over_tau} m/γ: m v²/kT = {trans:.5} ± {e_t:.5}, I ω²/kT = {rot:.5} ± {e_r:.5}"
        );
        assert!(e_t < 2.5e-3 && e_r < 2.5e-3, "too few samples");
        assert!(
            (trans - 1.0).abs() < 0.01,
            "dt = {dt_over_tau} m/γ: {trans}"
        );
        assert!((rot - 1.0).abs() < 0.01, "dt = {dt_over_tau} m/γ: {rot}");
    }
}

/// The diffusion coefficient from the mean-squared displacement equals kT/(6πηa) within
/// 2 % for 500 nm and 100 nm spheres, at steps 100 and 0.1 times m/γ. 1000 particles;
/// 100 m/γ: 100 windows of 10 steps (3e5 samples, standard error 0.26 %); 0.1 m/γ: 40
/// windows of 500 steps (50 m/γ; 1.2e5 samples, 0.41 %). The standard errors are
/// asserted below 0.5 %, so 2 % is at least 4 of them. Checked to fail with the same
/// noise c = 1 − e^{−2x} in both half kicks (D = kT/γ · x coth x, 50 times too large at
/// 100 m/γ: the particles meet and the run blows up within 700 steps).
#[test]
fn diffusion_coefficient_is_stokes_einstein() {
    for d in [500e-9, 100e-9] {
        for (dt_over_tau, window, windows) in [(100.0, 10, 100), (0.1, 500, 40)] {
            let mut case = Case::new(d, 10, dt_over_tau, (1e9 * d) as u64);
            let (ratio, err) = case.diffusion(window, windows);
            println!("d = {d:e} m, dt = {dt_over_tau} m/γ: D/(kT/γ) = {ratio:.5} ± {err:.5}");
            assert!(err < 5e-3, "too few samples");
            assert!(
                (ratio - 1.0).abs() < 0.02,
                "d = {d}, dt = {dt_over_tau}: {ratio}"
            );
        }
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

/// 1 and 2 threads give bit-identical trajectories: 9261 particles (above the passes'
/// parallel threshold, reordered along the Morton curve at the first step), 30 steps of
/// m/γ. Checked to fail with the worker thread's index mixed into the noise's key.
#[test]
fn trajectory_is_the_same_for_any_thread_count() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut case = Case::new(100e-9, 21, 1.0, 5);
                case.sim.step(30).unwrap();
                bits(&case.sim)
            })
    };
    let one = run(1);
    assert!(one == run(2), "the trajectory depends on the thread count");
}

/// A run restarted from a checkpoint continues bit-identically: 20 + 20 steps against 40,
/// compared through the whole checkpoint (particles, forces, drags). Checked to fail with
/// the noise keyed by the steps since the simulation was built instead of `steps`.
#[test]
fn checkpoint_restart_continues_bit_identically() {
    let mut case = Case::new(100e-9, 6, 1.0, 9);
    case.sim.step(20).unwrap();
    let ckpt = case.sim.checkpoint();
    let mut restored = Simulation::from_checkpoint(case.sim.config().clone(), ckpt).unwrap();
    case.sim.step(20).unwrap();
    restored.step(20).unwrap();
    assert!(bits(&restored) == bits(&case.sim));
    assert_eq!(restored.checkpoint(), case.sim.checkpoint());
}

/// `auto` turns Brownian motion on for 100 nm and 500 nm spheres and off for the
/// studies' 4–5 µm ones at 20 and 80 °C; `off` leaves the particles at rest; `on`
/// without a fluid is refused naming `brownian`; the default is not serialised and an
/// unknown value is refused.
#[test]
fn settings() {
    let ps = materials::get("aps").unwrap();
    for celsius in [20.0, 80.0] {
        let water = WaterConfig::new(kelvin(celsius), 100.0).resolve().unwrap();
        for (d, on) in [(100e-9, true), (500e-9, true), (4e-6, false), (5e-6, false)] {
            let s = Species::hard("p", d, ps.clone()).unwrap();
            assert_eq!(
                Brownian::Auto.applies(&s, &water),
                on,
                "{d} at {celsius} °C"
            );
        }
    }
    let mut off = Case::new(100e-9, 3, 1.0, 1);
    let mut config = off.sim.config().clone();
    config.brownian = Brownian::Off;
    off.sim = Simulation::new(config.clone()).unwrap();
    off.sim
        .add_particles(0, &[Vec3::repeat(1e-7)], None)
        .unwrap();
    off.sim.step(5).unwrap();
    assert_eq!(off.sim.particles().v[0], Vec3::zeros());
    let json = serde_json::to_string(&config).unwrap();
    assert!(json.contains("\"brownian\":\"off\""));
    config.brownian = Brownian::Auto;
    assert!(!serde_json::to_string(&config).unwrap().contains("brownian"));
    let bad = json.replace("\"brownian\":\"off\"", "\"brownian\":\"sometimes\"");
    assert!(serde_json::from_str::<SimulationConfig>(&bad).is_err());
    config.brownian = Brownian::On;
    config.flow = None;
    let mut dry = Simulation::new(config).unwrap();
    dry.add_particles(0, &[Vec3::repeat(1e-7)], None).unwrap();
    let err = dry.step(1).unwrap_err().to_string();
    assert!(err.contains("brownian"), "{err}");
}

/// The Brownian kicks compose with the implicit lubrication sweep: lubrication switched
/// on for particles out of its range leaves the trajectory bit-identical, and a pair
/// 2 % of a radius apart steps 200 relaxation times stably (no pairwise noise yet: the
/// sweep damps the pair's relative motion).
#[test]
fn composes_with_implicit_lubrication() {
    let lubricated = |case: &Case| {
        let mut config = case.sim.config().clone();
        config.lubrication = Some(LubricationSpec {
            min_gap: 1e-10,
            range: None,
            explicit: false,
        });
        Simulation::new(config).unwrap()
    };
    let mut plain = Case::new(100e-9, 4, 1.0, 2);
    let mut with = lubricated(&plain);
    with.add_particles(0, &plain.sim.particles().x.clone(), None)
        .unwrap();
    plain.sim.step(50).unwrap();
    with.step(50).unwrap();
    assert!(bits(&plain.sim) == bits(&with));
    let pair = Case::new(100e-9, 2, 1.0, 2);
    let mut sim = lubricated(&pair);
    let c = Vec3::repeat(4.0 * 50e-9);
    let x = [c, c + Vec3::new(2.02 * 50e-9, 0.0, 0.0)];
    sim.add_particles(0, &x, None).unwrap();
    sim.step(200).unwrap();
    let p = sim.particles();
    assert!(p.v.iter().all(|v| v.iter().all(|c| c.is_finite())));
    assert!((p.x[0] - p.x[1]).norm() > 2.0 * 50e-9);
}
