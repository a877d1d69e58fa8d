//! Convective–diffusive deposition onto the walls of a plane channel (issue 27 §4): the
//! deposition flux and local Sherwood number along a perfectly absorbing wall, by
//! Brownian trajectories, and the Lévêque solution they are checked against.
//!
//! Non-interacting particles of radius a_p enter plane Poiseuille flow between plates at
//! z = 0 and z = H, u(z) = 6ū s(1 − s), s = z/H, through the plane x = 0 with their
//! centres distributed as the convective flux, ∝ u(z) on a_p < z < H − a_p: a feed of
//! uniform concentration C₀. They move as in [`super::sink`] (exact drag, exact
//! Ornstein–Uhlenbeck kicks, no pair forces, no gravity) until their surface reaches
//! either plate (perfect sinks, counted at their x) or their centre passes x = L.
//!
//! **Flux.** The centres' convective flux through the inlet per unit span is
//! Q = ∫ u dz over a_p < z < H − a_p, so n released particles stand for C₀ = n/(Q T) over a
//! time T, and the deposits per unit length dN/dx on one plate give the flux
//! j(x)/C₀ = (dN/dx) Q/n and the local Sherwood number Sh(x) = j x/(D C₀).
//!
//! **Lévêque.** Where the concentration boundary layer δ = (9 D x/S)^{1/3} is thin against
//! H (and x ≫ δ, so axial diffusion is negligible), the wall sees the shear flow u = S z,
//! S = 6ū/H, and c(x, 0) = 0 gives (Lévêque 1928; Bird, Stewart & Lightfoot §14.4)
//!
//! ```text
//! j(x) = D C₀ / (Γ(4/3) (9 D x/S)^{1/3}),   Sh(x) = (S x²/(9 D))^{1/3} / Γ(4/3).
//! ```
//!
//! Invariants: reached + passed + remaining = released; the trajectories are a function
//! of the inputs and the seed.

use std::f64::consts::PI;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use super::sink::{Sink, Walk, walk};
use crate::Vec3;
use crate::error::{Check, Error, Result};
use crate::flow::Flow;
use crate::particles::ParticleSet;
use crate::units::thermal_energy;
use crate::walls::mobility::WallMobility;

/// Γ(4/3).
pub const GAMMA_FOUR_THIRDS: f64 = 0.892_979_511_569_249_2;

/// The conditions of one channel deposition run (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelDeposition {
    /// Plate separation H, m.
    pub height: f64,
    /// Channel length L (the plates absorb on 0 ≤ x ≤ L), m.
    pub length: f64,
    /// Mean velocity ū, m/s.
    pub mean_velocity: f64,
    /// Particle radius a_p, m.
    pub particle_radius: f64,
    /// Particle density, kg/m³.
    pub particle_density: f64,
    /// Fluid viscosity, Pa s.
    pub viscosity: f64,
    /// Temperature, K.
    pub temperature: f64,
    /// Particles released.
    pub released: usize,
    /// Time step, s.
    pub dt: f64,
    /// Longest simulated time, s (particles still in the channel then are `remaining`).
    pub max_time: f64,
    /// Seed of the release positions and of the Brownian noise.
    pub seed: u64,
}

/// What became of the released particles.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelCount {
    /// Particles released.
    pub released: u64,
    /// Particles that reached a plate.
    pub reached: u64,
    /// Particles whose centre passed x = L.
    pub passed: u64,
    /// Particles still in the channel at `max_time`.
    pub remaining: u64,
    /// Steps run.
    pub steps: u64,
    /// The centres' convective flux through the inlet per unit span, Q, m²/s.
    pub inlet_flux: f64,
    /// The x (m) at which each deposited particle reached a plate.
    pub deposited_at: Vec<f64>,
}

impl ChannelDeposition {
    /// The particles' Stokes–Einstein diffusivity kT/(6πηa_p), m²/s.
    pub fn diffusivity(&self) -> f64 {
        thermal_energy(self.temperature) / (6.0 * PI * self.viscosity * self.particle_radius)
    }

    /// The wall shear rate S = 6ū/H, 1/s.
    pub fn shear_rate(&self) -> f64 {
        6.0 * self.mean_velocity / self.height
    }

    /// The Lévêque local Sherwood number at `x` (m): (S x²/(9 D))^{1/3}/Γ(4/3).
    pub fn leveque_sherwood(&self, x: f64) -> f64 {
        (self.shear_rate() * x * x / (9.0 * self.diffusivity())).cbrt() / GAMMA_FOUR_THIRDS
    }

    fn validated(&self) -> Result<()> {
        Check::new("height", "m", self.height).positive()?;
        Check::new("length", "m", self.length).positive()?;
        Check::new("mean_velocity", "m/s", self.mean_velocity).positive()?;
        let a = Check::new("particle_radius", "m", self.particle_radius).positive()?;
        if 2.0 * a >= self.height {
            return Err(Error::Invalid {
                parameter: "particle_radius".into(),
                reason: format!(
                    "the particle ({a:e} m) must fit between the plates (H = {:e} m)",
                    self.height
                ),
            });
        }
        Check::new("particle_density", "kg/m^3", self.particle_density).positive()?;
        Check::new("viscosity", "Pa s", self.viscosity).positive()?;
        Check::new("temperature", "K", self.temperature).positive()?;
        Check::new("dt", "s", self.dt).positive()?;
        Check::new("max_time", "s", self.max_time).positive()?;
        if self.released == 0 {
            return Err(Error::Invalid {
                parameter: "released".into(),
                reason: "at least 1 particle must be released".into(),
            });
        }
        Ok(())
    }
}

/// The two plates as one sink: the gap to the nearer one.
struct Plates {
    height: f64,
    length: f64,
    particle: f64,
}

impl Sink for Plates {
    fn gap(&self, x: &Vec3) -> (f64, Vec3) {
        let (low, high) = (x.z - self.particle, self.height - x.z - self.particle);
        if low <= high {
            (low, Vec3::z())
        } else {
            (high, -Vec3::z())
        }
    }

    fn passed(&self, x: &Vec3) -> bool {
        x.x > self.length
    }
}

/// Runs the trajectories of `setup` (module docs).
pub fn deposit_in_channel(setup: &ChannelDeposition) -> Result<ChannelCount> {
    setup.validated()?;
    let (h, ap) = (setup.height, setup.particle_radius);
    let flow = Flow::PlanePoiseuille {
        flow_axis: 0,
        normal_axis: 2,
        lo: 0.0,
        hi: h,
        mean: setup.mean_velocity,
    }
    .validated()?;
    let (mass, weight) = Walk::body(ap, setup.particle_density, 0.0, 0.0, Vec3::zeros());
    // release: z with density ∝ s(1 − s) on [a, H − a], by rejection against its maximum
    let mut rng = Pcg64::seed_from_u64(setup.seed);
    let mut p = ParticleSet::default();
    let (lo, hi) = (ap / h, 1.0 - ap / h);
    while p.len() < setup.released {
        let s = lo + (hi - lo) * rng.random::<f64>();
        if 4.0 * s * (1.0 - s) >= rng.random::<f64>() {
            let x = Vec3::new(0.0, 0.0, s * h);
            let v = flow.velocity(&x);
            p.push(0, x, v, Vec3::zeros(), ap, mass, 0.4 * mass * ap * ap);
        }
    }
    // Q = ∫ 6ū s(1 − s) H ds over [lo, hi] = 6ūH [s²/2 − s³/3]
    let primitive = |s: f64| s * s / 2.0 - s * s * s / 3.0;
    let inlet_flux = 6.0 * setup.mean_velocity * h * (primitive(hi) - primitive(lo));
    let mut w = Walk {
        flow,
        radius: ap,
        viscosity: setup.viscosity,
        temperature: setup.temperature,
        dt: setup.dt,
        steps: (setup.max_time / setup.dt).ceil() as u64,
        seed: setup.seed,
        weight,
        wall_mobility: WallMobility::Off,
        attraction: None,
    };
    let sink = Plates {
        height: h,
        length: setup.length,
        particle: ap,
    };
    let mut deposited_at = Vec::new();
    let fates = walk(&mut w, &sink, p, |_, x| deposited_at.push(x.x));
    Ok(ChannelCount {
        released: setup.released as u64,
        reached: fates.reached,
        passed: fates.passed,
        remaining: fates.remaining,
        steps: fates.steps,
        inlet_flux,
        deposited_at,
    })
}

/// Local Sherwood numbers from the deposits of `count`: per bin of x (edges `edges`, m,
/// ascending) the deposits on both plates, their flux per plate j/C₀ = (ΔN/2Δx) Q/n and
/// Sh = j x_c/(D C₀) at the bin centre x_c. Returns (x_c, Sh, standard error of Sh from
/// the Poisson count) per bin.
pub fn sherwood(
    setup: &ChannelDeposition,
    count: &ChannelCount,
    edges: &[f64],
) -> Vec<(f64, f64, f64)> {
    let d = setup.diffusivity();
    edges
        .windows(2)
        .map(|e| {
            let k = count
                .deposited_at
                .iter()
                .filter(|&&x| x >= e[0] && x < e[1])
                .count() as f64;
            let xc = 0.5 * (e[0] + e[1]);
            let per = count.inlet_flux / count.released as f64 * xc / (2.0 * (e[1] - e[0]) * d);
            (xc, k * per, k.sqrt() * per)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Γ(4/3) = Γ(1/3)/3 with Γ(1/3) = 2.678938534707747 (tables).
    #[test]
    fn gamma_four_thirds() {
        assert!((GAMMA_FOUR_THIRDS - 2.678_938_534_707_747 / 3.0).abs() < 1e-15);
    }

    /// Every particle is accounted for, the same seed repeats, bad inputs name the
    /// parameter.
    #[test]
    fn counts_are_complete_and_repeatable() {
        let s = ChannelDeposition {
            height: 20e-6,
            length: 50e-6,
            mean_velocity: 1e-3,
            particle_radius: 50e-9,
            particle_density: 1050.0,
            viscosity: 1e-3,
            temperature: 298.15,
            released: 500,
            dt: 1e-3,
            max_time: 1.0,
            seed: 1,
        };
        let a = deposit_in_channel(&s).unwrap();
        assert_eq!(a.reached + a.passed + a.remaining, 500);
        assert_eq!(a.reached as usize, a.deposited_at.len());
        assert_eq!(deposit_in_channel(&s).unwrap(), a);
        let mut bad = s.clone();
        bad.particle_radius = 10e-6;
        let e = deposit_in_channel(&bad).unwrap_err().to_string();
        assert!(e.contains("particle_radius"), "{e}");
    }
}
