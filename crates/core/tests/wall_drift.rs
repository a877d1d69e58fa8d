//! The near-wall drift of Brownian motion (issue 27 §2, `walls::mobility` **Drift**): free
//! spheres in a slit between two parallel plane walls, no colloid forces, no gravity,
//! `wall_mobility = "bevan_prieve"`. Without a potential the equilibrium density of the
//! centres over the accessible gap is uniform, at any step.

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
use colloidem_core::walls::mobility::WallMobility;

/// Radius of the spheres, m.
const A: f64 = 500e-9;

/// Distance between the walls, m: the centres range over [A, GAP − A], one radius.
const GAP: f64 = 3.0 * A;

/// Lateral spacing of the starting lattice, m (periodic in x and y).
const SPACING: f64 = 8.0 * A;

/// Bins of the centre height over the accessible range.
const BINS: usize = 10;

/// The slit: a floor at z = 0 and a ceiling at z = GAP, a periodic box of `per_side` ×
/// SPACING in x and y, water at 20 °C at rest, spheres of density `density` (kg/m³),
/// steps of `dt`.
fn config(per_side: usize, density: f64, dt: f64, seed: u64) -> SimulationConfig {
    let mut material = materials::get("aps").unwrap();
    material.mechanical.density = density;
    let species = Species::hard("p", 2.0 * A, smooth(material)).unwrap();
    let side = per_side as f64 * SPACING;
    let plane = |name: &str, z: f64, nz: f64| WallSpec {
        name: name.into(),
        shape: WallShape::Plane {
            point: Vec3::new(0.0, 0.0, z),
            normal: Vec3::new(0.0, 0.0, nz),
        },
        material: smooth(materials::get("pdms").unwrap()),
        contact_only: false,
    };
    SimulationConfig {
        medium: WaterConfig::new(kelvin(20.0), 100.0),
        species: vec![species],
        walls: vec![plane("floor", 0.0, 1.0), plane("ceiling", GAP, -1.0)],
        domain: Domain::new(
            Vec3::zeros(),
            Vec3::new(side, side, GAP),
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
        allow_unstable_dt: true,
        inertia_scale: 1.0,
        events: None,
        brownian: Brownian::On,
        wall_mobility: WallMobility::BevanPrieve,
    }
}

/// `material` made frictionless and elastic: a sphere reaching a wall (the uniform
/// density reaches contact) meets only the Hertz normal force, stable at these steps under
/// the drag γ/λ⊥ ≈ 1000γ there (the contact's damping and tangential spring are not).
fn smooth(mut material: materials::Material) -> materials::Material {
    let m = &mut material.mechanical;
    (m.restitution, m.friction, m.rolling_friction) = (1.0, 0.0, 0.0);
    material
}

/// Lattice sites (i, j) at SPACING, the heights a uniform low-discrepancy sequence over
/// the accessible range (the equilibrium density, stratified).
fn start(per_side: usize) -> Vec<Vec3> {
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    (0..per_side * per_side)
        .map(|k| {
            let (i, j) = (k / per_side, k % per_side);
            let u = (0.5 + k as f64 * golden).fract();
            Vec3::new(
                (i as f64 + 0.5) * SPACING,
                (j as f64 + 0.5) * SPACING,
                A + u * (GAP - 2.0 * A),
            )
        })
        .collect()
}

/// Per-bin result of a run: the fraction of the samples in each bin (averaged over the
/// particles) and its standard error.
struct Profile {
    mean: [f64; BINS],
    error: [f64; BINS],
}

impl Profile {
    /// The largest |mean − 1/BINS| / error over the bins.
    fn worst(&self) -> f64 {
        (0..BINS)
            .map(|b| (self.mean[b] - 1.0 / BINS as f64).abs() / self.error[b])
            .fold(0.0, f64::max)
    }

    fn print(&self, label: &str) {
        let rel: Vec<String> = (0..BINS)
            .map(|b| format!("{:.3}", self.mean[b] * BINS as f64))
            .collect();
        let err: Vec<String> = (0..BINS)
            .map(|b| format!("{:.3}", self.error[b] * BINS as f64))
            .collect();
        println!(
            "{label}: density/uniform per bin [{}], ± [{}], worst |z| {:.2}",
            rel.join(", "),
            err.join(", "),
            self.worst()
        );
    }
}

/// Runs `samples` × `every` steps of dt = `steps_per_tau` · m/γ with spheres of density
/// `density`, histogramming every particle's centre height every `every` steps. Each
/// particle's own fractions are its time average; the particles are independent, so the
/// spread of those averages over the particles gives the standard error of their mean
/// whatever the time correlation of a trajectory (a stratified start only makes it
/// conservative).
fn run(per_side: usize, density: f64, steps_per_tau: f64, every: u64, samples: usize) -> Profile {
    let probe = Simulation::new(config(1, density, 1.0, 1)).unwrap();
    let water = probe.water().clone();
    let gamma = 6.0 * PI * water.viscosity * A;
    let tau = probe.species(0).unwrap().mass() / gamma;
    let mut sim = Simulation::new(config(per_side, density, steps_per_tau * tau, 11)).unwrap();
    sim.add_particles(0, &start(per_side), None).unwrap();
    let n = per_side * per_side;
    let mut counts = vec![[0u32; BINS]; n];
    for _ in 0..samples {
        sim.step(every).unwrap();
        let p = sim.particles();
        for k in 0..p.len() {
            let u = (p.x[k].z - A) / (GAP - 2.0 * A);
            let b = ((u * BINS as f64).floor().max(0.0) as usize).min(BINS - 1);
            counts[p.id[k] as usize][b] += 1;
        }
    }
    assert_eq!(sim.particles().len(), n, "a particle left the slit");
    let mut out = Profile {
        mean: [0.0; BINS],
        error: [0.0; BINS],
    };
    for b in 0..BINS {
        let f: Vec<f64> = counts
            .iter()
            .map(|c| c[b] as f64 / samples as f64)
            .collect();
        let mean = f.iter().sum::<f64>() / n as f64;
        let var = f.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0);
        out.mean[b] = mean;
        out.error[b] = (var / n as f64).sqrt();
    }
    out
}

/// Steps of 100 m/γ (Brownian-dynamics steps: each step's velocity is uncorrelated with
/// the last). 1600 gold-dense spheres (19 300 kg/m³, m/γ = 1.1 µs, rms step 0.019a in the
/// bulk, less near the walls); 4000 steps (0.43 s, ~0.9 a²/D₀, about one relaxation time
/// of the slit's profile, several for the bins next to the walls), sampled every 10.
///
/// Tolerance: every bin within 4.5 standard errors of uniform. The error is the spread
/// of the particles' own time averages over √N (independent particles), so it includes
/// the correlation time of a trajectory (2.2–4.6 % of a bin's density here); 20 bins over
/// the two tests give P(any beyond 4.5σ) ≈ 1e-4 for a correct scheme.
///
/// Measured: density/uniform from wall to wall 1.019, 0.954, 0.991, 0.991, 1.019, 1.026,
/// 0.992, 0.984, 1.001, 1.024 (worst 1.5σ). Checked to fail with the drift disabled (the
/// `half == 0` test of `brownian::half_kick` made false): 2.279, 0.685, 0.673, 0.667,
/// 0.650, 0.650, 0.657, 0.689, 0.722, 2.329 (the near-wall excess, 16σ; towards
/// p ∝ 1/D⊥). About 6 s in release.
#[test]
fn slit_density_is_uniform_at_long_steps() {
    let p = run(40, 19_300.0, 100.0, 10, 400);
    p.print("dt = 100 m/γ");
    assert!(
        p.worst() < 4.5,
        "worst bin {:.2} standard errors",
        p.worst()
    );
}

/// Steps of 0.1 m/γ (inertial: the friction's own dynamics makes the drift; the added
/// drift's weight w(y) is small except next to the walls, where y⊥ = γ⊥Δt/m = 0.1/λ⊥ is
/// large). The density is raised to 9.4e6 kg/m³ so that the run covers the slit's
/// relaxation: m/γ = 0.52 ms, ballistic length √(kT m)/γ = 0.03a (the equilibrium does
/// not depend on the mass; at 19 300 kg/m³ this would take 500 times more steps).
/// 1600 spheres, 10 000 steps (0.52 s, ~1.1 a²/D₀), sampled every 25; the same
/// tolerance as above.
///
/// Measured: 1.016, 0.974, 0.976, 0.959, 1.012, 1.028, 0.996, 1.004, 1.005, 1.031 (worst
/// 1.8σ). Checked to fail with the drift disabled: 1.735, 0.735, 0.791, 0.800, 0.866,
/// 0.882, 0.839, 0.806, 0.769, 1.777 (11σ; the near-wall bins are at y⊥ ≫ 1), and with
/// the full drift ∇·D Δt (w = 1) at every y: 0.577, 0.851, 1.075, 1.189, 1.275, 1.276,
/// 1.211, 1.078, 0.892, 0.576 (15σ, a near-wall depletion: the drift counted twice where
/// the inertia already makes it). About 14 s in release.
#[test]
fn slit_density_is_uniform_at_short_steps() {
    let p = run(40, 9.4e6, 0.1, 25, 400);
    p.print("dt = 0.1 m/γ");
    assert!(
        p.worst() < 4.5,
        "worst bin {:.2} standard errors",
        p.worst()
    );
}
