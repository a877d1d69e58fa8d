//! A coupled DEM + fluid settling case in a fully periodic box (see `settling.rs`).
#![allow(dead_code)]

use std::f64::consts::PI;

use colloidem_core::Vec3;
use colloidem_core::domain::Domain;
use colloidem_core::materials;
use colloidem_core::properties::WaterConfig;
use colloidem_core::simulation::{InsertionTarget, Simulation, SimulationConfig};
use colloidem_core::species::Species;
use colloidem_core::units::kelvin;
use colloidem_fluid::Grid;
use colloidem_fluid::coupling::{CoupledFluid, CouplingConfig};
use colloidem_fluid::drag::DragLaw;
use colloidem_fluid::smoothing::SmoothingScheme;
use colloidem_fluid::solver::{FluidConfig, FluidSolver};
use colloidem_fluid::voidage::VoidageMethod;

/// Particle density, kg/m³ (heavy: fast settling, long relaxation time τ_p).
pub const RHO_P: f64 = 1e4;
/// Gravity, m/s².
pub const G: f64 = 9.81;

/// What to settle.
pub struct Case {
    /// Particle diameter, m.
    pub d: f64,
    /// Cells per axis of the cubic periodic box.
    pub cells: usize,
    /// Cell size, m.
    pub h: f64,
    /// Initial centres (empty: random insertion to `fill`).
    pub positions: Vec<Vec3>,
    pub drag: DragLaw,
    pub smoothing_length: Option<f64>,
    pub smoothing_scheme: SmoothingScheme,
    pub correction: bool,
    /// DEM steps per fluid step.
    pub every: u64,
}

/// The measured settling.
pub struct Settled {
    /// Mean settling velocity relative to the mixture's zero-volume-flux frame, m/s
    /// (downward positive).
    pub velocity: f64,
    /// Stokes velocity of one sphere, W/(3πηd), m/s.
    pub stokes: f64,
    /// Solid volume fraction of the box.
    pub volume_fraction: f64,
}

/// Hasimoto's (1959) settling factor of a simple cubic array of spheres at volume
/// fraction φ: 1 − 1.7601 φ^{1/3} + φ.
pub fn hasimoto_factor(phi: f64) -> f64 {
    1.0 - 1.7601 * phi.cbrt() + phi
}

/// A simulation of the case: soft frictionless spheres (E = 10 kPa: contacts last
/// ≫ Δt, overlaps stay ≪ d), gravity −z, the mean pressure gradient as a body force.
/// `fill`: random insertion to this volume fraction when `case.positions` is empty.
pub fn build(case: &Case, fill: f64) -> (Simulation, f64) {
    let l = case.cells as f64 * case.h;
    let mut m = materials::get("aps").unwrap();
    m.mechanical.density = RHO_P;
    m.mechanical.young = 1e4;
    m.mechanical.friction = 0.0;
    m.mechanical.rolling_friction = 0.0;
    let medium = WaterConfig::new(kelvin(20.0), 100.0);
    let config = |dt: f64, gravity: f64| SimulationConfig {
        medium: medium.clone(),
        species: vec![Species::hard("s", case.d, m.clone()).unwrap()],
        walls: vec![],
        domain: Domain::new(Vec3::zeros(), Vec3::new(l, l, l), [true; 3]).unwrap(),
        interactions: None,
        lubrication: None,
        flow: None,
        gravity: Vec3::new(0.0, 0.0, -gravity),
        dt,
        seed: 7,
        skin: None,
        allow_unstable_dt: true,
        inertia_scale: 1.0,
        events: None,
        brownian: Default::default(),
        wall_mobility: Default::default(),
    };
    let mut probe = Simulation::new(config(1e-9, G)).unwrap();
    let (eta, rho_f) = (probe.water().viscosity, probe.water().density);
    let positions = if case.positions.is_empty() {
        probe
            .insert_random(
                0,
                Vec3::zeros(),
                Vec3::new(l, l, l),
                InsertionTarget::VolumeFraction(fill),
                10_000_000,
            )
            .unwrap();
        probe.particles().x.clone()
    } else {
        case.positions.clone()
    };
    let vp = PI / 6.0 * case.d.powi(3);
    let n = positions.len() as f64;
    let weight = (RHO_P - rho_f) * vp * G;
    let volume = l * l * l;
    // The mean pressure gradient of a column, −∇p = φ(ρ_p − ρ_f) g = ΣW/V, as a body
    // force: on the fluid (entering as ε f) and on the particles (V_p f against their
    // weight, i.e. gravity × (1 − φ)); together they cancel ΣW.
    let phi = n * vp / volume;
    let f = body_force(case, n, rho_f);
    // particle relaxation time m/(3πηd); explicit drag needs Δt < 2 τ/(1 + β_eff/β)
    let tau = RHO_P * vp / (3.0 * PI * eta * case.d);
    let dt = tau / 8.0;
    let mut sim = Simulation::new(config(dt, G * (1.0 - phi))).unwrap();
    sim.add_particles(0, &positions, None).unwrap();
    sim.set_fluid(Box::new(fluid(case, f, eta, rho_f, dt)));
    (sim, weight / (3.0 * PI * eta * case.d))
}

/// The mean pressure gradient ΣW/V (N/m³) of `n` particles of the case.
pub fn body_force(case: &Case, n: f64, rho_f: f64) -> f64 {
    let l = case.cells as f64 * case.h;
    n * (RHO_P - rho_f) * PI / 6.0 * case.d.powi(3) * G / (l * l * l)
}

/// The coupled fluid of the case: a periodic box with the body force `f` (N/m³, +z).
pub fn fluid(case: &Case, f: f64, eta: f64, rho_f: f64, dt: f64) -> CoupledFluid {
    let l = case.cells as f64 * case.h;
    let grid = Grid::new(
        Vec3::zeros(),
        Vec3::new(l, l, l),
        [case.cells; 3],
        [true; 3],
    )
    .unwrap();
    let solver = FluidSolver::new(
        FluidConfig::new(grid, eta, rho_f).with_body_force(Vec3::new(0.0, 0.0, f)),
        &[],
    )
    .unwrap();
    let coupling = CouplingConfig {
        every: case.every,
        drag: case.drag,
        voidage: VoidageMethod::Divided { markers: 29 },
        min_voidage: 0.1,
        smoothing_length: case.smoothing_length,
        smoothing_scheme: case.smoothing_scheme,
        self_induced_correction: case.correction,
        follow_inlet: None,
    };
    CoupledFluid::new(solver, coupling, dt, rho_f).unwrap()
}

/// Settles the case: a transient of five slowest fluid modes L²/(4π²ν) (and 20 τ_p),
/// then the mean velocity over a settling distance `distance` (m) at the expected
/// Stokes rate (particles keep their order: no insertion, and the DEM reorders only the
/// storage, which ids undo).
pub fn settle_filled(case: &Case, fill: f64, distance: f64) -> Settled {
    let (mut sim, stokes) = build(case, fill);
    let l = case.cells as f64 * case.h;
    let nu = sim.water().viscosity / sim.water().density;
    let dt = sim.config().dt;
    let vp = PI / 6.0 * case.d.powi(3);
    let transient = (5.0 * l * l / (4.0 * PI * PI * nu)).max(20.0 * 8.0 * dt);
    sim.run_until(transient).unwrap();
    let by_id = |sim: &Simulation| {
        let p = sim.particles();
        let mut z: Vec<(u64, f64)> = p.id.iter().cloned().zip(p.x.iter().map(|x| x.z)).collect();
        z.sort_by_key(|a| a.0);
        z.into_iter().map(|a| a.1).collect::<Vec<f64>>()
    };
    let sorted_sim_z = |sim: &Simulation, previous: &[f64]| {
        let p = sim.particles();
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.sort_by_key(|&i| p.id[i]);
        let z: Vec<f64> = order.iter().map(|&i| p.x[i].z).collect();
        z.iter()
            .zip(previous)
            .map(|(&z, &prev)| {
                let mut z = z;
                while z - prev > 0.5 * l {
                    z -= l;
                }
                while prev - z > 0.5 * l {
                    z += l;
                }
                z
            })
            .collect::<Vec<f64>>()
    };
    let start = by_id(&sim);
    let t0 = sim.time();
    let chunks = 20;
    let duration = distance / stokes;
    let mut z = start.clone();
    for c in 1..=chunks {
        sim.run_until(t0 + duration * c as f64 / chunks as f64)
            .unwrap();
        z = sorted_sim_z(&sim, &z);
    }
    let n = start.len() as f64;
    let mean_v = -(z.iter().sum::<f64>() - start.iter().sum::<f64>()) / n / (sim.time() - t0);
    let phi = n * vp / (l * l * l);
    // the frame: the mixture's mean volume flux j = φ ⟨v⟩ + ⟨ε u⟩ (downward positive).
    // It is not zero: while the particles accelerate, the fluid, stepping every `every`
    // DEM steps, receives the drag of the exchange instants only, and the periodic box
    // keeps that momentum.
    let fields = sim
        .fluid()
        .and_then(|f| f.fields())
        .expect("a coupled fluid");
    let cells = fields.voidage.len() as f64;
    let superficial: f64 = fields
        .voidage
        .iter()
        .zip(fields.velocity)
        .map(|(e, u)| e * u.z)
        .sum::<f64>()
        / cells;
    let v_now = -sim.particles().v.iter().map(|v| v.z).sum::<f64>() / n;
    let j = phi * v_now - superficial;
    Settled {
        velocity: mean_v - j,
        stokes,
        volume_fraction: phi,
    }
}

/// [`settle_filled`] for placed particles.
pub fn settle(case: &Case, distance: f64) -> Settled {
    settle_filled(case, 0.0, distance)
}

/// `f` run on a pool of `threads` rayon threads.
pub fn on_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}
