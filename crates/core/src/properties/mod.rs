//! Temperature-dependent properties of the medium and of surfaces (SPEC §2.2, §2.3, §3).
//!
//! Every correlation takes SI inputs (temperature in K, concentration in mol/m³) and
//! refuses values outside the range it was fitted on.

pub mod electrolyte;
pub mod hamaker;
pub mod water;
pub mod zeta;

pub use electrolyte::{debye_length, grahame_potential, titration_charge_density};
pub use hamaker::{Optical, lifshitz_hamaker};
pub use water::{Water, WaterConfig};
pub use zeta::ZetaModel;
