//! A run advanced with its cadence from Rust: frames at their times, a hook that changes
//! the particles, checkpoints; stopped half-way and continued from its file, it ends in
//! the state and with the frames of the uninterrupted run.

use std::path::{Path, PathBuf};

use colloidem_core::Vec3;
use colloidem_core::error::Result;
use colloidem_core::simulation::InsertionTarget;
use colloidem_run::{Cadence, Changes, Driver, Run, RunConfig, advance};

const CONFIG: &str = include_str!("data/coupled.json");
const FRAME: f64 = 1e-7;
const CHECKPOINT: f64 = 3e-7;
const HOOK: f64 = 2e-7;
const END: f64 = 1e-6;

fn path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("colloidem-adv-{}-{name}.h5", std::process::id()))
}

/// A feed-like hook: two particles inserted near the inlet at each interval.
struct Feed;

impl Driver for Feed {
    fn on_interval(&mut self, run: &mut Run) -> Result<()> {
        let (lo, hi) = (Vec3::new(3e-6, 0.0, 0.0), Vec3::new(12e-6, 20e-6, 20e-6));
        run.simulation_mut()
            .insert_random(0, lo, hi, InsertionTarget::Count(2), 100_000)?;
        Ok(())
    }
}

/// A run with output opened at t = 0: the first frame and checkpoint written.
fn started(p: &Path) -> Run {
    let _ = std::fs::remove_file(p);
    let mut run = Run::new(RunConfig::from_json(CONFIG).unwrap()).unwrap();
    run.cadence = Cadence {
        frame_every: Some(FRAME),
        checkpoint_every: Some(CHECKPOINT),
        next_frame: FRAME,
        next_ckpt: CHECKPOINT,
        next_hook: 0.0,
        last_frame: 0,
        ..Cadence::default()
    };
    run.open_output(p, None).unwrap();
    run.write_frame().unwrap();
    let session = serde_json::to_string(&run.cadence).unwrap();
    run.write_checkpoint(Some(&session)).unwrap();
    run
}

/// The frame times of a run file (its series has one row per frame).
fn frame_times(p: &Path) -> Vec<f64> {
    let f = hdf5::File::open(p).unwrap();
    f.dataset("series/time").unwrap().read_raw::<f64>().unwrap()
}

/// Uninterrupted, and stopped at 0.5 µs (a frame time; the stop writes its frame) then
/// continued from the file: the same final state bit for bit, frames every 0.1 µs from 0
/// to 1 µs in both, none twice. (Checked to fail with the cadence left out of the
/// session, and with the stop's frame written again on resuming: 12 frames.)
#[test]
fn stopped_and_continued_equals_uninterrupted() {
    let a = path("whole");
    let mut whole = started(&a);
    assert!(!advance(&mut whole, END, f64::INFINITY, Some(HOOK), &mut Feed).unwrap());
    let session = serde_json::to_string(&whole.cadence).unwrap();
    whole.write_checkpoint(Some(&session)).unwrap();
    whole.close_output();

    let b = path("split");
    let mut first = started(&b);
    assert!(advance(&mut first, END, 5e-7, Some(HOOK), &mut Feed).unwrap());
    // a stop writes the frame of its step (here a frame time: the resumed run keeps it)
    first.write_frames().unwrap();
    let session = serde_json::to_string(&first.cadence).unwrap();
    first.write_checkpoint(Some(&session)).unwrap();
    first.close_output();
    drop(first);

    let mut second = Run::from_checkpoint(&b, &Changes::default()).unwrap();
    let stored = second.reopen_output(&b, None).unwrap().unwrap();
    second.cadence = serde_json::from_str(&stored).unwrap();
    assert!(!advance(&mut second, END, f64::INFINITY, Some(HOOK), &mut Feed).unwrap());

    assert_eq!(
        second.simulation().checkpoint(),
        whole.simulation().checkpoint()
    );
    assert!(whole.simulation().particles().len() >= 10);
    let expected: Vec<f64> = (0..=10).map(|k| k as f64 * 1e-7).collect();
    for p in [&a, &b] {
        let t = frame_times(p);
        assert_eq!(t.len(), expected.len(), "{t:?}");
        for (x, y) in t.iter().zip(&expected) {
            assert!((x - y).abs() < 1e-12, "{t:?}");
        }
    }
    for p in [a, b] {
        let _ = std::fs::remove_file(&p);
        let _ = std::fs::remove_file(p.with_extension("xdmf"));
    }
}
