//! Output files. HDF5 (feature `hdf5`) follows the layout of DESIGN.md: root attributes
//! (format version, colloidem version, creation time, units = "SI"), `/config` holding
//! the full resolved configuration as a JSON string, then the data groups.

mod checkpoint;
pub use checkpoint::Checkpoint;
#[cfg(feature = "hdf5")]
pub mod events;
#[cfg(feature = "hdf5")]
pub mod hdf5;
pub mod heap_check;
#[cfg(feature = "hdf5")]
pub mod run;

/// Version of the HDF5 layout written by this crate.
pub const FORMAT_VERSION: u32 = 1;
