//! Contact laws (SPEC §1): Hertz normal force with damping, Mindlin-type tangential
//! spring with Coulomb cap, rolling friction, and the multi-Hertz law of soft microgels.

pub mod hertz;
pub mod kernel;
pub mod multi_hertz;
pub mod rolling;
pub mod tangential;
