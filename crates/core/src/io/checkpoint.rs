//! The restartable state of a simulation.

use crate::error::{Error, Result};
use crate::flow::FluidState;
use crate::forces::History;
use crate::particles::ParticleSet;

/// The complete restartable state (tangential histories included).
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// Time, s.
    pub time: f64,
    /// Steps done.
    pub steps: u64,
    /// Particles (forces and torques of the last step included: velocity Verlet needs them).
    pub particles: ParticleSet,
    /// Per-particle contact histories.
    pub histories: Vec<Vec<History>>,
    /// Random generator state (JSON of its serde form).
    pub rng: String,
    /// The coupled fluid's state, if any (restore it with `Simulation::restore_fluid`).
    pub fluid: Option<FluidState>,
    /// State of the event detector, when events are on.
    pub events: Option<crate::analysis::events::EventState>,
    /// The stored forces are stale: particles were inserted or deleted (or velocities,
    /// the fluid or the state were set) after the last step, so the next step recomputes
    /// them first, as the uninterrupted run does.
    pub forces_pending: bool,
    /// Particles deleted on leaving the domain, per face (`Simulation::escaped`).
    pub escaped: [u64; 6],
}

fn invalid(dataset: &str, reason: String) -> Error {
    Error::Invalid {
        parameter: format!("checkpoint/{dataset}"),
        reason,
    }
}

impl Checkpoint {
    /// The checkpoint when it is consistent: every per-particle dataset as long as `id`,
    /// ids unique and below `next_id`, positions, velocities and angular velocities
    /// finite, radii, masses and inertias positive, time finite and ≥ 0, one history list
    /// per particle. Each refusal names the dataset. (What depends on the configuration,
    /// species indices and the domain, is checked by `Simulation::from_checkpoint`.)
    pub fn validated(self) -> Result<Self> {
        let p = &self.particles;
        let n = p.id.len();
        let lengths = [
            ("species", p.species.len()),
            ("x", p.x.len()),
            ("v", p.v.len()),
            ("w", p.w.len()),
            ("f", p.f.len()),
            ("t", p.t.len()),
            ("damping", p.damping.len()),
            ("radius", p.radius.len()),
            ("mass", p.mass.len()),
            ("inertia", p.inertia.len()),
        ];
        for (name, len) in lengths {
            if len != n {
                return Err(invalid(name, format!("{len} rows for {n} particle ids")));
            }
        }
        if self.histories.len() != n {
            return Err(invalid(
                "history_offsets",
                format!("{} history lists for {n} particles", self.histories.len()),
            ));
        }
        let mut ids = p.id.clone();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(invalid("id", format!("particle id {} appears twice", w[0])));
        }
        if let Some(&top) = ids.last()
            && top >= p.next_id
        {
            return Err(invalid(
                "next_id",
                format!("{} is not above the largest id {top}", p.next_id),
            ));
        }
        for (name, values) in [("x", &p.x), ("v", &p.v), ("w", &p.w)] {
            if let Some(k) = values.iter().position(|a| !a.iter().all(|c| c.is_finite())) {
                return Err(invalid(
                    name,
                    format!("particle id {}: not finite", p.id[k]),
                ));
            }
        }
        for (name, values) in [
            ("radius", &p.radius),
            ("mass", &p.mass),
            ("inertia", &p.inertia),
        ] {
            if let Some(k) = values.iter().position(|&a| !(a > 0.0 && a.is_finite())) {
                return Err(invalid(
                    name,
                    format!("particle id {}: {} is not > 0", p.id[k], values[k]),
                ));
            }
        }
        if !(self.time.is_finite() && self.time >= 0.0) {
            return Err(invalid(
                "time",
                format!("{} s is not a finite time >= 0 s", self.time),
            ));
        }
        Ok(self)
    }
}
