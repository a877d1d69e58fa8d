//! colloidem core.
pub mod colloid;
pub mod contact;
pub mod error;
pub mod interactions;
pub mod io;
pub mod materials;
pub mod profile;
pub mod properties;
pub mod units;

pub use error::{Error, Result};
