//! Analysis of a particle state (SPEC §8): the contact graph, clusters and the attached
//! set, coordination numbers, slab profiles along the flow, solid fractions of regions,
//! backwash efficiency, the microscopic event log, and the diffusion and deposition
//! statistics of Brownian particles (mean-squared displacement, D, collector efficiency)
//! and the single-collector deposition run that measures η₀ by trajectories.
//!
//! Everything works on plain arrays ([`contacts::State`]), so the same code serves a live
//! [`crate::simulation::Simulation`], a frame read back from a file and a state built by
//! hand; [`thresholds`] derives each pair kind's contact threshold from its potential
//! profile.

pub mod backwash;
pub mod channel;
pub mod clusters;
pub mod collector;
pub mod contacts;
pub mod coordination;
pub mod diffusion;
pub mod events;
pub mod sink;
pub mod slabs;
pub mod thresholds;
pub mod volumes;

pub use backwash::backwash_efficiency;
pub use channel::{ChannelCount, ChannelDeposition, deposit_in_channel};
pub use clusters::{Clusters, clusters};
pub use collector::{Deposition, DepositionCount, deposit};
pub use contacts::{BondRules, ContactGraph, KindRule, State, WallBond, contact_graph};
pub use coordination::{coordination, histogram};
pub use diffusion::{
    CollectorEfficiency, DiffusionFit, collector_efficiency, diffusion_coefficient, msd,
    wilson_interval,
};
pub use events::{Event, EventDetector, EventKind, EventSpec, EventState};
pub use slabs::{SlabProfiles, SlabSpec, slab_profiles};
pub use volumes::{VolumeMethod, solid_fraction, sphere_box_volume, sphere_slab_volume};

#[cfg(test)]
mod tests;
