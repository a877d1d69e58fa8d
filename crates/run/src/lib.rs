//! A coupled colloidem run as one typed object, above `colloidem-core` (particles,
//! forces, integrator, HDF5) and `colloidem-fluid` (finite volumes, coupling): core stays
//! free of finite volumes, and neither knows the Python binding.
//!
//! - [`RunConfig`]: the DEM configuration and, for a coupled run, its [`FluidSetup`]
//!   (solver, walls, coupling) — serialised as the run file's `/config`: the DEM keys
//!   with the fluid under `"fluid"`. The fluid's viscosity and density are the DEM
//!   medium's: a fluid of another medium is refused ([`FluidSetup::check_medium`]).
//! - [`Run`]: the simulation with its fluid and its run file: frames (particles, contact
//!   analysis, events, series), fluid frames, resumable checkpoints, tables; built from a
//!   configuration or restored from a run file's checkpoint, coupled runs included.
//! - [`Cadence`] and [`Advance`]: when frames, fluid frames, checkpoints and a protocol's
//!   hook are due, and a run advanced to a time as the actions its caller carries out.
//! - [`Stage`] (filtration at a velocity or a pressure, fed as a flux; backwash) and
//!   [`Plan`]: a whole run in one TOML or JSON file, run or continued by [`execute`]
//!   (`colloidem-run PLAN.toml`).
//!
//! Invariant: a run restored from its checkpoint continues the trajectory of the
//! uninterrupted run bit for bit (the DEM state, the fluid state and the event detector
//! are all in the checkpoint; `tests/restore.rs`).

pub mod advance;
pub mod cadence;
pub mod config;
pub mod plan;
pub mod run;
pub mod stage;

pub use advance::{Action, Advance, Driver, advance};
pub use cadence::Cadence;
pub use config::{FluidSetup, RunConfig};
pub use plan::{Existing, Observer, Outcome, Plan, Silent, Start, execute, execute_observed};
pub use run::{Changes, Run};
pub use stage::{Backwash, Drive, Filtration, FlowPath, Stage, StageState};
