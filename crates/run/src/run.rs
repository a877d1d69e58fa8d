//! [`Run`]: a simulation, its coupled fluid and its run file.
//!
//! A frame is the particles with their contact analysis (coordination, clusters, the
//! attached set), the events since the last write and a series row; a fluid frame adds
//! the fluid's fields to the frame of the same step. A checkpoint stores the DEM, fluid
//! and event-detector state with the run's configuration and a caller's session text
//! (what a protocol needs to continue), so that [`Run::from_checkpoint`] continues the
//! trajectory bit for bit.

use std::path::Path;

use colloidem_core::analysis::{self, Clusters, ContactGraph, State};
use colloidem_core::error::{Error, Result};
use colloidem_core::interactions::InteractionSpec;
use colloidem_core::io::run::{RunWriter, SeriesRow, read_checkpoint};
use colloidem_core::simulation::{Simulation, SimulationConfig};
use colloidem_fluid::coupling::{CoupledFluid, check_domain};
use colloidem_fluid::solver::FluidSolver;

use crate::cadence::{Cadence, due};
use crate::config::{FluidSetup, RunConfig};

/// A simulation with its fluid (if coupled) and its open run file (if any).
pub struct Run {
    /// When the frames, fluid frames, checkpoints and the protocol's hook are next due.
    pub cadence: Cadence,
    sim: Simulation,
    config: RunConfig,
    writer: Option<RunWriter>,
    /// Events already in the open file.
    events_written: usize,
}

fn no_output() -> Error {
    Error::Invalid {
        parameter: "output".into(),
        reason: "no output is open".into(),
    }
}

/// Couples the solver of `setup` to `sim`: the grid checked against the domain, the
/// medium against the DEM's.
fn coupled(sim: &Simulation, solver: FluidSolver, setup: &FluidSetup) -> Result<CoupledFluid> {
    setup.check_medium(sim.water())?;
    check_domain(solver.grid(), &sim.config().domain)?;
    CoupledFluid::new(
        solver,
        setup.coupling.clone(),
        sim.config().dt,
        sim.water().density,
    )
}

/// What a run started from a checkpoint changes of the stored configuration (each
/// `None`: kept). The state is the stored one; the masses follow the new inertia scale.
#[derive(Clone, Debug, Default)]
pub struct Changes {
    /// Colloid forces replacing the stored ones (`Some(None)`: contact only).
    pub interactions: Option<Option<InteractionSpec>>,
    /// Time step, s.
    pub dt: Option<f64>,
    /// Inertia scale S ([`SimulationConfig::inertia_scale`]).
    pub inertia_scale: Option<f64>,
}

impl Changes {
    fn apply(&self, config: &mut SimulationConfig) {
        if let Some(spec) = &self.interactions {
            config.interactions.clone_from(spec);
        }
        if let Some(dt) = self.dt {
            config.dt = dt;
        }
        if let Some(s) = self.inertia_scale {
            config.inertia_scale = s;
        }
    }
}

impl Run {
    /// Builds the simulation and, for a coupled configuration, its fluid (at rest).
    pub fn new(config: RunConfig) -> Result<Self> {
        let mut sim = Simulation::new(config.simulation.clone())?;
        if let Some(setup) = &config.fluid {
            let solver = setup.solver()?;
            let fluid = coupled(&sim, solver, setup)?;
            sim.set_fluid(Box::new(fluid));
        }
        Ok(Self::of(sim, config))
    }

    fn of(sim: Simulation, config: RunConfig) -> Self {
        Self {
            cadence: Cadence::default(),
            sim,
            config,
            writer: None,
            events_written: 0,
        }
    }

    /// The run of the `/checkpoint` of the run file `path`: its configuration, DEM state
    /// and, for a coupled run, its fluid rebuilt and continued from the stored state,
    /// with what `changes` replaces (e.g. a clog backwashed with scaled adhesion).
    pub fn from_checkpoint(path: &Path, changes: &Changes) -> Result<Self> {
        let (json, state) = read_checkpoint(path)?;
        let mut config = RunConfig::from_json(&json)?;
        changes.apply(&mut config.simulation);
        let fluid_state = state.fluid.clone();
        let mut sim = Simulation::from_checkpoint(config.simulation.clone(), state)?;
        if let (Some(setup), Some(fluid_state)) = (&config.fluid, fluid_state) {
            let solver = setup.solver()?;
            let fluid = coupled(&sim, solver, setup)?;
            sim.restore_fluid(Box::new(fluid), &fluid_state)?;
        }
        Ok(Self::of(sim, config))
    }

    /// Couples `solver` with `setup` (its configuration, walls and coupling), replacing
    /// any fluid or prescribed flow before; with `keep_state`, the new fluid continues
    /// the coupled one's state ([`Simulation::continue_fluid`]; check
    /// [`FluidSetup::continues`] first).
    pub fn attach_fluid(
        &mut self,
        solver: FluidSolver,
        setup: FluidSetup,
        keep_state: bool,
    ) -> Result<()> {
        let fluid = Box::new(coupled(&self.sim, solver, &setup)?);
        if keep_state {
            self.sim.continue_fluid(fluid)?;
        } else {
            self.sim.set_fluid(fluid);
        }
        self.config.fluid = Some(setup);
        Ok(())
    }

    /// The simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The simulation, to step, insert or delete.
    pub fn simulation_mut(&mut self) -> &mut Simulation {
        &mut self.sim
    }

    /// The configuration (with the fluid coupled now).
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// Creates the run file `path` (refused when it exists: the caller decides to
    /// overwrite); `run_text` (JSON: geometry, protocol, case) goes to `/run`. The file
    /// logs the events from now on (earlier ones are in earlier files).
    pub fn open_output(&mut self, path: &Path, run_text: Option<&str>) -> Result<()> {
        let mut writer = RunWriter::create(path, &self.config.to_json())?;
        if let Some(text) = run_text {
            writer.write_text("run", text)?;
        }
        self.events_written = self.sim.events().map_or(0, |e| e.events().len());
        writer.append_events(&[])?;
        self.writer = Some(writer);
        Ok(())
    }

    /// Re-opens the run file `path` to continue it from its checkpoint (what was written
    /// after the checkpoint is dropped, `RunWriter::reopen`); `run_text` replaces `/run`.
    /// Returns the session text stored with the checkpoint.
    pub fn reopen_output(&mut self, path: &Path, run_text: Option<&str>) -> Result<Option<String>> {
        let (mut writer, session) = RunWriter::reopen(path)?;
        if let Some(text) = run_text {
            writer.write_text("run", text)?;
        }
        // events up to the checkpoint are in the file; the detector continues from there
        self.events_written = self.sim.events().map_or(0, |e| e.events().len());
        self.writer = Some(writer);
        Ok(session)
    }

    /// Whether a run file is open.
    pub fn has_output(&self) -> bool {
        self.writer.is_some()
    }

    /// Writes a frame ([`Run::write_frame`]), records its step and adds the fluid's
    /// fields when a fluid frame is due ([`Run::write_fluid_if_due`]).
    pub fn write_frames(&mut self) -> Result<()> {
        self.write_frame()?;
        self.cadence.last_frame = self.sim.steps() as i64;
        self.write_fluid_if_due()
    }

    /// Adds the fluid's fields to the frame of this step when fluid frames are on, a
    /// fluid is coupled and one is due (a stage that attaches a fluid at its start adds
    /// them to the frame of that time).
    pub fn write_fluid_if_due(&mut self) -> Result<()> {
        let (time, dt) = (self.sim.time(), self.sim.config().dt);
        if self.writer.is_some()
            && self.cadence.fluid_every.is_some()
            && self.config.fluid.is_some()
            && self.cadence.last_frame == self.sim.steps() as i64
            && due(time, self.cadence.next_fluid, dt)
        {
            self.write_fluid_frame()?;
            self.cadence.fluid_written(time, dt);
        }
        Ok(())
    }

    /// The open run file.
    pub fn writer(&mut self) -> Result<&mut RunWriter> {
        self.writer.as_mut().ok_or_else(no_output)
    }

    /// Closes the run file (everything written is already flushed).
    pub fn close_output(&mut self) {
        self.writer = None;
    }

    /// Writes a frame: the particles with their coordination and clusters, the events
    /// since the last write and a series row.
    pub fn write_frame(&mut self) -> Result<()> {
        let (graph, clusters) = live_graph(&self.sim, None, None)?;
        let coordination = analysis::coordination(&graph);
        let sim = &self.sim;
        let w = self.writer.as_mut().ok_or_else(no_output)?;
        let p = sim.particles();
        w.write_frame(sim.time(), sim.steps(), p, &coordination)?;
        w.write_frame_clusters(&clusters)?;
        flush_events(w, sim, &mut self.events_written)?;
        w.append_series(&SeriesRow {
            time: sim.time(),
            step: sim.steps(),
            n_particles: p.len(),
            n_contacts: sim.contact_counts().iter().map(|&c| u64::from(c)).sum(),
            kinetic_energy: p.kinetic_energy(),
            max_speed: p.v.iter().map(|v| v.norm()).fold(0.0, f64::max),
        })
    }

    /// Adds the coupled fluid's fields to the last frame (and the fluid series).
    pub fn write_fluid_frame(&mut self) -> Result<()> {
        let sim = &self.sim;
        let fields = sim
            .fluid()
            .and_then(|f| f.fields())
            .ok_or_else(|| Error::Invalid {
                parameter: "fluid_every".into(),
                reason: "the simulation has no fluid".into(),
            })?;
        let w = self.writer.as_mut().ok_or_else(no_output)?;
        w.write_fluid(sim.time(), sim.steps(), &fields)
    }

    /// Writes the checkpoint with the configuration and `session` (what a resumed run
    /// needs beyond the simulation's state), after the events not yet written.
    pub fn write_checkpoint(&mut self, session: Option<&str>) -> Result<()> {
        let w = self.writer.as_mut().ok_or_else(no_output)?;
        flush_events(w, &self.sim, &mut self.events_written)?;
        w.write_resumable_checkpoint(
            &self.sim.checkpoint(),
            Some(&self.config.to_json()),
            session,
        )
    }
}

/// The contact graph and clusters of a live simulation, with the event detector's bond
/// rules when nothing is overridden, else the profile defaults with the overrides (m).
pub fn live_graph(
    sim: &Simulation,
    bond_gap: Option<f64>,
    wall_gap: Option<f64>,
) -> Result<(ContactGraph, Clusters)> {
    let rules = match (sim.events(), bond_gap, wall_gap) {
        (Some(e), None, None) => e.rules().clone(),
        _ => analysis::thresholds::rules_with(sim, bond_gap, wall_gap)?,
    };
    let state = State::of(&sim.config().domain, sim.particles(), sim.walls());
    let graph = analysis::contact_graph(&state, &rules)?;
    let clusters = analysis::clusters(state.ids, &graph)?;
    Ok((graph, clusters))
}

/// Appends the events emitted since `written` to the file; updates `written`.
fn flush_events(writer: &mut RunWriter, sim: &Simulation, written: &mut usize) -> Result<()> {
    let events = sim.events().map_or(&[][..], |e| e.events());
    let from = (*written).min(events.len());
    writer.append_events(&events[from..])?;
    *written = events.len();
    Ok(())
}
