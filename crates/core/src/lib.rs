//! colloidem core: the physics of colloids at membranes (SPEC.md of the design
//! repository) — water properties against temperature, materials, colloid surface forces
//! (van der Waals, double layer, acid–base, steric, lubrication), contact laws (Hertz,
//! Mindlin, rolling friction, multi-Hertz microgels), potential profiles and HDF5 output.
//! SI units throughout; a separation `D` is surface to surface; forces are positive when
//! repulsive.
//!
//! Embedding example — the xDLVO profile of anionic polystyrene against PDMS:
//!
//! ```
//! use colloidem_core::{interactions::InteractionSpec, materials, units::kelvin};
//! use colloidem_core::profile::{profile, ProfileRequest};
//! use colloidem_core::properties::WaterConfig;
//!
//! let request = ProfileRequest {
//!     particle: materials::get("aps")?,
//!     radius: 2.1e-6,                               // m
//!     other: materials::get("pdms")?,
//!     other_radius: None,                           // None: a flat wall
//!     medium: WaterConfig::new(kelvin(20.0), 50.0), // K, mol/m³ (= 50 mM)
//!     interactions: InteractionSpec::default(),     // vdW + EDL + acid–base
//!     d_max: 100e-9,
//!     points: 2000,
//! };
//! let p = profile(&request)?;
//! let barrier = p.barrier.expect("APS on PDMS at 50 mM has a barrier");
//! assert!(barrier.energy_kt > 10.0 && barrier.distance < 10e-9);
//! # Ok::<(), colloidem_core::Error>(())
//! ```
pub mod analysis;
pub mod brownian;
pub mod colloid;
pub mod contact;
pub mod domain;
pub mod error;
pub mod flow;
pub mod forces;
pub mod integrate;
pub mod interactions;
pub mod io;
pub mod lubricated_pairs;
pub mod materials;
pub mod memory;
pub mod neighbor;
pub mod overlap;
pub mod pair_noise;
pub mod particles;
pub mod profile;
pub mod properties;
pub mod relax;
pub mod simulation;
pub mod species;
pub mod timestep;
pub mod timing;
pub mod units;
pub mod walls;

pub use error::{Error, Result};

/// Vectors of the engine: nalgebra, f64, SI.
pub type Vec3 = nalgebra::Vector3<f64>;
