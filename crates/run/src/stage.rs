//! The stages of a filtration or backwash run (SPEC §7, §10): what each does at its start
//! and at every interval, and what it records.
//!
//! - [`Filtration`]: at a mean inlet velocity or a transmembrane pressure (each a
//!   schedule in the stage's own time), fed as a flux: over each interval φ·A·∫u dt of
//!   particle volume enters the inlet slab ([`FEED_SLAB_DIAMETERS`] diameters deep),
//!   placed with probability proportional to the local inflow u·n and moving with the
//!   fluid there; the fraction of a particle owed is carried to the next interval; under
//!   a pressure u is the interval's mean superficial velocity. Particles in the outlet
//!   region are deleted. A pressure schedule with no feed is the soft-cake study's
//!   pressure steps.
//! - [`Backwash`]: keeps only the attached particles, reverses the flow along its
//!   schedule and deletes what is washed back into the feed region; records the
//!   efficiency 1 − N_att(t)/N_att(0).
//!
//! Each records a row of the run file's `protocol` table per interval (time-averaged
//! pressure drop and superficial velocity over the interval's fluid steps, SPEC §8).
//! Invariant: a stage's [`StageState`] with the simulation's checkpoint continues the
//! stage bit for bit.

use colloidem_core::Vec3;
use colloidem_core::error::{Error, Result};
use colloidem_core::flow::FluidObservables;
use colloidem_core::simulation::InsertionTarget;
use colloidem_fluid::coupling::automatic_interval;
use colloidem_fluid::solver::{Boundary, Face, Schedule};
use serde::{Deserialize, Serialize};

use crate::config::FluidSetup;
use crate::run::{Run, live_graph};

/// Longest default interval between a stage's records and feed deliveries, s.
pub const RECORD_EVERY: f64 = 1e-4;
/// Thickness of the inlet slab the feed enters through, in particle diameters.
pub const FEED_SLAB_DIAMETERS: f64 = 3.0;
/// Tolerance and iteration limit of the steady solve that starts a stage's fresh fluid.
const STEADY_TOL: f64 = 1e-6;
const STEADY_ITERATIONS: usize = 2000;
/// Rejected draws before a feed delivery gives up (then particles enter one by one).
const FEED_ATTEMPTS: u64 = 200_000;
/// Rejected draws for a stage's prefill.
const PREFILL_ATTEMPTS: u64 = 10_000_000;

/// A stage's record: (column, unit, value) per column of the `protocol` table.
pub type Record = Vec<(&'static str, &'static str, f64)>;

/// A box, lower and upper corner, m.
pub type Region = [[f64; 3]; 2];

/// Where the feed enters and leaves a pore structure (the geometry's part a protocol
/// needs; Python's `Geometry.to_config()` under the run file's `/run`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlowPath {
    /// Axis of the mean flow, 0–2.
    pub flow_axis: usize,
    /// Direction of the filtration flow along it, +1 or −1.
    pub flow_sign: i32,
    /// The region the feed enters (its slab next to the inlet face).
    pub feed_region: Region,
    /// Particles here are deleted during a filtration (None: none).
    #[serde(default)]
    pub outlet_region: Option<Region>,
    /// Filled with feed at a filtration's start when it asks (None: no prefill).
    #[serde(default)]
    pub prefill_region: Option<Region>,
    /// The membrane's resistance R_M, 1/m (0: none), for a pressure stage's speed scale.
    #[serde(default)]
    pub membrane_resistance: f64,
}

impl FlowPath {
    /// Checks the axis, the sign and the regions' corners.
    pub fn validate(&self) -> Result<()> {
        if self.flow_axis > 2 {
            return Err(invalid(
                "geometry.flow_axis",
                format!("{} is not 0, 1 or 2", self.flow_axis),
            ));
        }
        if self.flow_sign.abs() != 1 {
            return Err(invalid(
                "geometry.flow_sign",
                format!("{} is not +1 or -1", self.flow_sign),
            ));
        }
        for (name, r) in [
            ("feed_region", Some(self.feed_region)),
            ("outlet_region", self.outlet_region),
        ] {
            if let Some([lo, hi]) = r
                && (0..3).any(|k| !(lo[k].is_finite() && hi[k].is_finite() && lo[k] < hi[k]))
            {
                return Err(invalid(
                    &format!("geometry.{name}"),
                    format!("corners {lo:?} to {hi:?} m do not span a box (lo < hi on every axis)"),
                ));
            }
        }
        Ok(())
    }

    /// The face the feed enters through.
    pub fn inlet_face(&self) -> Face {
        face(self.flow_axis, self.flow_sign < 0)
    }

    /// Unit vector of the filtration flow.
    pub fn along(&self) -> Vec3 {
        let mut n = Vec3::zeros();
        n[self.flow_axis] = f64::from(self.flow_sign);
        n
    }
}

fn face(axis: usize, upper: bool) -> Face {
    Face::ALL[2 * axis + usize::from(upper)]
}

fn invalid(parameter: &str, reason: String) -> Error {
    Error::Invalid {
        parameter: parameter.into(),
        reason,
    }
}

/// A schedule given as a constant or as `[[t s, value], ...]` pairs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Points {
    /// One value at all times.
    Constant(f64),
    /// Knots (t s, value), t strictly increasing.
    Knots(Vec<[f64; 2]>),
}

impl Points {
    /// The checked schedule of parameter `name` in `unit`.
    pub fn schedule(&self, name: &str, unit: &'static str) -> Result<Schedule> {
        let s = match self {
            Points::Constant(v) => Schedule::constant(*v),
            Points::Knots(k) => Schedule {
                times: k.iter().map(|p| p[0]).collect(),
                values: k.iter().map(|p| p[1]).collect(),
            },
        };
        s.validate(name, unit)?;
        if s.times[0] < 0.0 {
            return Err(invalid(
                name,
                format!("starts at t = {:e} s: valid is t >= 0 s", s.times[0]),
            ));
        }
        Ok(s)
    }
}

/// What drives a filtration: the mean inlet velocity (m/s) or the inlet pressure above
/// the outlet's (Pa).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Drive {
    /// Mean inlet velocity, m/s.
    Velocity(Points),
    /// Transmembrane pressure, Pa.
    Pressure(Points),
}

/// A filtration stage (see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Filtration {
    /// Length, s.
    pub duration: f64,
    /// Feed volume fraction φ, 0–0.5.
    pub feed_fraction: f64,
    /// Velocity or pressure schedule.
    #[serde(flatten)]
    pub drive: Drive,
    /// The species fed (default: the first).
    #[serde(default)]
    pub species: Option<String>,
    /// Interval of the records and feed deliveries, s (default: the time the flow needs
    /// to cross half the feed region, at most [`RECORD_EVERY`]).
    #[serde(default)]
    pub every: Option<f64>,
    /// Fill the geometry's prefill region with feed at the start.
    #[serde(default)]
    pub prefill: bool,
}

/// A backwash stage (see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Backwash {
    /// Reversed mean velocity, m/s (positive: against the filtration), in stage time.
    pub schedule: Points,
    /// Keep only the attached particles at the start.
    #[serde(default = "yes")]
    pub keep_attached: bool,
    /// Interval of the records, s.
    #[serde(default = "record_every")]
    pub every: f64,
}

fn yes() -> bool {
    true
}

fn record_every() -> f64 {
    RECORD_EVERY
}

/// One stage of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Stage {
    /// Filtration at a velocity or a pressure.
    Filtration(Filtration),
    /// Backwash along a velocity schedule.
    Backwash(Backwash),
}

/// What a running stage keeps beyond the simulation's state (in the checkpoint's session).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageState {
    /// Simulated time of the stage's start, s.
    pub t0: f64,
    /// Interval of its records, s.
    pub every: f64,
    /// Index of the species fed.
    pub species: usize,
    /// The fluid's running sums at the start of the current averaging window.
    pub window: Option<FluidObservables>,
    /// Particles owed to the feed (the fraction carried over).
    pub owed: f64,
    /// Stage time the feed is delivered up to, s.
    pub fed_until: f64,
    /// Whether the feed has once not fitted into its slab (warned once).
    pub warned_full: bool,
    /// Attached particles at a backwash's start.
    pub n0: u64,
}

impl Stage {
    /// Length, s.
    pub fn duration(&self) -> Result<f64> {
        match self {
            Stage::Filtration(f) => Ok(f.duration),
            Stage::Backwash(b) => Ok(*b
                .schedule
                .schedule("backwash.schedule", "m/s")?
                .times
                .last()
                .unwrap_or(&0.0)),
        }
    }

    /// The stage's name in logs and records.
    pub fn kind(&self) -> &'static str {
        match self {
            Stage::Filtration(f)
                if matches!(f.drive, Drive::Pressure(_)) && f.feed_fraction == 0.0 =>
            {
                "pressure_steps"
            }
            Stage::Filtration(_) => "filtration",
            Stage::Backwash(_) => "backwash",
        }
    }

    /// Checks the parameters: positive lengths and intervals, φ in 0–0.5, schedules.
    pub fn validate(&self) -> Result<()> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(
                    name,
                    format!("{v:e} s is out of range: valid is > 0 s"),
                ))
            }
        };
        match self {
            Stage::Filtration(f) => {
                positive("filtration.duration", f.duration)?;
                if !(0.0..=0.5).contains(&f.feed_fraction) {
                    return Err(invalid(
                        "filtration.feed_fraction",
                        format!(
                            "{} is out of range: valid is 0 to 0.5 (volume fraction of the feed)",
                            f.feed_fraction
                        ),
                    ));
                }
                if let Some(e) = f.every {
                    positive("filtration.every", e)?;
                }
                f.schedule()?;
            }
            Stage::Backwash(b) => {
                positive("backwash.every", b.every)?;
                positive("backwash.schedule (its last time)", self.duration()?)?;
            }
        }
        Ok(())
    }

    /// Largest mean fluid speed the stage imposes, m/s (a pressure's clean-membrane
    /// Darcy flux Δp/(η R_M), or 1 mm/s without a membrane).
    pub fn max_speed(&self, path: &FlowPath, viscosity: f64) -> Result<f64> {
        let largest = |s: &Schedule| s.values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        Ok(match self {
            Stage::Filtration(f) => match (&f.drive, f.schedule()?) {
                (Drive::Velocity(_), s) => largest(&s),
                (Drive::Pressure(_), s) if path.membrane_resistance > 0.0 => {
                    largest(&s) / (viscosity * path.membrane_resistance)
                }
                (Drive::Pressure(_), _) => 1e-3,
            },
            Stage::Backwash(b) => largest(&b.schedule.schedule("backwash.schedule", "m/s")?),
        })
    }

    /// Begins the stage at the run's current time: couples its fluid (a filtration after
    /// another stage on the same grid continues that flow; otherwise the fluid starts
    /// from its steady solve), prepares the particles (prefill, or the backwash's
    /// attached set) and returns the stage's state.
    pub fn begin(&self, run: &mut Run, path: &FlowPath, base: &FluidSetup) -> Result<StageState> {
        let t0 = run.simulation().time();
        let mut state = StageState {
            t0,
            ..StageState::default()
        };
        match self {
            Stage::Filtration(f) => {
                state.species = f.species_index(run)?;
                let inlet = match &f.drive {
                    Drive::Velocity(_) => Boundary::VelocityInlet {
                        face: path.inlet_face(),
                        velocity: shifted(&f.schedule()?, t0, 1.0),
                    },
                    Drive::Pressure(_) => Boundary::PressureInlet {
                        face: path.inlet_face(),
                        pressure: shifted(&f.schedule()?, t0, 1.0),
                    },
                };
                let setup = with_inlet(base, inlet);
                let continues = run
                    .config()
                    .fluid
                    .as_ref()
                    .is_some_and(|now| now.continues(&setup.fluid, &setup.walls))
                    && run.simulation().fluid().is_some();
                attach(run, setup, continues)?;
                state.window = run.simulation().fluid_observables();
                state.every = match f.every {
                    Some(e) => e,
                    None => {
                        let [lo, hi] = path.feed_region;
                        let length = hi[path.flow_axis] - lo[path.flow_axis];
                        let crossing = 0.5 * length
                            / self
                                .max_speed(path, run.simulation().water().viscosity)?
                                .max(1e-12);
                        let dt = run.simulation().config().dt;
                        let every = match run.config().fluid.as_ref().map(|s| s.coupling.every) {
                            Some(n) if n > 0 => n,
                            _ => automatic_interval(&base.fluid, dt),
                        };
                        (every as f64 * dt).max(crossing.min(RECORD_EVERY))
                    }
                };
                if f.prefill
                    && f.feed_fraction > 0.0
                    && let Some([lo, hi]) = path.prefill_region
                {
                    run.simulation_mut().insert_random(
                        state.species,
                        Vec3::from(lo),
                        Vec3::from(hi),
                        InsertionTarget::VolumeFraction(f.feed_fraction),
                        PREFILL_ATTEMPTS,
                    )?;
                }
            }
            Stage::Backwash(b) => {
                if b.keep_attached && !run.simulation().particles().is_empty() {
                    let attached = live_graph(run.simulation(), None, None)?.1.attached;
                    let ids = &run.simulation().particles().id;
                    let loose: Vec<u64> = ids
                        .iter()
                        .zip(&attached)
                        .filter(|&(_, &a)| !a)
                        .map(|(&i, _)| i)
                        .collect();
                    run.simulation_mut().delete_ids(&loose);
                }
                state.n0 = attached_count(run)?;
                let schedule = b.schedule.schedule("backwash.schedule", "m/s")?;
                let inlet = Boundary::VelocityInlet {
                    face: path.inlet_face(),
                    velocity: shifted(&schedule, t0, -1.0),
                };
                attach(run, with_inlet(base, inlet), false)?;
                state.window = run.simulation().fluid_observables();
                state.every = b.every;
            }
        }
        Ok(state)
    }

    /// The stage's bookkeeping at an interval: deletions, the feed; returns the record
    /// (the `protocol` table's row: column, unit, value).
    pub fn on_interval(
        &self,
        run: &mut Run,
        path: &FlowPath,
        state: &mut StageState,
    ) -> Result<Record> {
        let t = run.simulation().time() - state.t0;
        match self {
            Stage::Filtration(f) => {
                let removed = match path.outlet_region {
                    Some([lo, hi]) => run
                        .simulation_mut()
                        .delete_in(Vec3::from(lo), Vec3::from(hi)),
                    None => 0,
                };
                let window = window_row(run, state);
                let (inserted, shortfall) = f.feed(run, path, state, t, window[1].2)?;
                let attached = live_graph(run.simulation(), None, None)?.1.attached;
                let (lo, hi) = f.inlet_slab(run, path, state.species)?;
                let p = run.simulation().particles();
                let at_inlet =
                    p.x.iter()
                        .zip(&attached)
                        .filter(|&(x, &a)| a && (0..3).all(|k| x[k] >= lo[k] && x[k] <= hi[k]))
                        .count();
                let n_attached = attached.iter().filter(|&&a| a).count();
                let mut row = vec![
                    ("time", "s", run.simulation().time()),
                    ("inserted", "1", inserted as f64),
                    ("feed_shortfall", "1", shortfall as f64),
                    ("deposit_at_inlet", "1", at_inlet as f64),
                    ("removed", "1", removed as f64),
                    ("escaped", "1", escaped(run)),
                    ("n_particles", "1", p.len() as f64),
                    ("n_attached", "1", n_attached as f64),
                ];
                row.extend(window);
                let s = f.schedule()?.value(t);
                row.push(match f.drive {
                    Drive::Velocity(_) => ("velocity_setpoint", "m/s", s),
                    Drive::Pressure(_) => ("pressure_setpoint", "Pa", s),
                });
                Ok(row)
            }
            Stage::Backwash(b) => {
                let [lo, hi] = path.feed_region;
                let removed = run
                    .simulation_mut()
                    .delete_in(Vec3::from(lo), Vec3::from(hi));
                let n = attached_count(run)?;
                let efficiency = if state.n0 > 0 {
                    1.0 - n as f64 / state.n0 as f64
                } else {
                    f64::NAN
                };
                let u = b.schedule.schedule("backwash.schedule", "m/s")?.value(t);
                let mut row = vec![
                    ("time", "s", run.simulation().time()),
                    ("velocity_setpoint", "m/s", u),
                    ("removed", "1", removed as f64),
                    ("escaped", "1", escaped(run)),
                    (
                        "n_particles",
                        "1",
                        run.simulation().particles().len() as f64,
                    ),
                    ("n_attached", "1", n as f64),
                    ("backwash_efficiency", "1", efficiency),
                ];
                row.extend(window_row(run, state));
                Ok(row)
            }
        }
    }
}

impl Filtration {
    fn schedule(&self) -> Result<Schedule> {
        match &self.drive {
            Drive::Velocity(p) => p.schedule("filtration.velocity", "m/s"),
            Drive::Pressure(p) => p.schedule("filtration.pressure", "Pa"),
        }
    }

    fn species_index(&self, run: &Run) -> Result<usize> {
        let species = &run.simulation().config().species;
        match &self.species {
            None => Ok(0),
            Some(name) => species.iter().position(|s| &s.name == name).ok_or_else(|| {
                let names: Vec<&str> = species.iter().map(|s| s.name.as_str()).collect();
                invalid(
                    "filtration.species",
                    format!("{name:?} is not a species of the run ({names:?})"),
                )
            }),
        }
    }

    /// The box the feed enters through: the feed region's [`FEED_SLAB_DIAMETERS`]
    /// particle diameters next to the inlet face (all of it when thinner).
    pub fn inlet_slab(&self, run: &Run, path: &FlowPath, species: usize) -> Result<(Vec3, Vec3)> {
        let [lo, hi] = path.feed_region;
        let (mut lo, mut hi) = (Vec3::from(lo), Vec3::from(hi));
        let k = path.flow_axis;
        let a = run.simulation().species(species)?.radius();
        let h = (FEED_SLAB_DIAMETERS * 2.0 * a).min(hi[k] - lo[k]);
        if path.flow_sign > 0 {
            hi[k] = lo[k] + h;
        } else {
            lo[k] = hi[k] - h;
        }
        Ok((lo, hi))
    }

    /// Delivers the feed of the stage times (`fed_until`, `t`] s: φ·A·∫u dt of particle
    /// volume into the inlet slab (`mean_u` m/s: the interval's mean superficial velocity
    /// under a pressure). Returns the particles that entered and those that did not fit.
    fn feed(
        &self,
        run: &mut Run,
        path: &FlowPath,
        state: &mut StageState,
        t: f64,
        mean_u: f64,
    ) -> Result<(usize, usize)> {
        let t_a = state.fed_until;
        state.fed_until = t;
        if self.feed_fraction <= 0.0 || t <= t_a {
            return Ok((0, 0));
        }
        let travel = match &self.drive {
            Drive::Velocity(_) => self.schedule()?.integral(t_a, t),
            Drive::Pressure(_) => (if mean_u.is_finite() { mean_u } else { 0.0 }) * (t - t_a),
        };
        let a = run.simulation().species(state.species)?.radius();
        let domain = &run.simulation().config().domain;
        let area: f64 = (0..3)
            .filter(|&k| k != path.flow_axis)
            .map(|k| domain.hi[k] - domain.lo[k])
            .product();
        let volume = self.feed_fraction * travel.max(0.0) * area;
        state.owed += volume / (4.0 / 3.0 * std::f64::consts::PI * a.powi(3));
        let count = state.owed.trunc() as usize;
        if count == 0 {
            return Ok((0, 0));
        }
        state.owed -= count as f64;
        let (lo, hi) = self.inlet_slab(run, path, state.species)?;
        let along = Some(path.along());
        let sim = run.simulation_mut();
        let placed = match sim.insert_into_flow(
            state.species,
            lo,
            hi,
            InsertionTarget::Count(count),
            FEED_ATTEMPTS,
            along,
        ) {
            Ok(ids) => ids.len(),
            Err(e) if too_full(&e) => {
                // all or nothing failed: place what fits, one at a time
                let mut placed = 0;
                while placed < count {
                    match sim.insert_into_flow(
                        state.species,
                        lo,
                        hi,
                        InsertionTarget::Count(1),
                        FEED_ATTEMPTS,
                        along,
                    ) {
                        Ok(_) => placed += 1,
                        Err(e) if too_full(&e) => break,
                        Err(e) => return Err(e),
                    }
                }
                // the caller warns once, when this first turns true
                state.warned_full = true;
                placed
            }
            Err(e) => return Err(e),
        };
        Ok((placed, count - placed))
    }
}

/// Whether an insertion failed because the region is too full.
fn too_full(e: &Error) -> bool {
    e.to_string().contains("region too full")
}

/// The schedule in simulation time from `t0`, values times `scale`.
fn shifted(s: &Schedule, t0: f64, scale: f64) -> Schedule {
    Schedule {
        times: s.times.iter().map(|t| t0 + t).collect(),
        values: s.values.iter().map(|v| scale * v).collect(),
    }
}

/// `base` with its inlet replaced by `inlet`.
fn with_inlet(base: &FluidSetup, inlet: Boundary) -> FluidSetup {
    let mut setup = base.clone();
    setup.fluid.boundaries.retain(|b| !b.is_inlet());
    setup.fluid.boundaries.insert(0, inlet);
    setup
}

/// Couples the fluid of `setup`: continuing the coupled fluid's state, or from the
/// steady solve of its boundary conditions.
fn attach(run: &mut Run, setup: FluidSetup, keep_state: bool) -> Result<()> {
    let mut solver = setup.solver()?;
    if !keep_state {
        solver.solve_steady(STEADY_TOL, STEADY_ITERATIONS)?;
    }
    run.attach_fluid(solver, setup, keep_state)
}

fn attached_count(run: &Run) -> Result<u64> {
    if run.simulation().particles().is_empty() {
        return Ok(0);
    }
    Ok(live_graph(run.simulation(), None, None)?
        .1
        .attached
        .iter()
        .filter(|&&a| a)
        .count() as u64)
}

fn escaped(run: &Run) -> f64 {
    run.simulation().escaped().iter().sum::<u64>() as f64
}

/// The window's means of the pressure drop and superficial velocity over the fluid
/// steps since its start (NaN with none), the current pressure drop and mean voidage;
/// the window restarts here.
fn window_row(run: &Run, state: &mut StageState) -> Record {
    let now = run.simulation().fluid_observables();
    let prev = state.window;
    let (steps0, dp0, u0) = prev.map_or((0, 0.0, 0.0), |p| {
        (p.steps, p.pressure_drop_sum, p.superficial_velocity_sum)
    });
    let (mut dp, mut u) = (f64::NAN, f64::NAN);
    if let Some(o) = now
        && o.steps > steps0
    {
        let n = (o.steps - steps0) as f64;
        dp = (o.pressure_drop_sum - dp0) / n;
        u = (o.superficial_velocity_sum - u0) / n;
    }
    state.window = now;
    vec![
        ("pressure_drop", "Pa", dp),
        ("superficial_velocity", "m/s", u),
        (
            "pressure_drop_now",
            "Pa",
            now.map_or(f64::NAN, |o| o.pressure_drop),
        ),
        (
            "mean_voidage",
            "1",
            now.map_or(f64::NAN, |o| o.mean_voidage),
        ),
    ]
}
