//! A run advanced to a time with its periodic operations, as a sequence of actions the
//! caller carries out ([`Advance::next`]): the run writes its own frames and fluid frames;
//! the caller runs the protocol's hook, the steps (so that it can release a lock or check
//! for an interrupt between chunks), the checkpoints (with its session text) and any
//! progress display. The order at each visit of a time: the hook due, the frame due,
//! then — unless `until` is reached — steps to the next due time, the checkpoint due and
//! the stop. A checkpoint thus holds the state of a step just done, before the hook's
//! insertions and deletions and the frame of the same time; a resumed run does those
//! first, as the uninterrupted run does. A step has at most one frame: when a stop wrote
//! one at a time a frame is due (a stop at a frame time), the resumed run keeps it.

use colloidem_core::error::Result;

use crate::cadence::{Cadence, due};
use crate::run::Run;

/// What the caller does before calling [`Advance::next`] again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    /// Run the protocol's interval hook.
    Hook,
    /// Advance the simulation this many steps.
    Steps(u64),
    /// Write a checkpoint ([`Run::write_checkpoint`] with the session text).
    Checkpoint,
    /// A chunk of steps is done (e.g. show progress).
    Progress,
    /// `until` is reached: the advance is over.
    Reached,
    /// `stop_at` is reached (after the checkpoint due then): the advance stops here.
    Stopped,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Hook,
    HookDone,
    Frame,
    Until,
    Steps,
    Checkpoint,
    Stop,
    Progress,
}

/// An advance of a run to `until` (s), stopping at `stop_at` (s), with a hook every
/// `hook_every` (s, None: none).
#[derive(Clone, Debug)]
pub struct Advance {
    until: f64,
    stop_at: f64,
    hook_every: Option<f64>,
    phase: Phase,
}

impl Advance {
    /// Starts the advance; without a hook, none is due.
    pub fn new(run: &mut Run, until: f64, stop_at: f64, hook_every: Option<f64>) -> Self {
        if hook_every.is_none() {
            run.cadence.next_hook = f64::INFINITY;
        }
        Self {
            until,
            stop_at,
            hook_every,
            phase: Phase::Hook,
        }
    }

    /// The next action; the run's frames (and fluid frames) due are written here.
    pub fn next(&mut self, run: &mut Run) -> Result<Action> {
        let dt = run.simulation().config().dt;
        loop {
            let time = run.simulation().time();
            let output = run.has_output();
            let c = &mut run.cadence;
            match self.phase {
                Phase::Hook => {
                    if self.hook_every.is_some() && due(time, c.next_hook, dt) {
                        self.phase = Phase::HookDone;
                        return Ok(Action::Hook);
                    }
                    self.phase = Phase::Frame;
                }
                Phase::HookDone => {
                    c.next_hook += self.hook_every.unwrap_or(f64::INFINITY);
                    self.phase = Phase::Frame;
                }
                Phase::Frame => {
                    if let Some(every) = c.frame_every
                        && output
                        && due(time, c.next_frame, dt)
                    {
                        // a step has one frame: the one a stop wrote here stands for it
                        if c.last_frame != run.simulation().steps() as i64 {
                            run.write_frames()?;
                        }
                        run.cadence.next_frame += every;
                    }
                    self.phase = Phase::Until;
                }
                Phase::Until => {
                    if due(time, self.until, dt) {
                        self.phase = Phase::Hook;
                        return Ok(Action::Reached);
                    }
                    self.phase = Phase::Steps;
                }
                Phase::Steps => {
                    let target = c.target(self.until, self.stop_at);
                    self.phase = Phase::Checkpoint;
                    return Ok(Action::Steps(Cadence::steps_to(time, target, dt)));
                }
                Phase::Checkpoint => {
                    self.phase = Phase::Stop;
                    if output && due(time, c.next_ckpt, dt) {
                        c.next_ckpt += c.checkpoint_every.unwrap_or(f64::INFINITY);
                        return Ok(Action::Checkpoint);
                    }
                }
                Phase::Stop => {
                    if due(time, self.stop_at, dt) {
                        return Ok(Action::Stopped);
                    }
                    self.phase = Phase::Progress;
                    return Ok(Action::Progress);
                }
                Phase::Progress => self.phase = Phase::Hook,
            }
        }
    }
}

/// What a Rust caller of [`advance`] supplies: the protocol's hook and the session text
/// of each checkpoint (defaults: no hook, an empty session).
pub trait Driver {
    /// The protocol's interval hook (insertions, deletions, its table rows).
    fn on_interval(&mut self, _run: &mut Run) -> Result<()> {
        Ok(())
    }
    /// The session text stored with a checkpoint: what a resumed run needs beyond the
    /// simulation's state (the cadence at least, [`Cadence`] serialises it).
    fn session(&mut self, run: &Run) -> Result<String> {
        Ok(serde_json::to_string(&run.cadence).unwrap_or_default())
    }
}

/// Advances `run` to `until` (s) with `driver`, stopping at `stop_at` (s): true when
/// stopped there. Steps run with the simulation's own thread pool.
pub fn advance(
    run: &mut Run,
    until: f64,
    stop_at: f64,
    hook_every: Option<f64>,
    driver: &mut dyn Driver,
) -> Result<bool> {
    let mut advance = Advance::new(run, until, stop_at, hook_every);
    loop {
        match advance.next(run)? {
            Action::Hook => driver.on_interval(run)?,
            Action::Steps(n) => run.simulation_mut().step(n)?,
            Action::Checkpoint => {
                let session = driver.session(run)?;
                run.write_checkpoint(Some(&session))?;
            }
            Action::Progress => {}
            Action::Reached => return Ok(false),
            Action::Stopped => return Ok(true),
        }
    }
}
