//! `colloidem-run PLAN [--resume | --overwrite] [--stop-at T]`: runs a plan file (TOML or
//! JSON: the simulation, the flow path, the fluid, the output and the stages), or
//! continues it from its run file's checkpoint.

use std::path::PathBuf;
use std::process::ExitCode;

use std::time::Instant;

use colloidem_run::{Existing, Observer, Outcome, Plan, execute_observed};

const USAGE: &str = "usage: colloidem-run PLAN.toml [--resume | --overwrite] [--stop-at SECONDS]\n\
  Runs the plan's stages into its output file; --resume continues the file's run from its\n\
  checkpoint, --overwrite replaces the file; --stop-at stops at that simulated time (s)\n\
  with a checkpoint.";

/// A line on stderr per event, with the wall time since the start.
struct Log(Instant);

impl Log {
    fn line(&self, text: String) {
        eprintln!("[{:>8.1} s] {text}", self.0.elapsed().as_secs_f64());
    }
}

impl Observer for Log {
    fn started(&mut self, time: f64, particles: usize, resumed: bool) {
        let how = if resumed { "resumed" } else { "started" };
        self.line(format!("{how} at t = {time:.6e} s, {particles} particles"));
    }
    fn stage_begins(&mut self, index: usize, kind: &str, time: f64) {
        self.line(format!("stage {index} ({kind}) begins at t = {time:.6e} s"));
    }
    fn checkpoint(&mut self, time: f64, step: u64) {
        self.line(format!("checkpoint at t = {time:.6e} s (step {step})"));
    }
}

fn main() -> ExitCode {
    match run(std::env::args().skip(1).collect()) {
        Ok(message) => {
            println!("{message}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("colloidem-run: {message}");
            ExitCode::from(2)
        }
    }
}

fn run(args: Vec<String>) -> Result<String, String> {
    let mut plan_path: Option<PathBuf> = None;
    let mut existing = Existing::Refuse;
    let mut stop_at = f64::INFINITY;
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => return Ok(USAGE.into()),
            "--resume" => existing = Existing::Resume,
            "--overwrite" => existing = Existing::Overwrite,
            "--stop-at" => {
                let v = it.next().ok_or("--stop-at needs a time in s")?;
                stop_at = v
                    .parse::<f64>()
                    .ok()
                    .filter(|t| *t > 0.0)
                    .ok_or(format!("--stop-at {v}: give a time > 0 s"))?;
            }
            _ if plan_path.is_none() && !a.starts_with('-') => plan_path = Some(a.into()),
            _ => return Err(format!("unknown argument {a:?}\n{USAGE}")),
        }
    }
    let plan_path = plan_path.ok_or(USAGE)?;
    let plan = Plan::read(&plan_path).map_err(|e| e.to_string())?;
    let out = plan.output.path.display().to_string();
    let mut log = Log(Instant::now());
    match execute_observed(&plan, existing, stop_at, &mut log).map_err(|e| e.to_string())? {
        Outcome::Finished => Ok(format!("{out}: finished")),
        Outcome::Stopped => Ok(format!(
            "{out}: stopped at the requested time; continue with --resume"
        )),
    }
}
