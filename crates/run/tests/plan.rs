//! A plan file run whole and run stopped mid-backwash then continued: the same end state
//! bit for bit (the Python protocols are compared in `tests/test_plan.py`).

use std::path::PathBuf;

use colloidem_run::{Changes, Existing, Outcome, Plan, Run, Stage, execute};

const PLAN: &str = include_str!("../examples/filtration_backwash.toml");

fn path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("colloidem-plan-{}-{name}.h5", std::process::id()))
}

/// The example's plan with the backwash's schedule compressed 3× (the suite runs in
/// release: a few seconds).
fn short_plan() -> Plan {
    let plan = Plan::from_toml(PLAN).unwrap();
    assert!(matches!(plan.stages[0], Stage::Filtration(_)));
    let text = plan.to_json().replace(
        "[[0.0,0.0],[0.0002,0.03],[0.0005,0.03],[0.0006,0.06]]",
        "[[0.0,0.0],[0.0001,0.03],[0.00015,0.03],[0.0002,0.06]]",
    );
    assert_ne!(
        text,
        plan.to_json(),
        "the backwash schedule is the example's"
    );
    Plan::from_json(&text).unwrap()
}

/// Stopped between the backwash's records and continued: the stage, its state and the
/// cadence come back from the checkpoint. (Checked to fail with the stage state's
/// attached count and window reset on resume: the last efficiency became NaN.)
#[test]
fn a_plan_stopped_mid_backwash_continues_bit_for_bit() {
    let mut plan = short_plan();
    plan.output.path = path("whole");
    assert_eq!(
        execute(&plan, Existing::Overwrite, f64::INFINITY).unwrap(),
        Outcome::Finished
    );
    let whole = Run::from_checkpoint(&plan.output.path, &Changes::default()).unwrap();

    plan.output.path = path("part");
    assert_eq!(
        execute(&plan, Existing::Overwrite, 9.05e-4).unwrap(),
        Outcome::Stopped
    );
    let refused = execute(&plan, Existing::Refuse, f64::INFINITY).unwrap_err();
    assert!(refused.to_string().contains("exists"), "{refused}");
    assert_eq!(
        execute(&plan, Existing::Resume, f64::INFINITY).unwrap(),
        Outcome::Finished
    );
    let part = Run::from_checkpoint(&plan.output.path, &Changes::default()).unwrap();
    assert!(!whole.simulation().particles().is_empty());
    assert_eq!(
        whole.simulation().checkpoint(),
        part.simulation().checkpoint()
    );
    // the records, row for row
    let rows = |p: &PathBuf| {
        let f = hdf5::File::open(p).unwrap();
        let t: Vec<f64> = f
            .dataset("protocol/backwash_efficiency")
            .unwrap()
            .read_raw()
            .unwrap();
        t
    };
    let (a, b) = (rows(&path("whole")), rows(&path("part")));
    assert!(!a.is_empty());
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    for name in ["whole", "part"] {
        let _ = std::fs::remove_file(path(name));
        let _ = std::fs::remove_file(path(name).with_extension("xdmf"));
    }
}

/// A bad plan names the field and the valid range.
#[test]
fn bad_plans_name_the_field() {
    let bad = PLAN.replace("feed_fraction = 0.1", "feed_fraction = 0.7");
    let e = Plan::from_toml(&bad).unwrap_err().to_string();
    assert!(
        e.contains("filtration.feed_fraction") && e.contains("0 to 0.5"),
        "{e}"
    );
    let bad = PLAN.replace("kind = \"backwash\"", "kind = \"rinse\"");
    let e = Plan::from_toml(&bad).unwrap_err().to_string();
    assert!(e.contains("stages"), "{e}");
    let e = Plan::from_toml("[config\n").unwrap_err().to_string();
    assert!(e.contains("plan"), "{e}");
}
