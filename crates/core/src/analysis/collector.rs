//! Single-collector deposition by Brownian trajectories (issue 27 §3): the classic
//! filtration benchmark of the clean-bed collector efficiency η₀ = I/(π a_c² U C₀).
//!
//! Non-interacting particles of radius a_p enter Happel's cell ([`crate::flow::happel`])
//! through its upstream surface r = b, uniformly over the projected disc of radius R ≤ b:
//! there u_r = U cos θ, so a uniform density per projected area is the convective flux
//! U C₀ of the approach flow and the R² part of it is released.
//! They move as in [`super::sink`] (exact drag, buoyant weight along the flow, exact
//! Ornstein–Uhlenbeck kicks and drift, no pair forces). The collector is a perfect sink:
//! a particle whose surface reaches it, |x − c| ≤ a_c + a_p (with the discrete-monitoring
//! shift of [`super::sink`]), is counted and removed; one that leaves the cell downstream,
//! r > b with (x − c)·ê > 0, has passed. Then
//!
//! ```text
//! η₀ = (reached/released) · R²/a_c².
//! ```
//!
//! **Near-collector physics, optional.** By default neither the hydrodynamic retardation
//! near the collector nor van der Waals attraction act (the Smoluchowski–Levich and Yao
//! limits); both are in the correlations of Rajagopalan & Tien (1976) and Tufenkji &
//! Elimelech (2004). `wall_mobility` corrects the drag and the noise near the collector
//! as near a wall ([`crate::walls::mobility`], the collector taken as its tangent plane:
//! a_p/a_c ≤ 0.02 here), so that a particle carried by the flow moves at λ·u; `hamaker`
//! adds the non-retarded sphere–sphere attraction of Hamaker's full form
//! ([`crate::colloid::vdw`]) between particle and collector.
//!
//! Invariants: the trajectories are a function of the inputs and the seed (the noise is
//! the engine's counter-based stream); reached + passed + remaining = released.

use std::f64::consts::PI;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use super::sink::{Sink, Walk, walk};
use crate::Vec3;
use crate::colloid::{HamakerForm, PairGeometry, VanDerWaals};
use crate::error::{Check, Error, Result};
use crate::flow::Flow;
use crate::particles::ParticleSet;
use crate::walls::mobility::WallMobility;

pub use super::sink::MONITORING_SHIFT;

/// The collector (centred at the origin) as a sink, in its cell of radius b with the
/// approach flow along ê.
struct Collector {
    collector: f64,
    particle: f64,
    cell: f64,
    e: Vec3,
}

impl Sink for Collector {
    fn gap(&self, x: &Vec3) -> (f64, Vec3) {
        let r = x.norm();
        (r - self.collector - self.particle, x / r)
    }

    fn passed(&self, x: &Vec3) -> bool {
        x.norm() > self.cell && x.dot(&self.e) > 0.0
    }
}

/// The conditions of one deposition run (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct Deposition {
    /// Collector radius a_c, m.
    pub collector_radius: f64,
    /// Bed porosity ε (0 < ε < 1).
    pub porosity: f64,
    /// Approach (superficial) velocity U, m/s.
    pub approach_velocity: f64,
    /// Particle radius a_p, m.
    pub particle_radius: f64,
    /// Particle density, kg/m³.
    pub particle_density: f64,
    /// Fluid density, kg/m³.
    pub fluid_density: f64,
    /// Fluid viscosity, Pa s.
    pub viscosity: f64,
    /// Temperature, K.
    pub temperature: f64,
    /// Gravitational acceleration along the flow, m/s² (0: no settling).
    pub gravity: f64,
    /// Particles released.
    pub released: usize,
    /// Radius R of the release disc (projected), m, 0 < R ≤ b.
    pub release_radius: f64,
    /// Time step, s.
    pub dt: f64,
    /// Longest simulated time, s (particles still in the cell then are `remaining`).
    pub max_time: f64,
    /// Seed of the release positions and of the Brownian noise.
    pub seed: u64,
    /// Near-collector correction of the drag and noise (`Off`: the bulk drag).
    pub wall_mobility: WallMobility,
    /// Hamaker constant of the particle–collector attraction, J (0: none).
    pub hamaker: f64,
}

/// What became of the released particles.
#[derive(Clone, Debug, PartialEq)]
pub struct DepositionCount {
    /// Particles released.
    pub released: u64,
    /// Particles that reached the collector.
    pub reached: u64,
    /// Particles that left the cell downstream.
    pub passed: u64,
    /// Particles still in the cell at `max_time`.
    pub remaining: u64,
    /// Steps run.
    pub steps: u64,
    /// R²/a_c², the release area over the collector's projected area.
    pub area_ratio: f64,
    /// The release radius (projected, m) of each particle that reached the collector.
    pub reached_from: Vec<f64>,
}

impl Deposition {
    /// The cell radius b = a_c/(1 − ε)^{1/3}, m.
    pub fn cell_radius(&self) -> f64 {
        self.collector_radius / (1.0 - self.porosity).cbrt()
    }

    fn validated(&self) -> Result<()> {
        Check::new("collector_radius", "m", self.collector_radius).positive()?;
        if !(self.porosity > 0.0 && self.porosity < 1.0) {
            return Err(Error::Invalid {
                parameter: "porosity".into(),
                reason: format!("must be in (0, 1) (dimensionless), got {}", self.porosity),
            });
        }
        Check::new("approach_velocity", "m/s", self.approach_velocity).positive()?;
        Check::new("particle_radius", "m", self.particle_radius).positive()?;
        Check::new("particle_density", "kg/m^3", self.particle_density).positive()?;
        Check::new("fluid_density", "kg/m^3", self.fluid_density).positive()?;
        Check::new("viscosity", "Pa s", self.viscosity).positive()?;
        Check::new("temperature", "K", self.temperature).positive()?;
        Check::new("gravity", "m/s^2", self.gravity).finite()?;
        Check::new("dt", "s", self.dt).positive()?;
        Check::new("max_time", "s", self.max_time).positive()?;
        if !(self.hamaker >= 0.0 && self.hamaker.is_finite()) {
            return Err(Error::Invalid {
                parameter: "hamaker".into(),
                reason: format!("must be ≥ 0 J and finite, got {:e}", self.hamaker),
            });
        }
        let b = self.cell_radius();
        let r = Check::new("release_radius", "m", self.release_radius).positive()?;
        if r > b {
            return Err(Error::Invalid {
                parameter: "release_radius".into(),
                reason: format!("must be ≤ the cell radius b = {b:e} m, got {r:e} m"),
            });
        }
        if self.released == 0 {
            return Err(Error::Invalid {
                parameter: "released".into(),
                reason: "at least 1 particle must be released".into(),
            });
        }
        Ok(())
    }
}

/// Runs the trajectories of `setup` (module docs).
pub fn deposit(setup: &Deposition) -> Result<DepositionCount> {
    setup.validated()?;
    let (ac, ap) = (setup.collector_radius, setup.particle_radius);
    let b = setup.cell_radius();
    let e = Vec3::new(0.0, 0.0, -1.0);
    let flow = Flow::Happel {
        centre: Vec3::zeros(),
        radius: ac,
        porosity: setup.porosity,
        velocity: e * setup.approach_velocity,
    }
    .validated()?;
    let (mass, weight) = Walk::body(
        ap,
        setup.particle_density,
        setup.fluid_density,
        setup.gravity,
        e,
    );
    let attraction = (setup.hamaker > 0.0)
        .then(|| {
            VanDerWaals::new(
                setup.hamaker,
                PairGeometry::sphere_sphere(ap, ac)?,
                HamakerForm::Full,
            )
        })
        .transpose()?;

    // release: ρ uniform over the disc's area, on the upstream cell surface
    let mut rng = Pcg64::seed_from_u64(setup.seed);
    let mut p = ParticleSet::default();
    let mut from = Vec::with_capacity(setup.released);
    for _ in 0..setup.released {
        let rho = setup.release_radius * rng.random::<f64>().sqrt();
        let phi = 2.0 * PI * rng.random::<f64>();
        let up = (b * b - rho * rho).max(0.0).sqrt();
        let x = Vec3::new(rho * phi.cos(), rho * phi.sin(), 0.0) - e * up;
        let x = x * (1.0 - 1e-12);
        let v = flow.velocity(&x);
        p.push(0, x, v, Vec3::zeros(), ap, mass, 0.4 * mass * ap * ap);
        from.push(rho);
    }
    let mut w = Walk {
        flow,
        radius: ap,
        viscosity: setup.viscosity,
        temperature: setup.temperature,
        dt: setup.dt,
        steps: (setup.max_time / setup.dt).ceil() as u64,
        seed: setup.seed,
        weight,
        wall_mobility: setup.wall_mobility,
        attraction,
    };
    let sink = Collector {
        collector: ac,
        particle: ap,
        cell: b,
        e,
    };
    let mut reached_from = Vec::new();
    let fates = walk(&mut w, &sink, p, |id, _| {
        reached_from.push(from[id as usize])
    });
    Ok(DepositionCount {
        released: setup.released as u64,
        reached: fates.reached,
        passed: fates.passed,
        remaining: fates.remaining,
        steps: fates.steps,
        area_ratio: (setup.release_radius / ac).powi(2),
        reached_from,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(particle_radius: f64, released: usize) -> Deposition {
        Deposition {
            collector_radius: 150e-6,
            porosity: 0.4,
            approach_velocity: 4.0 / 86400.0,
            particle_radius,
            particle_density: 1050.0,
            fluid_density: 997.0,
            viscosity: 8.9e-4,
            temperature: 298.15,
            gravity: 9.81,
            released,
            release_radius: 60e-6,
            dt: 5e-3,
            max_time: 60.0,
            seed: 3,
            wall_mobility: WallMobility::Off,
            hamaker: 0.0,
        }
    }

    /// Every particle is accounted for, the same seed gives the same count, and a
    /// particle whose streamline starts on the axis reaches the collector (the front
    /// stagnation point) while one released far off it passes.
    #[test]
    fn counts_are_complete_and_repeatable() {
        let mut s = setup(2.5e-6, 200);
        let a = deposit(&s).unwrap();
        assert_eq!(a.reached + a.passed + a.remaining, 200);
        assert_eq!(a.reached as usize, a.reached_from.len());
        assert!(a.reached > 0 && a.passed > 0, "{a:?}");
        assert_eq!(deposit(&s).unwrap(), a);
        s.release_radius = 1e-9;
        s.released = 5;
        assert_eq!(deposit(&s).unwrap().reached, 5);
        s.release_radius = s.cell_radius();
        s.gravity = 0.0;
        s.temperature = 1e-9;
        let far = deposit(&s).unwrap();
        assert!(far.passed >= 3, "{far:?}");
    }

    /// Bad inputs name the parameter.
    #[test]
    fn bad_inputs_are_refused() {
        let name = |s: Deposition| deposit(&s).unwrap_err().to_string();
        let mut s = setup(5e-7, 1);
        s.release_radius = 1.0;
        assert!(name(s.clone()).contains("release_radius"));
        s.release_radius = 1e-5;
        s.porosity = 1.0;
        assert!(name(s.clone()).contains("porosity"));
        s.porosity = 0.4;
        s.released = 0;
        assert!(name(s.clone()).contains("released"));
        s.released = 1;
        s.hamaker = -1e-20;
        assert!(name(s.clone()).contains("hamaker"));
        s.hamaker = 0.0;
        s.dt = 0.0;
        assert!(name(s).contains("dt"));
    }
}
