//! colloidem-fluid: the unresolved fluid of SPEC §5 — a finite-volume, volume-averaged
//! incompressible Navier–Stokes solver on a structured Cartesian grid, with void
//! fraction, drag laws, porous membrane zones and two-way coupling to the DEM through
//! `colloidem_core::flow::FluidCoupling`.

pub mod coupling;
pub mod drag;
pub mod grid;
pub mod interpolate;
pub mod self_induced;
pub mod smoothing;
pub mod solver;
pub mod voidage;

pub use grid::Grid;
