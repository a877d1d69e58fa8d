//! Round trips of the run file (particle and fluid frames, checkpoints with a fluid
//! state), the XDMF sidecar's items, the `unit` of every dataset, and re-opening a file
//! at its checkpoint.

use hdf5::Group;

use super::restart::NEXT_CHECKPOINT;
use super::*;
use crate::analysis::Clusters;
use crate::analysis::events::{Event, EventKind};
use crate::flow::FluidState;
use crate::forces::History;
use crate::io::Checkpoint;

fn path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("colloidem-run-{}-{name}.h5", std::process::id()))
}

/// A fluid state in the checkpoint comes back value for value; a fluid frame lands in
/// the last particle frame, transposed to x fastest, with its series and XDMF grid.
#[test]
fn fluid_checkpoint_and_frame_round_trip() {
    let p = path("fluid");
    let mut w = RunWriter::create(&p, "{}").unwrap();
    let mut fluid = FluidState::default();
    fluid.push("solver.p", vec![1.5, -2.0, 3.25]);
    fluid.push("coupling.eps", vec![0.9; 4]);
    let state = Checkpoint {
        time: 1.0,
        steps: 3,
        particles: ParticleSet::default(),
        histories: vec![],
        rng: "{}".into(),
        fluid: Some(fluid.clone()),
        events: None,
        forces_pending: true,
        escaped: [1, 0, 0, 0, 2, 0],
    };
    w.write_checkpoint(&state).unwrap();
    let (_, back) = read_checkpoint(&p).unwrap();
    assert!(back.forces_pending);
    assert_eq!(back.escaped, [1, 0, 0, 0, 2, 0]);
    let back = back.fluid.unwrap();
    assert_eq!(back.get("solver.p", 3).unwrap(), &[1.5, -2.0, 3.25]);
    assert_eq!(back.get("coupling.eps", 4).unwrap(), &[0.9; 4]);
    assert!(back.get("coupling.eps", 5).is_err());

    // a fluid frame needs a particle frame
    let (nx, ny, nz) = (2usize, 3usize, 4usize);
    let n = nx * ny * nz;
    let velocity: Vec<Vec3> = (0..n).map(|c| Vec3::new(c as f64, 0.0, -1.0)).collect();
    let pressure: Vec<f64> = (0..n).map(|c| c as f64).collect();
    let voidage = vec![0.5; n];
    let fields = FluidFields {
        lo: Vec3::zeros(),
        spacing: Vec3::new(1.0, 2.0, 3.0),
        cells: [nx, ny, nz],
        velocity: &velocity,
        pressure: &pressure,
        voidage: &voidage,
        pressure_drop: 7.0,
        superficial_velocity: 0.25,
    };
    assert!(w.write_fluid(0.0, 0, &fields).is_err());
    w.write_frame(0.0, 0, &ParticleSet::default(), &[]).unwrap();
    w.write_fluid(0.0, 0, &fields).unwrap();
    drop(w);
    let f = File::open(&p).unwrap();
    let g = f.group("frames/000000/fluid").unwrap();
    let pr = g.dataset("pressure").unwrap().read_dyn::<f64>().unwrap();
    assert_eq!(pr.shape(), &[nz, ny, nx]);
    // element (k, j, i) is cell (i, j, k) = (i·ny + j)·nz + k
    assert_eq!(pr[[3, 1, 1].as_slice()], ((ny + 1) * nz + 3) as f64);
    let dp: Vec<f64> = f
        .dataset("series/pressure_drop")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(dp, vec![7.0]);
    let xdmf = std::fs::read_to_string(p.with_extension("xdmf")).unwrap();
    assert!(xdmf.contains("Dimensions=\"5 4 3\""), "{xdmf}");
    let _ = std::fs::remove_file(&p);
    let _ = std::fs::remove_file(p.with_extension("xdmf"));
}

/// Three particles of two species, moving, with a contact count each.
fn three_particles() -> ParticleSet {
    let mut p = ParticleSet::default();
    for k in 0..3 {
        let x = Vec3::new(k as f64 * 1e-5, 0.0, 1e-5);
        p.push(
            (k % 2) as u16,
            x,
            Vec3::new(0.0, 0.0, -1e-3),
            Vec3::zeros(),
            2e-6,
            1e-14,
            1e-26,
        );
    }
    p
}

/// An HDF data item of an XDMF grid: field name, dataset path and dimensions.
type Item = (String, String, Vec<usize>);

/// The HDF data items of the XDMF text, per grid name.
fn xdmf_items(xdmf: &str) -> Vec<(String, Vec<Item>)> {
    let mut grids = Vec::new();
    for grid in xdmf.split("<Grid Name=\"").skip(1) {
        let name = grid[..grid.find('"').unwrap()].to_string();
        let mut items = Vec::new();
        for attr in grid.split("<DataItem ").skip(1) {
            let body = &attr[..attr.find("</DataItem>").unwrap_or(attr.len())];
            if !body.contains("Format=\"HDF\"") {
                continue;
            }
            let dims = body.split("Dimensions=\"").nth(1).unwrap();
            let dims: Vec<usize> = dims[..dims.find('"').unwrap()]
                .split(' ')
                .map(|d| d.parse().unwrap())
                .collect();
            let path = &body[body.find('>').unwrap() + 1..];
            let (_, dataset) = path.split_once(':').unwrap();
            let field = dataset.rsplit('/').next().unwrap().to_string();
            items.push((field, dataset.to_string(), dims));
        }
        grids.push((name, items));
    }
    grids
}

/// The XDMF lists every per-particle dataset of a frame, the clusters once written,
/// each with the dataset's shape; a frame without particles is a grid without data
/// items (what ParaView's readers accept); a re-opened file keeps the list.
#[test]
fn xdmf_lists_every_particle_dataset_and_empty_frames_have_none() {
    let p = path("xdmf-fields");
    let mut w = RunWriter::create(&p, "{}").unwrap();
    w.write_frame(0.0, 0, &ParticleSet::default(), &[]).unwrap();
    let ps = three_particles();
    w.write_frame(1e-3, 10, &ps, &[1, 0, 2]).unwrap();
    let clusters = Clusters {
        label: vec![0, 1, 0],
        sizes: vec![(0, 2), (1, 1)],
        attached: vec![true, false, true],
    };
    w.write_frame_clusters(&clusters).unwrap();
    w.write_frame(2e-3, 20, &ps, &[1, 0, 2]).unwrap();
    w.write_checkpoint(&empty_state(2e-3, 20)).unwrap();
    drop(w);
    let check = || {
        let xdmf = std::fs::read_to_string(p.with_extension("xdmf")).unwrap();
        let grids = xdmf_items(&xdmf);
        let names: Vec<&str> = grids.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["particles", "000000", "000001", "000002"], "{xdmf}");
        // the empty frame: no data item, an empty geometry
        assert!(grids[1].1.is_empty(), "{xdmf}");
        let empty = xdmf.split("<Grid Name=\"000000\"").nth(1).unwrap();
        let empty = &empty[..empty.find("</Grid>").unwrap()];
        assert!(
            empty.contains("NumberOfElements=\"0\"")
                && empty.contains("<Geometry GeometryType=\"XYZ\"/>")
        );
        let f = File::open(&p).unwrap();
        for (frame, with_clusters) in [(2, true), (3, false)] {
            let (name, items) = &grids[frame];
            let group = f.group(&format!("frames/{name}/particles")).unwrap();
            let mut stored = group.member_names().unwrap();
            if !with_clusters {
                stored.retain(|m| m != "attached" && m != "cluster");
            }
            let mut listed: Vec<String> = items.iter().map(|(n, _, _)| n.clone()).collect();
            stored.sort();
            listed.sort();
            assert_eq!(listed, stored, "frame {name}: {xdmf}");
            for (_, dataset, dims) in items {
                let shape = f.dataset(dataset).unwrap().shape();
                assert_eq!(&shape, dims, "{dataset}");
            }
        }
        assert!(xdmf.contains("Name=\"attached\"") && xdmf.contains("NumberType=\"UChar\""));
    };
    check();
    let (w, _) = RunWriter::reopen(&p).unwrap();
    drop(w);
    check();
    let _ = std::fs::remove_file(&p);
    let _ = std::fs::remove_file(p.with_extension("xdmf"));
}

/// Every numeric dataset the writer puts in a run file carries a `unit` attribute:
/// series, frames and their clusters and fluid, tables, events and the checkpoint
/// (particles, histories, fluid state).
#[test]
fn every_numeric_dataset_has_a_unit() {
    fn visit(g: &Group, path: &str, missing: &mut Vec<String>, seen: &mut usize) {
        for m in g.member_names().unwrap() {
            let here = format!("{path}/{m}");
            if let Ok(ds) = g.dataset(&m) {
                let text = matches!(
                    ds.dtype().unwrap().to_descriptor().unwrap(),
                    hdf5::types::TypeDescriptor::VarLenUnicode
                );
                *seen += 1;
                if !text && !ds.attr_names().unwrap().iter().any(|a| a == "unit") {
                    missing.push(here);
                }
            } else if let Ok(sub) = g.group(&m) {
                visit(&sub, &here, missing, seen);
            }
        }
    }
    let p = path("units");
    let mut w = RunWriter::create(&p, "{}").unwrap();
    let ps = three_particles();
    w.write_frame(0.0, 0, &ps, &[0, 1, 1]).unwrap();
    w.append_series(&row(0.0, 0)).unwrap();
    w.write_frame_clusters(&Clusters {
        label: vec![0, 1, 1],
        sizes: vec![(0, 1), (1, 2)],
        attached: vec![false, true, true],
    })
    .unwrap();
    let (nx, ny, nz) = (2usize, 1usize, 1usize);
    let velocity = vec![Vec3::zeros(); nx * ny * nz];
    let scalar = vec![1.0; nx * ny * nz];
    w.write_fluid(
        0.0,
        0,
        &FluidFields {
            lo: Vec3::zeros(),
            spacing: Vec3::new(1e-5, 1e-5, 1e-5),
            cells: [nx, ny, nz],
            velocity: &velocity,
            pressure: &scalar,
            voidage: &scalar,
            pressure_drop: 1.0,
            superficial_velocity: 1e-3,
        },
    )
    .unwrap();
    w.append_row(
        "protocol",
        &[("time", "s", 0.0), ("pressure_drop", "Pa", 1.0)],
    )
    .unwrap();
    w.append_events(&[Event {
        time: 0.0,
        step: 0,
        kind: EventKind::AttachPrimary,
        particle: 1,
        other: 0,
        gap: Some(1e-9),
        partner: -1,
        partner_time: None,
    }])
    .unwrap();
    w.write_text("run", "{}").unwrap();
    let mut fluid = FluidState::default();
    for name in ["solver.p", "coupling.eps", "coupling.window"] {
        fluid.push(name, vec![0.0; 3]);
    }
    let mut state = empty_state(0.0, 0);
    state.particles = ps.clone();
    state.histories = vec![
        vec![History {
            key: 2,
            xi: Vec3::new(1e-9, 0.0, 0.0),
        }],
        vec![],
        vec![],
    ];
    state.fluid = Some(fluid);
    w.write_checkpoint(&state).unwrap();
    drop(w);
    let f = File::open(&p).unwrap();
    let (mut missing, mut seen) = (Vec::new(), 0);
    visit(&f, "", &mut missing, &mut seen);
    assert!(seen > 40, "{seen} datasets");
    assert!(missing.is_empty(), "without a unit: {missing:?}");
    let unit = |d: &str| -> String {
        let u: VarLenUnicode = f
            .dataset(d)
            .unwrap()
            .attr("unit")
            .unwrap()
            .read_scalar()
            .unwrap();
        u.as_str().to_string()
    };
    assert_eq!(unit("checkpoint/t"), "N m");
    assert_eq!(unit("checkpoint/fluid/solver.p"), "Pa");
    assert_eq!(unit("checkpoint/fluid/coupling.window"), "mixed");
    assert_eq!(unit("frames/000000/particles/attached"), "1");
    let _ = std::fs::remove_file(&p);
    let _ = std::fs::remove_file(p.with_extension("xdmf"));
}

fn empty_state(time: f64, steps: u64) -> Checkpoint {
    Checkpoint {
        time,
        steps,
        particles: ParticleSet::default(),
        histories: vec![],
        rng: "{}".into(),
        fluid: None,
        events: None,
        forces_pending: false,
        escaped: [0; 6],
    }
}

fn row(time: f64, step: u64) -> SeriesRow {
    SeriesRow {
        time,
        step,
        n_particles: 0,
        n_contacts: 0,
        kinetic_energy: 0.0,
        max_speed: 0.0,
    }
}

/// Re-opening truncates the file to its checkpoint: the frame, series and table rows
/// written after it, and a table begun after it, are gone; the session text and the
/// checkpoint's configuration come back; the next frame is numbered after the kept
/// ones and the XDMF lists exactly those.
#[test]
fn reopen_truncates_to_the_checkpoint_and_appends() {
    let p = path("reopen");
    let mut w = RunWriter::create(&p, "{\"a\": 1}").unwrap();
    let ps = ParticleSet::default();
    for k in 0..2 {
        w.write_frame(k as f64, k, &ps, &[]).unwrap();
        w.append_series(&row(k as f64, k)).unwrap();
        w.append_row("protocol", &[("time", "s", k as f64)])
            .unwrap();
    }
    w.write_resumable_checkpoint(&empty_state(1.0, 1), Some("{\"b\": 2}"), Some("S"))
        .unwrap();
    w.write_frame(2.0, 2, &ps, &[]).unwrap();
    w.append_series(&row(2.0, 2)).unwrap();
    w.append_row("protocol", &[("time", "s", 2.0)]).unwrap();
    w.append_row("late", &[("x", "1", 5.0)]).unwrap();
    drop(w);

    let (mut w, session) = RunWriter::reopen(&p).unwrap();
    assert_eq!(session.as_deref(), Some("S"));
    let (config, state) = read_checkpoint(&p).unwrap();
    assert_eq!((config.as_str(), state.steps), ("{\"b\": 2}", 1));
    w.write_frame(3.0, 3, &ps, &[]).unwrap();
    w.append_series(&row(3.0, 3)).unwrap();
    // a column new to the resumed table: NaN for the rows before it
    w.append_row("protocol", &[("time", "s", 3.0), ("new", "1", 7.0)])
        .unwrap();
    drop(w);
    let f = File::open(&p).unwrap();
    let new: Vec<f64> = f.dataset("protocol/new").unwrap().read_raw().unwrap();
    assert!(new.len() == 3 && new[..2].iter().all(|v| v.is_nan()) && new[2] == 7.0);
    assert_eq!(
        f.group("frames").unwrap().member_names().unwrap(),
        ["000000", "000001", "000002"]
    );
    let t: Vec<f64> = f.dataset("series/time").unwrap().read_raw().unwrap();
    assert_eq!(t, [0.0, 1.0, 3.0]);
    let rows: Vec<f64> = f.dataset("protocol/time").unwrap().read_raw().unwrap();
    assert_eq!(rows, [0.0, 1.0, 3.0]);
    assert!(!f.link_exists("late"));
    let xdmf = std::fs::read_to_string(p.with_extension("xdmf")).unwrap();
    assert_eq!(xdmf.matches("GridType=\"Uniform\"").count(), 3);
    drop(f);

    // killed between removing the old checkpoint and renaming the new one: the
    // complete new one is read and, on re-opening, renamed into place
    File::open_rw(&p)
        .unwrap()
        .relink("checkpoint", NEXT_CHECKPOINT)
        .unwrap();
    assert_eq!(read_checkpoint(&p).unwrap().1.steps, 1);
    let (_, session) = RunWriter::reopen(&p).unwrap();
    assert_eq!(session.as_deref(), Some("S"));
    assert!(File::open(&p).unwrap().link_exists("checkpoint"));

    // a file without a checkpoint is refused, naming the file and what is missing
    let q = path("nockpt");
    drop(RunWriter::create(&q, "{}").unwrap());
    let e = RunWriter::reopen(&q).err().unwrap().to_string();
    assert!(e.contains("nockpt") && e.contains("no /checkpoint"), "{e}");
    for f in [&p, &q] {
        let _ = std::fs::remove_file(f);
        let _ = std::fs::remove_file(f.with_extension("xdmf"));
    }
}
