//! Inertia (density) scaling `SimulationConfig::inertia_scale` = S: the inertial mass and
//! moment are S times the particle's own, its weight and buoyancy are not, so an
//! overdamped colloid keeps its force balance (terminal velocity, adhesive rest) while its
//! relaxation time m/γ and its stable step grow by S and √S.

use colloidem_core::Vec3;
use colloidem_core::domain::Domain;
use colloidem_core::flow::Flow;
use colloidem_core::materials;
use colloidem_core::properties::WaterConfig;
use colloidem_core::simulation::{Simulation, SimulationConfig};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;

const A: f64 = 2.1e-6;

fn config(scale: f64) -> SimulationConfig {
    SimulationConfig {
        medium: WaterConfig::new(kelvin(20.0), 100.0),
        species: vec![Species::hard("ps", 2.0 * A, materials::get("aps").unwrap()).unwrap()],
        walls: vec![],
        domain: Domain::new(
            Vec3::new(-20e-6, -20e-6, -200e-6),
            Vec3::new(20e-6, 20e-6, 20e-6),
            [false; 3],
        )
        .unwrap(),
        interactions: None,
        lubrication: None,
        flow: Some(Flow::Quiescent),
        gravity: Vec3::new(0.0, 0.0, -9.81),
        dt: 1e-9,
        seed: 1,
        skin: None,
        allow_unstable_dt: false,
        inertia_scale: scale,
        events: None,
        brownian: Default::default(),
        wall_mobility: Default::default(),
    }
}

/// Velocity of one sphere released at rest after `t` s at scale `scale`, and its mass.
fn settling(scale: f64, t: f64) -> (f64, f64) {
    let mut sim = Simulation::new(config(scale)).unwrap();
    sim.add_particles(0, &[Vec3::zeros()], None).unwrap();
    sim.run_until(t).unwrap();
    let p = sim.particles();
    (p.v[0].z, p.mass[0])
}

/// A sphere settling from rest: v(t) = v_t (1 − e^{−t/τ}), v_t = (m − ρ_f V) g / γ for
/// any S, τ = S m/γ. At t = 20 τ(S = 100) both have reached v_t (to e^{−20} and the
/// drag's exact exponential step: 1e-6); at t = τ(S = 1) the scaled one is at 1 − e^{−0.01}.
/// Seen failing with the weight taken from the scaled mass: at S = 100 the sphere sank
/// 5.5e4× faster (the reference sphere is 1.8 kg/m³ denser than water).
#[test]
fn weight_is_unscaled_and_relaxation_time_scales() {
    let water = WaterConfig::new(kelvin(20.0), 100.0).resolve().unwrap();
    let ps = materials::get("aps").unwrap();
    let volume = 4.0 / 3.0 * std::f64::consts::PI * A.powi(3);
    let gamma = 6.0 * std::f64::consts::PI * water.viscosity * A;
    let v_t = -(ps.mechanical.density - water.density) * volume * 9.81 / gamma;
    let (_, m1) = settling(1.0, 1e-9);
    let (_, m100) = settling(100.0, 1e-9);
    assert!((m1 / (ps.mechanical.density * volume) - 1.0).abs() < 1e-12);
    assert!(
        (m100 / m1 / 100.0 - 1.0).abs() < 1e-12,
        "m {m1:e} → {m100:e}"
    );
    let (tau1, tau100) = (m1 / gamma, m100 / gamma);
    for s in [1.0, 100.0] {
        let (v, _) = settling(s, 20.0 * tau100);
        assert!(
            (v / v_t - 1.0).abs() < 1e-6,
            "S = {s}: v {v:e}, v_t {v_t:e}"
        );
    }
    let (v1, _) = settling(1.0, tau1);
    let (v100, _) = settling(100.0, tau1);
    let (e1, e100) = (1.0 - (-1.0f64).exp(), 1.0 - (-0.01f64).exp());
    assert!(
        (v1 / v_t / e1 - 1.0).abs() < 1e-3,
        "S = 1 at τ: {}",
        v1 / v_t
    );
    assert!(
        (v100 / v_t / e100 - 1.0).abs() < 1e-3,
        "S = 100 at τ: {}",
        v100 / v_t
    );
}

/// The Rayleigh bound grows by exactly √S and the Hertz collision time by S^{2/5}
/// (t_c ∝ m*^{2/5}, SPEC §1.5); the stable step with them.
#[test]
fn stable_step_grows_with_the_scale() {
    let one = Simulation::new(config(1.0)).unwrap();
    let r1 = one.suggest_timestep(0.01).unwrap();
    let hundred = Simulation::new(config(100.0)).unwrap();
    let r100 = hundred.suggest_timestep(0.01).unwrap();
    assert!((r100.rayleigh / r1.rayleigh / 10.0 - 1.0).abs() < 1e-12);
    assert!((r100.hertz_collision / r1.hertz_collision / 100f64.powf(0.4) - 1.0).abs() < 1e-12);
    assert!(
        r100.stable > 6.0 * r1.stable,
        "{:e} vs {:e}",
        r100.stable,
        r1.stable
    );
}

/// A checkpoint restored under another scale takes that scale's masses (a clog filtered
/// at S = 1 backwashed at S = 100); under its own it is the same state. Out-of-range scales
/// are refused, naming the parameter.
#[test]
fn restore_follows_the_configured_scale() {
    let mut sim = Simulation::new(config(1.0)).unwrap();
    sim.add_particles(0, &[Vec3::zeros(), Vec3::new(10e-6, 0.0, 0.0)], None)
        .unwrap();
    sim.run_until(1e-8).unwrap();
    let state = sim.checkpoint();
    let m1 = state.particles.mass.clone();
    let same = Simulation::from_checkpoint(config(1.0), state.clone()).unwrap();
    assert_eq!(same.particles().mass, m1);
    let scaled = Simulation::from_checkpoint(config(100.0), state).unwrap();
    for (m, m0) in scaled.particles().mass.iter().zip(&m1) {
        assert_eq!(*m, 100.0 * m0);
    }
    let i0 = sim.particles().inertia[0];
    assert_eq!(scaled.particles().inertia[0], 100.0 * i0);
    for bad in [0.5, f64::NAN, 1e7] {
        let err = Simulation::new(config(bad))
            .err()
            .expect("refused")
            .to_string();
        assert!(err.contains("inertia_scale"), "{err}");
    }
}
