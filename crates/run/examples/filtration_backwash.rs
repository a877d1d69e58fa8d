//! A filtration then a stepped backwash from a plan file, in Rust: the whole run, then the
//! same plan stopped mid-backwash and continued from its run file; the two end states
//! agree bit for bit (and, `tests/test_plan.py`, with the same run made from Python).
//!
//! ```text
//! cargo run --release -p colloidem-run --example filtration_backwash -- [PLAN.toml] [OUT_DIR]
//! ```

use std::path::PathBuf;

use colloidem_run::{Changes, Existing, Outcome, Plan, Run, execute};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let plan_path: PathBuf = args.next().map_or_else(
        || {
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/examples/filtration_backwash.toml"
            )
            .into()
        },
        PathBuf::from,
    );
    let out: PathBuf = args.next().map_or_else(std::env::temp_dir, PathBuf::from);
    let mut plan = Plan::read(&plan_path)?;

    // the whole run
    plan.output.path = out.join("whole.h5");
    let start = std::time::Instant::now();
    assert_eq!(
        execute(&plan, Existing::Overwrite, f64::INFINITY)?,
        Outcome::Finished
    );
    println!(
        "{}: finished in {:.1} s",
        plan.output.path.display(),
        start.elapsed().as_secs_f64()
    );
    let whole = Run::from_checkpoint(&plan.output.path, &Changes::default())?;

    // stopped in the backwash (the filtration's end is the stages' first edge), continued
    let filtration = plan.stages[0].duration()?;
    let backwash = plan.stages[1].duration()?;
    let stop = filtration + 0.4 * backwash;
    plan.output.path = out.join("part.h5");
    assert_eq!(execute(&plan, Existing::Overwrite, stop)?, Outcome::Stopped);
    println!("{}: stopped at t = {stop:e} s", plan.output.path.display());
    assert_eq!(
        execute(&plan, Existing::Resume, f64::INFINITY)?,
        Outcome::Finished
    );
    let part = Run::from_checkpoint(&plan.output.path, &Changes::default())?;

    let (a, b) = (whole.simulation(), part.simulation());
    assert_eq!(
        a.checkpoint(),
        b.checkpoint(),
        "the continued run parted from the whole one"
    );
    println!(
        "continued from its checkpoint: the same end state bit for bit ({} particles at t = {:e} s, step {})",
        b.particles().len(),
        b.time(),
        b.steps()
    );
    Ok(())
}
