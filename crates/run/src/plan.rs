//! A whole run in one file (TOML or JSON): the simulation's configuration, the pore
//! structure's flow path, the fluid the stages couple, the output and the stages; and
//! [`execute`], which runs it, or continues it from its run file's checkpoint.
//!
//! The order at a stage's start: the stage begins (its fluid, its particles), the fluid
//! frame due is added, the start goes to the `protocol_stages` table, then the run
//! advances to the stage's end with the stage's hook every interval
//! ([`crate::advance`]). A checkpoint's session holds the stage running, whether it has
//! begun, its [`StageState`] and the cadence, so that a run continued from it (a
//! backwash stopped mid-schedule on one machine and resumed on another) follows the
//! uninterrupted run bit for bit.

use std::path::{Path, PathBuf};

use colloidem_core::error::{Error, Result};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use colloidem_core::interactions::InteractionSpec;

use crate::advance::{Driver, advance};
use crate::cadence::Cadence;
use crate::config::{FluidSetup, RunConfig, parse};
use crate::run::{Changes, Run};
use crate::stage::{FlowPath, Stage, StageState};

/// The run file and the intervals of its frames, checkpoints and fluid frames.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputPlan {
    /// The run file (HDF5; relative paths are taken from the current directory).
    pub path: PathBuf,
    /// Interval of the frames, s.
    pub every: f64,
    /// Interval of the checkpoints, s (None: only at the start, the stage edges and the end).
    #[serde(default)]
    pub checkpoint_every: Option<f64>,
    /// Interval of the fluid frames, s (None: none).
    #[serde(default)]
    pub fluid_every: Option<f64>,
}

/// A run that starts from a saved state: the checkpoint of a run file (its particles,
/// contact histories and configuration), e.g. a clog to backwash.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// The run file whose `/checkpoint` the run starts from.
    pub checkpoint: PathBuf,
    /// Colloid forces replacing the stored ones (e.g. adhesion scaled for a backwash
    /// variant; absent: the stored ones).
    #[serde(default)]
    pub interactions: Option<InteractionSpec>,
    /// No colloid forces from the start on (contact only).
    #[serde(default)]
    pub contact_only: bool,
    /// Time step replacing the stored one, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Inertia scale replacing the stored one (`SimulationConfig::inertia_scale`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_scale: Option<f64>,
}

impl Start {
    /// What `Run::from_checkpoint` changes of the stored configuration.
    fn changes(&self) -> Result<Changes> {
        let interactions = match (&self.interactions, self.contact_only) {
            (Some(_), true) => {
                return Err(Error::Invalid {
                    parameter: "start".into(),
                    reason: "give interactions or contact_only, not both".into(),
                });
            }
            (Some(spec), false) => Some(Some(spec.clone())),
            (None, true) => Some(None),
            (None, false) => None,
        };
        Ok(Changes {
            interactions,
            dt: self.dt,
            inertia_scale: self.inertia_scale,
        })
    }
}

/// A run's plan (see the module doc). `config` is the run file's `/config` form of the
/// simulation (medium, species, walls, domain, forces, step, seed, events); a run from a
/// saved state takes its configuration from there instead (`start`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// The simulation's configuration (without a fluid: the stages couple theirs); absent
    /// when the run starts from a saved state.
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub config: Value,
    /// The saved state the run starts from (absent: from `config`, with no particles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<Start>,
    /// Where the feed enters and leaves.
    pub geometry: FlowPath,
    /// The fluid every stage couples, its inlet replaced by the stage's.
    pub fluid: FluidSetup,
    /// The run file.
    pub output: OutputPlan,
    /// The stages, in order.
    pub stages: Vec<Stage>,
    /// What the run file stores under `/run` besides the plan (a JSON object, e.g. the
    /// builder's full geometry for Python's readers).
    #[serde(default, skip_serializing_if = "Value::is_null")]
    pub info: Value,
}

impl Plan {
    /// Reads a plan from a `.toml` or `.json` file; an error names the file and the field.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Invalid {
            parameter: path.display().to_string(),
            reason: format!("cannot read the plan: {e}"),
        })?;
        if path.extension().is_some_and(|e| e == "toml") {
            Self::from_toml(&text)
        } else {
            Self::from_json(&text)
        }
    }

    /// Parses the JSON form and checks it.
    pub fn from_json(text: &str) -> Result<Self> {
        let plan: Self = parse("plan", text)?;
        plan.validate()?;
        Ok(plan)
    }

    /// Parses the TOML form (the same fields; TOML has no null: leave an absent value out).
    pub fn from_toml(text: &str) -> Result<Self> {
        let value: toml::Value = toml::from_str(text).map_err(|e| Error::Invalid {
            parameter: "plan".into(),
            reason: e.to_string(),
        })?;
        // (a TOML value is always representable as JSON)
        let json = serde_json::to_string(&value).unwrap_or_default();
        Self::from_json(&json)
    }

    /// The TOML form (a value absent in TOML where JSON has null).
    pub fn to_toml(&self) -> Result<String> {
        let mut value = serde_json::to_value(self).unwrap_or_default();
        drop_nulls(&mut value);
        toml::to_string(&value).map_err(|e| Error::Invalid {
            parameter: "plan".into(),
            reason: e.to_string(),
        })
    }

    /// The JSON form.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// The run's configuration: the simulation's with the plan's fluid (coupled by the
    /// first stage; a fluid in `config` is refused, the plan has one).
    pub fn run_config(&self) -> Result<RunConfig> {
        if self.config.is_null() {
            return Err(Error::Invalid {
                parameter: "plan.config".into(),
                reason:
                    "a plan needs the simulation's configuration, or a start from a saved state"
                        .into(),
            });
        }
        if self.config.get("fluid").is_some_and(|f| !f.is_null()) {
            return Err(Error::Invalid {
                parameter: "plan.config.fluid".into(),
                reason: "give the fluid once, as the plan's [fluid]".into(),
            });
        }
        RunConfig::from_json(&self.config.to_string())
    }

    /// Checks the flow path, the stages and the output's intervals.
    pub fn validate(&self) -> Result<()> {
        self.geometry.validate()?;
        if self.stages.is_empty() {
            return Err(Error::Invalid {
                parameter: "plan.stages".into(),
                reason: "a plan needs at least one stage".into(),
            });
        }
        for s in &self.stages {
            s.validate()?;
        }
        let o = &self.output;
        for (name, v) in [
            ("output.every", Some(o.every)),
            ("output.checkpoint_every", o.checkpoint_every),
            ("output.fluid_every", o.fluid_every),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                return Err(Error::Invalid {
                    parameter: name.into(),
                    reason: format!("{v:e} s is out of range: valid is > 0 s"),
                });
            }
        }
        match &self.start {
            None => self.run_config().map(|_| ()),
            Some(start) if self.config.is_null() => start.changes().map(|_| ()),
            Some(_) => Err(Error::Invalid {
                parameter: "plan.config".into(),
                reason:
                    "a run from a saved state takes its configuration from there: leave config out"
                        .into(),
            }),
        }
    }
}

/// JSON nulls removed from objects (TOML has none), recursively.
fn drop_nulls(v: &mut Value) {
    match v {
        Value::Object(map) => {
            map.retain(|_, x| !x.is_null());
            map.values_mut().for_each(drop_nulls);
        }
        Value::Array(items) => items.iter_mut().for_each(drop_nulls),
        _ => {}
    }
}

/// What a checkpoint of a planned run records beyond the simulation's state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Session {
    /// The plan's JSON form: a resumed run must be given the same plan.
    pub plan: Value,
    /// The stage running, or next to begin.
    pub stage: usize,
    /// Whether it has begun.
    pub begun: bool,
    /// Whether the whole plan is done.
    pub finished: bool,
    /// The running stage's state.
    pub state: Option<StageState>,
    /// When frames, checkpoints and the hook are next due.
    pub cadence: Cadence,
}

/// How [`execute`] treats an existing run file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse to touch it.
    Refuse,
    /// Continue its run from its checkpoint (a finished run: nothing to do).
    Resume,
    /// Replace it.
    Overwrite,
}

/// How a call of [`execute`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Every stage is done.
    Finished,
    /// Stopped at `stop_at` with a checkpoint: continue with [`Existing::Resume`].
    Stopped,
}

/// What a caller of [`execute_observed`] hears of a planned run as it goes (default:
/// nothing), e.g. to log it.
pub trait Observer {
    /// The run starts (`resumed`: from its run file's checkpoint) at `time` s.
    fn started(&mut self, _time: f64, _particles: usize, _resumed: bool) {}
    /// Stage `index` (`kind`) begins at `time` s.
    fn stage_begins(&mut self, _index: usize, _kind: &str, _time: f64) {}
    /// A checkpoint was written at `time` s, step `step`.
    fn checkpoint(&mut self, _time: f64, _step: u64) {}
}

/// An [`Observer`] that hears nothing.
pub struct Silent;
impl Observer for Silent {}

struct StageDriver<'a> {
    stage: &'a Stage,
    path: &'a FlowPath,
    session: Session,
    observer: &'a mut dyn Observer,
}

impl Driver for StageDriver<'_> {
    fn on_interval(&mut self, run: &mut Run) -> Result<()> {
        let state = self.session.state.as_mut().ok_or_else(|| Error::Invalid {
            parameter: "session".into(),
            reason: "a stage's hook ran before it began".into(),
        })?;
        let was_full = state.warned_full;
        let record = self.stage.on_interval(run, self.path, state)?;
        if state.warned_full && !was_full {
            eprintln!(
                "warning: filtration: the feed does not fit into the inlet slab at t = {:.6e} s (the deposit \
                 has reached the inlet, or the feed is too dense for the slab): the records' feed_shortfall \
                 and deposit_at_inlet say how much",
                run.simulation().time()
            );
        }
        run.writer()?.append_row("protocol", &record)
    }

    fn session(&mut self, run: &Run) -> Result<String> {
        self.session.cadence = run.cadence.clone();
        let sim = run.simulation();
        self.observer.checkpoint(sim.time(), sim.steps());
        Ok(serde_json::to_string(&self.session).unwrap_or_default())
    }
}

/// Runs `plan` (stopping at the simulated time `stop_at`, s, with a checkpoint), or
/// continues it from its run file ([`Existing::Resume`]).
pub fn execute(plan: &Plan, existing: Existing, stop_at: f64) -> Result<Outcome> {
    execute_observed(plan, existing, stop_at, &mut Silent)
}

/// [`execute`], telling `observer` of the start, each stage and each checkpoint.
pub fn execute_observed(
    plan: &Plan,
    existing: Existing,
    stop_at: f64,
    observer: &mut dyn Observer,
) -> Result<Outcome> {
    let path = plan.output.path.as_path();
    // (nulls dropped: the TOML and JSON forms of one plan are the same plan)
    let mut plan_json: Value = serde_json::to_value(plan).unwrap_or_default();
    drop_nulls(&mut plan_json);
    let (mut run, session) = if path.exists() && existing == Existing::Resume {
        resume(plan, &plan_json)?
    } else {
        if path.exists() && existing == Existing::Refuse {
            return Err(Error::Invalid {
                parameter: "output.path".into(),
                reason: format!("{} exists: resume its run, or overwrite it", path.display()),
            });
        }
        if path.exists() {
            std::fs::remove_file(path).map_err(|e| Error::Invalid {
                parameter: "output.path".into(),
                reason: format!("cannot replace {}: {e}", path.display()),
            })?;
        }
        start(plan, plan_json)?
    };
    let resumed = session.stage > 0 || session.begun || session.finished;
    let sim = run.simulation();
    observer.started(sim.time(), sim.particles().len(), resumed);
    let mut driver = StageDriver {
        stage: &plan.stages[0],
        path: &plan.geometry,
        session,
        observer,
    };
    if driver.session.finished {
        run.close_output();
        return Ok(Outcome::Finished);
    }
    for k in driver.session.stage..plan.stages.len() {
        let stage = &plan.stages[k];
        driver.stage = stage;
        driver.session.stage = k;
        if !driver.session.begun {
            let state = stage.begin(&mut run, &plan.geometry, &plan.fluid)?;
            driver
                .observer
                .stage_begins(k, stage.kind(), run.simulation().time());
            run.write_fluid_if_due()?;
            let time = run.simulation().time();
            run.writer()?
                .append_row("protocol_stages", &[("start", "s", time)])?;
            run.cadence.next_hook = time + state.every;
            driver.session.state = Some(state);
            driver.session.begun = true;
        }
        let state = driver
            .session
            .state
            .as_ref()
            .map(|s| (s.t0, s.every))
            .unwrap_or_default();
        let end = state.0 + stage.duration()?;
        if advance(&mut run, end, stop_at, Some(state.1), &mut driver)? {
            close(&mut run, &mut driver)?;
            return Ok(Outcome::Stopped);
        }
        driver.session.begun = false;
        driver.session.state = None;
    }
    driver.session.stage = plan.stages.len();
    driver.session.finished = true;
    close(&mut run, &mut driver)?;
    Ok(Outcome::Finished)
}

fn start(plan: &Plan, plan_json: Value) -> Result<(Run, Session)> {
    let mut run = match &plan.start {
        None => Run::new(plan.run_config()?)?,
        Some(s) => Run::from_checkpoint(&s.checkpoint, &s.changes()?)?,
    };
    let o = &plan.output;
    let time = run.simulation().time();
    run.cadence = Cadence {
        frame_every: Some(o.every),
        checkpoint_every: o.checkpoint_every,
        fluid_every: o.fluid_every,
        next_fluid: if o.fluid_every.is_some() {
            time
        } else {
            f64::INFINITY
        },
        ..Cadence::default()
    };
    let session = Session {
        plan: plan_json,
        stage: 0,
        begun: false,
        finished: false,
        state: None,
        cadence: run.cadence.clone(),
    };
    run.open_output(&o.path, Some(&run_text(plan, &session.plan)))?;
    run.write_frames()?;
    run.cadence.next_frame = time + o.every;
    if let Some(every) = o.checkpoint_every {
        run.cadence.next_ckpt = time + every;
    }
    let mut s = session;
    s.cadence = run.cadence.clone();
    run.write_checkpoint(Some(&serde_json::to_string(&s).unwrap_or_default()))?;
    Ok((run, s))
}

/// The run file's `/run`: the plan's `info` with the plan under `"plan"`.
fn run_text(plan: &Plan, plan_json: &Value) -> String {
    let mut info = match &plan.info {
        Value::Object(m) => m.clone(),
        _ => serde_json::Map::new(),
    };
    info.insert("plan".into(), plan_json.clone());
    Value::Object(info).to_string()
}

fn resume(plan: &Plan, plan_json: &Value) -> Result<(Run, Session)> {
    let path = plan.output.path.as_path();
    let mut run = Run::from_checkpoint(path, &Changes::default())?;
    let text = run.reopen_output(path, None)?.unwrap_or_default();
    let session: Session = parse("the run file's session", &text).map_err(|_| Error::Invalid {
        parameter: "output.path".into(),
        reason: format!(
            "{} was not written by a plan (its checkpoint has no plan's session)",
            path.display()
        ),
    })?;
    if &session.plan != plan_json {
        return Err(Error::Invalid {
            parameter: "plan".into(),
            reason: format!(
                "{} was written by a different plan: give the same plan to continue it",
                path.display()
            ),
        });
    }
    run.cadence = session.cadence.clone();
    Ok((run, session))
}

/// The last frame (unless this step has one) and checkpoint; the file is closed.
fn close(run: &mut Run, driver: &mut StageDriver<'_>) -> Result<()> {
    if run.cadence.last_frame != run.simulation().steps() as i64 {
        run.write_frames()?;
    }
    let session = driver.session(run)?;
    run.write_checkpoint(Some(&session))?;
    run.close_output();
    Ok(())
}
