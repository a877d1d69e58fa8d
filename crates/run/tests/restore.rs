//! A coupled run's configuration as the Python builders write it, and the run restored
//! from its own run file in Rust (before the run crate, only the Python binding could
//! rebuild a coupled run's fluid).

use std::path::PathBuf;

use colloidem_core::Vec3;
use colloidem_core::simulation::InsertionTarget;
use colloidem_run::{Changes, Run, RunConfig};
use serde_json::Value;

/// A filtration cell with a velocity inlet whose schedule reverses, a pressure outlet,
/// xDLVO forces and the event log (written by `colloidem.Simulation(..., fluid=...)`).
const CONFIG: &str = include_str!("data/coupled.json");

fn path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("colloidem-run-{}-{name}.h5", std::process::id()))
}

/// The configuration Python wrote parses into the typed form, and the typed form's JSON
/// is the same value: nothing is lost or added on the way through Rust.
#[test]
fn the_python_configuration_round_trips() {
    let config = RunConfig::from_json(CONFIG).unwrap();
    assert!(config.fluid.is_some());
    let written: Value = serde_json::from_str(CONFIG).unwrap();
    let again: Value = serde_json::from_str(&config.to_json()).unwrap();
    assert_eq!(written, again);
    // and an error names the field it is about
    let bad = CONFIG.replacen("\"cells\": [\n     8", "\"cells\": [\n     -8", 1);
    assert_ne!(bad, CONFIG);
    let message = RunConfig::from_json(&bad).unwrap_err().to_string();
    assert!(message.contains("fluid: fluid.grid.cells[0]"), "{message}");
}

/// A coupled run checkpointed to its file and restored from it continues the
/// uninterrupted run bit for bit: particles, contact histories, fluid state and events.
/// (Checked to fail when the restore drops the stored fluid state: the fluid then starts
/// at rest and the trajectories part.)
#[test]
fn a_coupled_run_restored_from_its_file_continues_bit_for_bit() {
    let mut run = Run::new(RunConfig::from_json(CONFIG).unwrap()).unwrap();
    let sim = run.simulation_mut();
    let (lo, hi) = (Vec3::new(4e-6, 0.0, 0.0), Vec3::new(36e-6, 20e-6, 20e-6));
    sim.insert_random(0, lo, hi, InsertionTarget::Count(8), 100_000)
        .unwrap();
    sim.step(300).unwrap();
    let p = path("restore");
    let _ = std::fs::remove_file(&p);
    run.open_output(&p, None).unwrap();
    run.write_frame().unwrap();
    run.write_checkpoint(Some("{\"stage\": 1}")).unwrap();
    run.simulation_mut().step(500).unwrap();
    run.close_output();

    let mut back = Run::from_checkpoint(&p, &Changes::default()).unwrap();
    assert!(back.simulation().fluid().is_some());
    back.simulation_mut().step(500).unwrap();
    assert_eq!(
        back.simulation().checkpoint(),
        run.simulation().checkpoint()
    );
    assert_eq!(back.config().to_json(), run.config().to_json());
    let _ = std::fs::remove_file(&p);
    let _ = std::fs::remove_file(p.with_extension("xdmf"));
}

/// One medium: a fluid whose viscosity is not the DEM medium's is refused, naming both.
#[test]
fn a_fluid_of_another_medium_is_refused() {
    let mut config = RunConfig::from_json(CONFIG).unwrap();
    config.fluid.as_mut().unwrap().fluid.viscosity *= 0.35;
    let message = Run::new(config).err().unwrap().to_string();
    assert!(
        message.contains("viscosity") && message.contains("one medium per run"),
        "{message}"
    );
}

/// The fluid step that follows the inlet (`FollowInlet`): the run's inlet at 0.1 mm/s to
/// 1 µs, ramped to 2 mm/s at 1.2 µs; DEM step 2 ns, an exchange due every 20 (40 ns),
/// cfl 1e-4 of the 5 µm cells (0.5 nm), steps of at most 0.42 µs. Hand-checked: at 0.1 mm/s
/// the cap binds (10 intervals, exchanges at steps 0 and 200); from step 400 the ramp
/// ahead allows 8 (U = 1.24 mm/s at the step's end, 0.40 nm; 9 would cross 0.58 nm);
/// from step 560 at 2 mm/s, 6 (0.48 nm; 7: 0.56 nm): exchanges at 680, 800 and 920. So
/// 7 fluid steps in 1000 DEM steps, against 50 without. A run stopped inside a skipped
/// stretch (step 600) and restored from its file continues bit for bit (seen failing with
/// the skip count left out of the checkpoint: 8 fluid steps instead of 7).
#[test]
fn the_fluid_step_follows_the_inlet_and_restores() {
    use colloidem_fluid::coupling::FollowInlet;
    use colloidem_fluid::solver::{Boundary, Schedule};
    let mut config = RunConfig::from_json(CONFIG).unwrap();
    let setup = config.fluid.as_mut().unwrap();
    for b in &mut setup.fluid.boundaries {
        if let Boundary::VelocityInlet { velocity, .. } = b {
            *velocity = Schedule::new(vec![0.0, 1e-6, 1.2e-6], vec![1e-4, 1e-4, 2e-3]).unwrap();
        }
    }
    let fixed = config.clone();
    config.fluid.as_mut().unwrap().coupling.follow_inlet = Some(FollowInlet {
        cfl: 1e-4,
        max_interval: 4.2e-7,
    });
    let start = |config: RunConfig| {
        let mut run = Run::new(config).unwrap();
        let sim = run.simulation_mut();
        let (lo, hi) = (Vec3::new(4e-6, 0.0, 0.0), Vec3::new(36e-6, 20e-6, 20e-6));
        sim.insert_random(0, lo, hi, InsertionTarget::Count(8), 100_000)
            .unwrap();
        run
    };
    let steps = |run: &Run| {
        run.simulation()
            .fluid()
            .unwrap()
            .observables()
            .unwrap()
            .steps
    };
    let mut plain = start(fixed);
    plain.simulation_mut().step(1000).unwrap();
    assert_eq!(steps(&plain), 50);
    let mut whole = start(config.clone());
    whole.simulation_mut().step(1000).unwrap();
    assert_eq!(steps(&whole), 7);

    let mut part = start(config);
    part.simulation_mut().step(600).unwrap();
    let p = path("follow");
    let _ = std::fs::remove_file(&p);
    part.open_output(&p, None).unwrap();
    part.write_checkpoint(None).unwrap();
    part.close_output();
    let mut back = Run::from_checkpoint(&p, &Changes::default()).unwrap();
    back.simulation_mut().step(400).unwrap();
    assert_eq!(steps(&back), 7);
    assert_eq!(
        back.simulation().checkpoint(),
        whole.simulation().checkpoint()
    );
    let _ = std::fs::remove_file(&p);
    let _ = std::fs::remove_file(p.with_extension("xdmf"));
}
