//! The restartable state of a simulation.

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
}
