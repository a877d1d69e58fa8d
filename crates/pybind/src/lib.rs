//! `colloidem._core`: the thin Python binding of colloidem-core. Configuration crosses
//! the boundary as JSON (the same text that is stored in every output file's `/config`),
//! results come back as numpy arrays; no physics lives here.

mod analysis;
mod fluid;
mod interrupt;

use std::path::PathBuf;

use colloidem_core::interactions::InteractionSpec;
use colloidem_core::materials::{self, Material};
use colloidem_core::profile::{Extremum, Profile, ProfileRequest, profile as compute_profile};
use colloidem_core::properties::{WaterConfig, lifshitz_hamaker};
use colloidem_core::simulation::{InsertionTarget, Simulation, SimulationConfig, WallSpec};
use colloidem_core::{Error, Vec3};
use colloidem_fluid::coupling::CouplingConfig;
use colloidem_fluid::solver::FluidConfig;
use colloidem_run::stage::Filtration;
use colloidem_run::{
    Action, Advance, Changes, Existing, FlowPath, FluidSetup, Outcome, Plan, Run, RunConfig, Stage,
    StageState,
};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use numpy::{PyArrayMethods, ndarray::Array2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Maps a core error to the Python exception a user expects.
fn py_err(e: Error) -> PyErr {
    match e {
        Error::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Deserializes a configuration; an error names the field it is about (its path in the
/// configuration) and what it expected, without serde's position in the JSON text.
fn parse<T: DeserializeOwned>(what: &str, json: &str) -> PyResult<T> {
    let mut de = serde_json::Deserializer::from_str(json);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let text = inner.to_string();
        let reason = match text.rfind(" at line ") {
            Some(k) => &text[..k],
            None => &text,
        };
        PyValueError::new_err(if path == "." || path.is_empty() {
            format!("invalid {what}: {reason}")
        } else {
            format!("invalid {what}: {path}: {reason}")
        })
    })
}

fn to_json<T: Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The built-in material `name` as JSON.
#[pyfunction]
fn material(name: &str) -> PyResult<String> {
    to_json(&materials::get(name).map_err(py_err)?)
}

/// Runs a plan (JSON: `colloidem_run::Plan`) with the GIL released: `existing` is
/// "refuse", "resume" or "overwrite"; stops at `stop_at` (s) with a checkpoint. Returns
/// "finished" or "stopped".
#[pyfunction]
fn run_plan(py: Python<'_>, plan: &str, existing: &str, stop_at: f64) -> PyResult<String> {
    let plan = Plan::from_json(plan).map_err(py_err)?;
    let existing = match existing {
        "refuse" => Existing::Refuse,
        "resume" => Existing::Resume,
        "overwrite" => Existing::Overwrite,
        other => {
            return Err(PyValueError::new_err(format!(
                "existing = {other:?}: valid are 'refuse', 'resume', 'overwrite'"
            )));
        }
    };
    let outcome = py
        .detach(|| colloidem_run::execute(&plan, existing, stop_at))
        .map_err(py_err)?;
    Ok(match outcome {
        Outcome::Finished => "finished",
        Outcome::Stopped => "stopped",
    }
    .into())
}

/// A plan's TOML form (from its JSON), checked.
#[pyfunction]
fn plan_toml(plan: &str) -> PyResult<String> {
    Plan::from_json(plan)
        .and_then(|p| p.to_toml())
        .map_err(py_err)
}

/// A plan file (TOML or JSON) read, checked and given as JSON.
#[pyfunction]
fn read_plan(path: PathBuf) -> PyResult<String> {
    Ok(Plan::read(&path).map_err(py_err)?.to_json())
}

/// A table column's (name, unit, value).
type Column = (String, String, f64);

/// Names of the built-in materials.
#[pyfunction]
fn material_names() -> Vec<&'static str> {
    materials::LIBRARY.to_vec()
}

/// Validates a material given as JSON; returns it normalised.
#[pyfunction]
fn validate_material(json: &str) -> PyResult<String> {
    let m: Material = parse("material", json)?;
    to_json(&m.validated().map_err(py_err)?)
}

/// Resolves a water configuration (JSON) to its properties (JSON).
#[pyfunction]
fn water(json: &str) -> PyResult<String> {
    let cfg: WaterConfig = parse("water", json)?;
    to_json(&cfg.resolve().map_err(py_err)?)
}

/// Lifshitz Hamaker constant (J) of two materials across water.
#[pyfunction]
fn hamaker_constant(m1: &str, m2: &str, water: &str) -> PyResult<f64> {
    let m1: Material = parse("material", m1)?;
    let m2: Material = parse("material", m2)?;
    let w: WaterConfig = parse("water", water)?;
    let m1 = m1.validated().map_err(py_err)?;
    let m2 = m2.validated().map_err(py_err)?;
    Ok(lifshitz_hamaker(
        &m1.optical,
        &m2.optical,
        &w.resolve().map_err(py_err)?,
    ))
}

fn extremum<'py>(py: Python<'py>, e: &Option<Extremum>) -> PyResult<Option<Bound<'py, PyDict>>> {
    e.map(|e| {
        let d = PyDict::new(py);
        d.set_item("distance", e.distance)?;
        d.set_item("energy", e.energy)?;
        d.set_item("energy_kT", e.energy_kt)?;
        Ok(d)
    })
    .transpose()
}

fn run_profile(py: Python<'_>, json: &str) -> PyResult<(ProfileRequest, Profile)> {
    let request: ProfileRequest = parse("profile request", json)?;
    let p = py.detach(|| compute_profile(&request)).map_err(py_err)?;
    Ok((request, p))
}

/// A profile against a rough wall from a request (JSON): distance from first contact
/// (N), placements (P, 2), energy and force (P, N), per placement the barrier (None or a
/// dict), the largest attractive force and the height of first contact, and kT.
#[pyfunction]
fn rough_profile<'py>(py: Python<'py>, request: &str) -> PyResult<Bound<'py, PyDict>> {
    let request: colloidem_core::profile::RoughRequest = parse("rough profile request", request)?;
    let p = py
        .detach(|| colloidem_core::profile::rough_profile(&request))
        .map_err(py_err)?;
    let rows = p.placements.len();
    let n = p.distance.len();
    let d = PyDict::new(py);
    d.set_item("distance", p.distance.into_pyarray(py))?;
    let xy: Vec<f64> = p.placements.iter().flat_map(|&(x, y)| [x, y]).collect();
    d.set_item("placements", xy.into_pyarray(py).reshape([rows, 2])?)?;
    d.set_item("energy", p.energy.into_pyarray(py).reshape([rows, n])?)?;
    d.set_item("force", p.force.into_pyarray(py).reshape([rows, n])?)?;
    let barriers = PyList::empty(py);
    for b in &p.barrier {
        barriers.append(extremum(py, b)?)?;
    }
    d.set_item("barrier", barriers)?;
    d.set_item(
        "max_attractive_force",
        p.max_attractive_force.into_pyarray(py),
    )?;
    d.set_item("touch", p.touch.into_pyarray(py))?;
    d.set_item("thermal_energy", p.thermal_energy)?;
    Ok(d)
}

/// Computes a potential profile from a request (JSON); returns a dict of numpy arrays
/// and derived quantities.
#[pyfunction]
fn profile<'py>(py: Python<'py>, request: &str) -> PyResult<Bound<'py, PyDict>> {
    let (_, p) = run_profile(py, request)?;
    let d = PyDict::new(py);
    let components = PyDict::new(py);
    for c in p.components {
        components.set_item(
            c.family.name(),
            (c.energy.into_pyarray(py), c.force.into_pyarray(py)),
        )?;
    }
    d.set_item("components", components)?;
    d.set_item("barrier", extremum(py, &p.barrier)?)?;
    d.set_item("secondary_minimum", extremum(py, &p.secondary_minimum)?)?;
    d.set_item("primary_minimum", extremum(py, &p.primary_minimum)?)?;
    d.set_item("max_attractive_force", p.max_attractive_force)?;
    d.set_item(
        "max_attractive_force_distance",
        p.max_attractive_force_distance,
    )?;
    d.set_item(
        "secondary_max_attractive_force",
        p.secondary_max_attractive_force,
    )?;
    d.set_item("stokes_velocity", p.stokes_velocity)?;
    d.set_item("thermal_energy", p.thermal_energy)?;
    d.set_item("viscosity", p.viscosity)?;
    d.set_item("parameters", to_json(&p.parameters)?)?;
    d.set_item("distance", p.distance.into_pyarray(py))?;
    d.set_item("energy", p.energy.into_pyarray(py))?;
    d.set_item("force", p.force.into_pyarray(py))?;
    Ok(d)
}

/// Computes a profile and writes it to an HDF5 file (the request is stored in `/config`).
#[pyfunction]
fn save_profile(py: Python<'_>, request: &str, path: PathBuf) -> PyResult<()> {
    let (req, p) = run_profile(py, request)?;
    let config = to_json(&req)?;
    py.detach(|| colloidem_core::io::hdf5::write_profile(&path, &p, &config))
        .map_err(py_err)
}

/// Reads an STL file into a wall shape (JSON).
#[pyfunction]
fn load_stl(path: PathBuf, scale: f64, require_closed: bool) -> PyResult<String> {
    to_json(&colloidem_core::walls::load_stl(&path, scale, require_closed).map_err(py_err)?)
}

fn vec3s(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<Vec3>> {
    let view = a.as_array();
    if view.ncols() != 3 {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape (N, 3), got {:?}",
            view.shape()
        )));
    }
    Ok(view
        .rows()
        .into_iter()
        .map(|r| Vec3::new(r[0], r[1], r[2]))
        .collect())
}

fn array3<'py>(py: Python<'py>, v: &[Vec3]) -> Bound<'py, PyArray2<f64>> {
    let mut a = Array2::zeros((v.len(), 3));
    for (i, x) in v.iter().enumerate() {
        for k in 0..3 {
            a[[i, k]] = x[k];
        }
    }
    a.into_pyarray(py)
}

/// Steps between checks for Ctrl-C while the GIL is released.
const SIGNAL_CHECK_STEPS: u64 = 200;

/// Wall time between two progress updates of an advance, s.
const PROGRESS_S: f64 = 0.25;

/// The run of a file's `/checkpoint` (`Run::from_checkpoint`) with `changes`.
fn restore(path: &std::path::Path, changes: &Changes) -> PyResult<Run> {
    Run::from_checkpoint(path, changes).map_err(py_err)
}

/// Refuses a run file whose HDF5 global heaps would make the HDF5 library loop for ever
/// (`colloidem_core::io::heap_check`); call before reading it with h5py.
#[pyfunction]
fn check_run_file(path: PathBuf) -> PyResult<()> {
    colloidem_core::io::heap_check::check_global_heaps(&path).map_err(py_err)
}

/// A DEM simulation with its coupled fluid and run file, `colloidem_run::Run` (see
/// `colloidem.Simulation` for the Python face).
#[pyclass(name = "Simulation", module = "colloidem._core")]
struct PySimulation {
    run: Run,
}

impl PySimulation {
    fn sim(&self) -> &Simulation {
        self.run.simulation()
    }

    fn sim_mut(&mut self) -> &mut Simulation {
        self.run.simulation_mut()
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    fn new(config: &str) -> PyResult<Self> {
        let simulation: SimulationConfig = parse("simulation configuration", config)?;
        let config = RunConfig {
            simulation,
            fluid: None,
        };
        Ok(Self {
            run: Run::new(config).map_err(py_err)?,
        })
    }

    /// Restores `/checkpoint`; `interactions` (JSON, "null" for none) replaces the stored
    /// colloid forces, e.g. to backwash one clog with scaled adhesion; `dt` (s) and
    /// `inertia_scale` replace the stored ones.
    #[staticmethod]
    #[pyo3(signature = (path, interactions=None, dt=None, inertia_scale=None))]
    fn from_checkpoint(
        path: PathBuf,
        interactions: Option<&str>,
        dt: Option<f64>,
        inertia_scale: Option<f64>,
    ) -> PyResult<Self> {
        let interactions = interactions
            .map(|json| parse::<Option<InteractionSpec>>("interactions", json))
            .transpose()?;
        let changes = Changes {
            interactions,
            dt,
            inertia_scale,
        };
        Ok(Self {
            run: restore(&path, &changes)?,
        })
    }

    /// Replaces this simulation's state by the `/checkpoint` of `path` (with the
    /// configuration and fluid stored with it): the state a resumed run continues from.
    fn load_checkpoint(&mut self, path: PathBuf) -> PyResult<()> {
        if self.run.writer().is_ok() {
            return Err(PyValueError::new_err(
                "an output is open: close it before loading a checkpoint",
            ));
        }
        // the cadence is the session's, not the checkpoint's: it stays
        let cadence = self.run.cadence.clone();
        self.run = restore(&path, &Changes::default())?;
        self.run.cadence = cadence;
        Ok(())
    }

    fn config_json(&self) -> String {
        self.run.config().to_json()
    }

    /// Begins a stage (JSON `colloidem_run::Stage`) at the current time, on the
    /// geometry's flow path (JSON `FlowPath`) with the fluid every stage couples (JSON
    /// `FluidSetup`; the stage replaces its inlet); returns the stage's state (JSON).
    fn stage_begin(&mut self, stage: &str, path: &str, fluid: &str) -> PyResult<String> {
        let stage: Stage = parse("stage", stage)?;
        let path: FlowPath = parse("geometry", path)?;
        let fluid: FluidSetup = parse("fluid", fluid)?;
        stage.validate().map_err(py_err)?;
        path.validate().map_err(py_err)?;
        let state = stage.begin(&mut self.run, &path, &fluid).map_err(py_err)?;
        to_json(&state)
    }

    /// A stage's interval bookkeeping (deletions, feed) from its state (JSON); its record
    /// goes to the run file's `protocol` table when a file is open. Returns the new state
    /// (JSON) and the record as (column, unit, value).
    fn stage_interval(
        &mut self,
        stage: &str,
        path: &str,
        state: &str,
    ) -> PyResult<(String, Vec<Column>)> {
        let stage: Stage = parse("stage", stage)?;
        let path: FlowPath = parse("geometry", path)?;
        let mut state: StageState = parse("stage state", state)?;
        let record = stage
            .on_interval(&mut self.run, &path, &mut state)
            .map_err(py_err)?;
        if self.run.has_output() {
            let w = self.run.writer().map_err(py_err)?;
            w.append_row("protocol", &record).map_err(py_err)?;
        }
        let record = record
            .into_iter()
            .map(|(n, u, v)| (n.to_string(), u.to_string(), v))
            .collect();
        Ok((to_json(&state)?, record))
    }

    /// The box (lo, hi) m a filtration (JSON stage) feeds species `species` into.
    fn inlet_slab(
        &self,
        stage: &str,
        path: &str,
        species: usize,
    ) -> PyResult<([f64; 3], [f64; 3])> {
        let f: Filtration = match parse::<Stage>("stage", stage)? {
            Stage::Filtration(f) => f,
            Stage::Backwash(_) => return Err(PyValueError::new_err("a backwash has no feed")),
        };
        let path: FlowPath = parse("geometry", path)?;
        let (lo, hi) = f.inlet_slab(&self.run, &path, species).map_err(py_err)?;
        Ok((lo.into(), hi.into()))
    }

    /// Whether a fluid of configuration `fluid` (JSON) with `walls` (JSON) can continue
    /// the coupled fluid's state: the same grid and walls (`FluidSetup::continues`).
    fn continues_fluid(&self, fluid: &str, walls: &str) -> PyResult<bool> {
        let fluid: FluidConfig = parse("fluid configuration", fluid)?;
        let walls: Vec<WallSpec> = parse("walls", walls)?;
        Ok(self
            .run
            .config()
            .fluid
            .as_ref()
            .is_some_and(|now| now.continues(&fluid, &walls)))
    }

    #[pyo3(signature = (species, positions, velocities=None, max_overlap=None))]
    fn add_particles(
        &mut self,
        species: usize,
        positions: PyReadonlyArray2<'_, f64>,
        velocities: Option<PyReadonlyArray2<'_, f64>>,
        max_overlap: Option<f64>,
    ) -> PyResult<Vec<u64>> {
        let x = vec3s(&positions, "positions")?;
        let v = velocities.map(|v| vec3s(&v, "velocities")).transpose()?;
        let tolerance = max_overlap.unwrap_or(colloidem_core::simulation::OVERLAP_TOLERANCE);
        self.sim_mut()
            .add_particles_overlapping(species, &x, v.as_deref(), tolerance)
            .map_err(py_err)
    }

    /// FIRE relaxation of the overlaps; the report as JSON.
    fn relax_overlaps(&mut self, target: f64, max_iterations: u64) -> PyResult<String> {
        let report = self
            .sim_mut()
            .relax_overlaps(target, max_iterations)
            .map_err(py_err)?;
        serde_json::to_string(&report).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    #[pyo3(signature = (species, lo, hi, volume_fraction, count, max_attempts, along=None))]
    #[allow(clippy::too_many_arguments)]
    fn insert_random(
        &mut self,
        py: Python<'_>,
        species: usize,
        lo: [f64; 3],
        hi: [f64; 3],
        volume_fraction: f64,
        count: i64,
        max_attempts: u64,
        along: Option<[f64; 3]>,
    ) -> PyResult<Vec<u64>> {
        let target = if count >= 0 {
            InsertionTarget::Count(count as usize)
        } else {
            InsertionTarget::VolumeFraction(volume_fraction)
        };
        // Ctrl-C (or any pending signal) stops a long insertion within milliseconds
        let mut signal: Option<PyErr> = None;
        let mut stop = || match py.check_signals() {
            Ok(()) => false,
            Err(e) => {
                signal = Some(e);
                true
            }
        };
        let out = self.run.simulation_mut().insert_interruptibly(
            species,
            Vec3::from(lo),
            Vec3::from(hi),
            target,
            max_attempts,
            along.map(Vec3::from),
            &mut stop,
        );
        match (out, signal) {
            (_, Some(e)) => Err(e),
            (out, None) => out.map_err(py_err),
        }
    }

    fn delete_in(&mut self, lo: [f64; 3], hi: [f64; 3]) -> usize {
        self.sim_mut().delete_in(Vec3::from(lo), Vec3::from(hi))
    }

    /// Couples `fluid` (moved into the simulation) with the coupling settings (JSON);
    /// `stored` (JSON: the fluid's configuration, walls and coupling) goes into the
    /// run file's configuration, so that a restart rebuilds the fluid. With `keep_state`
    /// the fluid continues the coupled fluid's state (`Simulation::continue_fluid`).
    #[pyo3(signature = (fluid, coupling, stored, keep_state=false))]
    fn attach_fluid(
        &mut self,
        fluid: &mut fluid::PyFluid,
        coupling: &str,
        stored: &str,
        keep_state: bool,
    ) -> PyResult<()> {
        let setup: FluidSetup = parse("stored fluid", stored)?;
        let coupling: CouplingConfig = parse("coupling", coupling)?;
        if coupling != setup.coupling {
            return Err(PyValueError::new_err(
                "attach_fluid: the coupling differs from the stored one",
            ));
        }
        // refused before the solver is taken: the fluid stays usable
        setup.check_medium(self.sim().water()).map_err(py_err)?;
        let solver = fluid.solver.take().ok_or_else(|| {
            PyValueError::new_err("this fluid is already attached to a simulation")
        })?;
        self.run
            .attach_fluid(solver, setup, keep_state)
            .map_err(py_err)
    }

    fn suggest_timestep(&self, speed: f64) -> PyResult<String> {
        to_json(&self.sim().suggest_timestep(speed).map_err(py_err)?)
    }

    /// Advances `n` steps with the GIL released, checking for Ctrl-C every few hundred.
    fn run_steps(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let mut left = n;
        while left > 0 {
            let k = left.min(SIGNAL_CHECK_STEPS);
            let sim = self.sim_mut();
            py.detach(|| sim.step(k)).map_err(py_err)?;
            py.check_signals()?;
            left -= k;
        }
        Ok(())
    }

    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        self.run_steps(py, n)
    }

    /// When the frames, fluid frames, checkpoints and hook are next due (s; inf: never),
    /// their intervals (s; None: off) and the step of the last frame (`Cadence`).
    fn cadence<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.run.cadence;
        let d = PyDict::new(py);
        d.set_item("frame_every", c.frame_every)?;
        d.set_item("checkpoint_every", c.checkpoint_every)?;
        d.set_item("fluid_every", c.fluid_every)?;
        d.set_item("next_frame", c.next_frame)?;
        d.set_item("next_ckpt", c.next_ckpt)?;
        d.set_item("next_fluid", c.next_fluid)?;
        d.set_item("next_hook", c.next_hook)?;
        d.set_item("last_frame", c.last_frame)?;
        Ok(d)
    }

    /// Sets the cadence's entries given in `values` (the keys of `cadence()`).
    fn set_cadence(&mut self, values: &Bound<'_, PyDict>) -> PyResult<()> {
        let c = &mut self.run.cadence;
        for (key, value) in values.iter() {
            let key: String = key.extract()?;
            match key.as_str() {
                "frame_every" => c.frame_every = value.extract()?,
                "checkpoint_every" => c.checkpoint_every = value.extract()?,
                "fluid_every" => c.fluid_every = value.extract()?,
                "next_frame" => c.next_frame = value.extract()?,
                "next_ckpt" => c.next_ckpt = value.extract()?,
                "next_fluid" => c.next_fluid = value.extract()?,
                "next_hook" => c.next_hook = value.extract()?,
                "last_frame" => c.last_frame = value.extract()?,
                other => {
                    return Err(PyValueError::new_err(format!(
                        "set_cadence: unknown entry {other:?}"
                    )));
                }
            }
        }
        Ok(())
    }

    /// Advances to `until` (s) with the run's cadence (`colloidem_run::Advance`): frames
    /// are written here; `hook()` runs the protocol's interval hook every `hook_every`
    /// (s), `checkpoint()` writes a checkpoint with the session, `progress()` follows
    /// each chunk of steps. Returns True when stopped at `stop_at` (s). The simulation
    /// is not borrowed while a callback runs, so the callbacks may use it.
    #[pyo3(signature = (until, stop_at, hook_every, hook, checkpoint, progress))]
    #[allow(clippy::too_many_arguments)]
    fn advance(
        slf: &Bound<'_, Self>,
        py: Python<'_>,
        until: f64,
        stop_at: f64,
        hook_every: Option<f64>,
        hook: Py<PyAny>,
        checkpoint: Py<PyAny>,
        progress: Py<PyAny>,
    ) -> PyResult<bool> {
        let mut advance = Advance::new(&mut slf.borrow_mut().run, until, stop_at, hook_every);
        // steps in pieces of about PROGRESS_S of wall time, `progress()` after each: the
        // bar moves between due operations too (the trajectory is the same: a step does
        // not depend on how the steps are grouped)
        let mut piece = SIGNAL_CHECK_STEPS;
        loop {
            let action = advance.next(&mut slf.borrow_mut().run).map_err(py_err)?;
            match action {
                Action::Hook => {
                    hook.call0(py)?;
                }
                Action::Steps(n) => {
                    let mut left = n;
                    while left > 0 {
                        let k = left.min(piece);
                        let start = std::time::Instant::now();
                        slf.borrow_mut().run_steps(py, k)?;
                        left -= k;
                        if left > 0 {
                            progress.call0(py)?;
                        }
                        let took = start.elapsed().as_secs_f64().max(1e-6);
                        piece = ((k as f64) * PROGRESS_S / took).clamp(1.0, 1e9) as u64;
                    }
                }
                Action::Checkpoint => {
                    checkpoint.call0(py)?;
                }
                Action::Progress => {
                    progress.call0(py)?;
                }
                Action::Reached => return Ok(false),
                Action::Stopped => return Ok(true),
            }
        }
    }

    /// Writes a frame, records its step and adds the fluid's fields when due.
    fn write_frames(&mut self) -> PyResult<()> {
        self.run.write_frames().map_err(py_err)
    }

    /// Adds the fluid's fields to this step's frame when a fluid frame is due.
    fn write_fluid_if_due(&mut self) -> PyResult<()> {
        self.run.write_fluid_if_due().map_err(py_err)
    }

    /// Creates the run file; `run` (JSON: geometry, protocol, case) goes to `/run`.
    #[pyo3(signature = (path, run=None))]
    fn open_output(&mut self, path: PathBuf, run: Option<&str>) -> PyResult<()> {
        self.run.open_output(&path, run).map_err(py_err)
    }

    /// Re-opens the run file `path` to continue it from its checkpoint (see
    /// `RunWriter::reopen`: what was written after the checkpoint is dropped); `run`
    /// (JSON) replaces `/run`. Returns the session text stored with the checkpoint.
    #[pyo3(signature = (path, run=None))]
    fn reopen_output(&mut self, path: PathBuf, run: Option<&str>) -> PyResult<Option<String>> {
        self.run.reopen_output(&path, run).map_err(py_err)
    }

    /// Appends a row `{column: value}` with `units` `{column: unit}` to the table
    /// `group` of the open output (e.g. `/protocol`); rewrites `/run` if `run` is given.
    #[pyo3(signature = (group, names, units, values, run=None))]
    fn append_row(
        &mut self,
        group: &str,
        names: Vec<String>,
        units: Vec<String>,
        values: Vec<f64>,
        run: Option<&str>,
    ) -> PyResult<()> {
        if names.len() != values.len() || units.len() != values.len() {
            return Err(PyValueError::new_err(
                "names, units and values differ in length",
            ));
        }
        let w = self.run.writer().map_err(py_err)?;
        let cols: Vec<(&str, &str, f64)> = names
            .iter()
            .zip(&units)
            .zip(&values)
            .map(|((n, u), v)| (n.as_str(), u.as_str(), *v))
            .collect();
        w.append_row(group, &cols).map_err(py_err)?;
        if let Some(run) = run {
            w.write_text("run", run).map_err(py_err)?;
        }
        Ok(())
    }

    /// Deletes the particles with these ids; returns how many were removed.
    fn delete_ids(&mut self, ids: Vec<u64>) -> usize {
        self.sim_mut().delete_ids(&ids)
    }

    /// Where the steps' time went (s, `colloidem_core::timing::StepTimings`) as JSON,
    /// with the coupling's overhead over the pair loop (None without a solved fluid).
    fn timings(&self) -> PyResult<String> {
        let t = self.sim().timings();
        let mut v = serde_json::to_value(t).map_err(|e| PyValueError::new_err(e.to_string()))?;
        v["coupling_overhead"] = serde_json::json!(t.coupling_overhead());
        to_json(&v)
    }

    /// Pressure drop (Pa), superficial velocity (m/s) and mean voidage of the coupled
    /// fluid as JSON, or None without one.
    fn fluid_observables(&self) -> PyResult<Option<String>> {
        self.sim()
            .fluid_observables()
            .map(|o| to_json(&o))
            .transpose()
    }

    /// Writes the checkpoint, with the current configuration and `session` (JSON: what
    /// a resumed run needs beyond the simulation's state).
    #[pyo3(signature = (session=None))]
    fn write_checkpoint(&mut self, session: Option<&str>) -> PyResult<()> {
        self.run.write_checkpoint(session).map_err(py_err)
    }

    fn close_output(&mut self) {
        self.run.close_output();
    }

    #[getter]
    fn time(&self) -> f64 {
        self.sim().time()
    }

    #[getter]
    fn steps(&self) -> u64 {
        self.sim().steps()
    }

    #[getter]
    fn escaped(&self) -> [u64; 6] {
        self.sim().escaped()
    }

    /// Each species' contact radius (m): a hard sphere's, a microgel shell's.
    fn species_radii(&self) -> Vec<f64> {
        self.sim()
            .config()
            .species
            .iter()
            .map(|s| s.radius())
            .collect()
    }

    #[getter]
    fn n_particles(&self) -> usize {
        self.sim().particles().len()
    }

    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.sim().particles().x)
    }

    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.sim().particles().v)
    }

    fn angular_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        array3(py, &self.sim().particles().w)
    }

    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = self.sim().particles();
        let total: Vec<_> = (0..p.len()).map(|i| p.total_force(i)).collect();
        array3(py, &total)
    }

    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        self.sim().particles().id.clone().into_pyarray(py)
    }

    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.sim().particles().radius.clone().into_pyarray(py)
    }

    fn coordination<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.sim().contact_counts().into_pyarray(py)
    }

    #[pyo3(signature = (bond_gap=None, wall_gap=None))]
    fn contacts<'py>(
        &self,
        py: Python<'py>,
        bond_gap: Option<f64>,
        wall_gap: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        analysis::simulation_contacts(py, self.sim(), bond_gap, wall_gap)
    }

    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        analysis::simulation_events(py, self.sim())
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimulation>()?;
    m.add_class::<fluid::PyFluid>()?;
    m.add_function(wrap_pyfunction!(load_stl, m)?)?;
    m.add_function(wrap_pyfunction!(check_run_file, m)?)?;
    m.add_function(wrap_pyfunction!(run_plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan_toml, m)?)?;
    m.add_function(wrap_pyfunction!(read_plan, m)?)?;
    m.add_function(wrap_pyfunction!(fluid::automatic_interval, m)?)?;
    m.add_function(wrap_pyfunction!(fluid::schedule_value, m)?)?;
    m.add_function(wrap_pyfunction!(fluid::schedule_integral, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("RECORD_EVERY", colloidem_run::stage::RECORD_EVERY)?;
    m.add(
        "FEED_SLAB_DIAMETERS",
        colloidem_run::stage::FEED_SLAB_DIAMETERS,
    )?;
    m.add_function(wrap_pyfunction!(material, m)?)?;
    m.add_function(wrap_pyfunction!(material_names, m)?)?;
    m.add_function(wrap_pyfunction!(validate_material, m)?)?;
    m.add_function(wrap_pyfunction!(water, m)?)?;
    m.add_function(wrap_pyfunction!(hamaker_constant, m)?)?;
    m.add_function(wrap_pyfunction!(profile, m)?)?;
    m.add_function(wrap_pyfunction!(rough_profile, m)?)?;
    m.add_function(wrap_pyfunction!(save_profile, m)?)?;
    analysis::register(m)?;
    Ok(())
}
