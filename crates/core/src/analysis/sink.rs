//! Brownian trajectories of non-interacting particles to a perfect sink (issue 27 §3–4):
//! the step loop of the collector ([`super::collector`]) and channel-wall
//! ([`super::channel`]) deposition runs.
//!
//! Each step is the engine's: the flow's exact drag ([`FluidCoupling::add_forces`] with
//! `exact_drag`), the buoyant weight, an optional attraction to the sink, the exact
//! Ornstein–Uhlenbeck half kicks of [`brownian::half_kick`] (with the near-wall drift
//! when `wall_mobility` is on) and the drift, with no pair forces (a dilute suspension).
//!
//! **Discrete monitoring.** The sink is checked after every step; a Brownian path can
//! touch it between two checks. Checking the surface gap h against β σ instead of 0,
//! with σ = √(2 λ⊥ D Δt) the normal diffusive step (λ⊥ = 1 without `wall_mobility`) and
//! β = −ζ(½)/√(2π) = 0.5826, corrects the first-passage count to O(σ²) (Siegmund 1979;
//! Broadie, Glasserman & Kou 1997). With `wall_mobility` a gap below the law's floor
//! [`MIN_GAP`]·a_p is contact.
//!
//! Invariants: the trajectories are a function of the inputs and the seed (the noise is
//! the engine's counter-based stream); reached + passed + remaining = released.

use std::f64::consts::PI;

use crate::Vec3;
use crate::brownian::{self, Mobility, Thermostat};
use crate::colloid::{SurfaceForce, VanDerWaals};
use crate::flow::{CouplingView, Flow, FluidCoupling};
use crate::particles::ParticleSet;
use crate::units::thermal_energy;
use crate::walls::mobility::{MIN_GAP, WallDrag, WallMobility};

/// β = −ζ(½)/√(2π) of the discrete-monitoring correction.
pub const MONITORING_SHIFT: f64 = 0.582_597_157_939_010_7;

/// A perfect sink and the region the particles move through.
pub(crate) trait Sink {
    /// The surface gap h (m) of a particle centred at `x` to the sink and the unit
    /// normal from the sink towards the particle.
    fn gap(&self, x: &Vec3) -> (f64, Vec3);
    /// Whether a particle at `x` has left the region downstream.
    fn passed(&self, x: &Vec3) -> bool;
}

/// The conditions every particle of a run shares.
pub(crate) struct Walk {
    /// The prescribed flow (validated).
    pub flow: Flow,
    /// Particle radius a_p, m.
    pub radius: f64,
    /// Buoyant weight (m − ρ_f V) g, N.
    pub weight: Vec3,
    /// Fluid viscosity, Pa s.
    pub viscosity: f64,
    /// Temperature, K.
    pub temperature: f64,
    /// Time step, s.
    pub dt: f64,
    /// Steps at most.
    pub steps: u64,
    /// Seed of the Brownian noise.
    pub seed: u64,
    /// Near-sink correction of the drag and noise.
    pub wall_mobility: WallMobility,
    /// Attraction of a particle to the sink (None: none).
    pub attraction: Option<VanDerWaals>,
}

/// What became of the particles of a [`walk`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Fates {
    pub reached: u64,
    pub passed: u64,
    pub remaining: u64,
    pub steps: u64,
}

impl Walk {
    /// Mass (kg) and buoyant weight along `down` (N) of a sphere of radius `radius`.
    pub(crate) fn body(
        radius: f64,
        density: f64,
        fluid_density: f64,
        g: f64,
        down: Vec3,
    ) -> (f64, Vec3) {
        let volume = 4.0 / 3.0 * PI * radius.powi(3);
        let mass = density * volume;
        (mass, down * ((mass - fluid_density * volume) * g))
    }
}

/// Runs the particles `p` (their ids index the caller's records) until each has reached
/// the sink (`reached(id, x)` is called) or passed, or `walk.steps` are done.
pub(crate) fn walk(
    w: &mut Walk,
    sink: &impl Sink,
    mut p: ParticleSet,
    mut reached: impl FnMut(u64, &Vec3),
) -> Fates {
    let ap = w.radius;
    let kt = thermal_energy(w.temperature);
    let gamma = 6.0 * PI * w.viscosity * ap;
    let shift = MONITORING_SHIFT * (2.0 * kt / gamma * w.dt).sqrt();
    let law = w.wall_mobility;
    let thermostat = Thermostat {
        seed: w.seed,
        kt: vec![kt],
        mobility: Mobility::bulk(w.viscosity),
    };
    let mut fates = Fates::default();
    let mut a_h = vec![ap; p.len()];
    let mut effective = vec![Vec3::zeros(); p.len()];
    let mut memo = brownian::Memo::default();
    let mut drag = Vec::new();
    let (weight, dt, viscosity) = (w.weight, w.dt, w.viscosity);
    let attraction = w.attraction.as_ref();
    let flow = &mut w.flow;
    let mut forces = |p: &mut ParticleSet, a_h: &[f64], drag: &mut Vec<WallDrag>| {
        drag.clear();
        for k in 0..p.len() {
            p.f[k] = weight;
            p.t[k] = Vec3::zeros();
            p.damping[k] = 0.0;
            let (gap, n) = sink.gap(&p.x[k]);
            if let Some(vdw) = attraction
                && gap > 0.0
            {
                p.f[k] += n * vdw.force(gap);
            }
            if law != WallMobility::Off {
                drag.push(WallDrag::new(law, ap, &[(gap, -n)]));
            }
        }
        let view = CouplingView {
            x: &p.x,
            v: &p.v,
            w: &p.w,
            hydrodynamic_radius: a_h,
            mass: &p.mass,
            dt,
            viscosity,
            exact_drag: true,
        };
        flow.add_forces(&view, &mut p.f, &mut p.t, &mut p.damping);
    };
    forces(&mut p, &a_h, &mut drag);
    let floor = if law == WallMobility::Off {
        0.0
    } else {
        MIN_GAP * ap
    };
    while fates.steps < w.steps && !p.is_empty() {
        let step = fates.steps;
        let n = p.len();
        for half in 0..2 {
            if half == 1 {
                forces(&mut p, &a_h, &mut drag);
            }
            brownian::half_kick(
                &mut p,
                &a_h,
                &drag,
                &thermostat,
                (dt, step, half),
                &mut memo,
                &mut effective[..n],
            );
            if half == 0 {
                for k in 0..n {
                    p.x[k] = p.x[k] + p.v[k] * dt;
                }
            }
        }
        fates.steps += 1;
        let mut keep: Option<Vec<bool>> = None;
        for k in 0..n {
            let (gap, _) = sink.gap(&p.x[k]);
            let lambda = law.normal(gap.max(0.0) / ap);
            let gone = if gap <= floor.max(shift * lambda.sqrt()) {
                fates.reached += 1;
                reached(p.id[k], &p.x[k]);
                true
            } else if sink.passed(&p.x[k]) {
                fates.passed += 1;
                true
            } else {
                false
            };
            if gone {
                keep.get_or_insert_with(|| vec![true; n])[k] = false;
            }
        }
        if let Some(keep) = keep {
            p.retain(&keep);
            a_h.truncate(p.len());
            if !drag.is_empty() {
                drag = drag
                    .iter()
                    .zip(&keep)
                    .filter_map(|(d, k)| k.then_some(*d))
                    .collect();
            }
        }
    }
    fates.remaining = p.len() as u64;
    fates
}
