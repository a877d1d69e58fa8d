//! Checkpoints in the run file: writing one (beside the old one, then renamed over it,
//! so a run killed meanwhile keeps the previous), re-opening a file to continue from its
//! checkpoint (truncated back to the layout the checkpoint recorded) and reading one.
//!
//! Every checkpoint records the length of every appended table and the frame count
//! (`layout`), the configuration of that moment and the caller's session text.

use std::path::Path;

use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, File};

use super::h5::{checked_text, err, read_text_attr, text_attr, unflat, unit_attr, write_vec3};
use super::{FLUID_SERIES, Frame, RunWriter, SERIES};
use crate::Vec3;
use crate::error::{Error, Result};
use crate::flow::FluidState;
use crate::forces::History;
use crate::io::Checkpoint;
use crate::particles::ParticleSet;

/// Group a new checkpoint is written to before it replaces `/checkpoint`.
pub(super) const NEXT_CHECKPOINT: &str = "checkpoint_next";

/// The appended (chunked, one-dimensional) datasets of the root groups other than the
/// frames and checkpoints, as (group, dataset name, dataset).
fn tables(file: &File) -> hdf5::Result<Vec<(String, String, Dataset)>> {
    let mut out = Vec::new();
    for name in file.member_names()? {
        if matches!(name.as_str(), "frames" | "checkpoint" | NEXT_CHECKPOINT) {
            continue;
        }
        let Ok(g) = file.group(&name) else {
            continue; // a root dataset (/config, /run)
        };
        for member in g.member_names()? {
            if let Ok(ds) = g.dataset(&member)
                && ds.is_chunked()
                && ds.ndim() == 1
            {
                out.push((name.clone(), member, ds));
            }
        }
    }
    Ok(out)
}

/// What a checkpoint records of the file around it: frames and table lengths.
#[derive(serde::Serialize, serde::Deserialize)]
struct Layout {
    frames: usize,
    tables: std::collections::BTreeMap<String, usize>,
}

/// Unit of an array of the coupled fluid's restart state (`FluidState`) in a checkpoint;
/// "1" for counts and flags, "mixed" for a record of several quantities.
fn fluid_state_unit(name: &str) -> &'static str {
    match name {
        "solver.u0" | "solver.u1" | "solver.u2" | "coupling.u_ref" => "m/s",
        "solver.p" | "solver.phi" | "solver.pbc" => "Pa",
        "solver.eps" | "solver.eps_old" | "coupling.eps" => "1",
        "coupling.k_raw" | "coupling.exchange" => "kg/(m^3 s)",
        "coupling.particles_changed" | "coupling.held_count" => "1",
        _ => "mixed",
    }
}

impl RunWriter {
    /// Re-opens a run file to continue it from its `/checkpoint`: frames, table rows and
    /// events written after the checkpoint are dropped (the file then describes exactly
    /// the checkpointed state), the XDMF sidecar is rewritten, and the session text stored
    /// with the checkpoint is returned. Refused when the file holds no checkpoint, or one
    /// written before checkpoints recorded the file's layout.
    pub fn reopen(path: &Path) -> Result<(Self, Option<String>)> {
        crate::io::heap_check::check_global_heaps(path)?;
        let refuse = |what: &str| Error::Invalid {
            parameter: "resume".into(),
            reason: format!("{} cannot be continued: {what}", path.display()),
        };
        if !path.exists() {
            return Err(refuse("no such file"));
        }
        let file = File::open_rw(path).map_err(err(path))?;
        let e = err(path);
        let has_layout = |g: &str| -> bool {
            file.group(g)
                .and_then(|g| g.attr_names())
                .is_ok_and(|names| names.iter().any(|n| n == "layout"))
        };
        // killed between removing the old checkpoint and renaming the new one: keep the
        // new one; killed while writing the new one: drop it
        if file.link_exists(NEXT_CHECKPOINT) {
            if !file.link_exists("checkpoint") && has_layout(NEXT_CHECKPOINT) {
                file.relink(NEXT_CHECKPOINT, "checkpoint").map_err(&e)?;
            } else {
                file.unlink(NEXT_CHECKPOINT).map_err(&e)?;
            }
        }
        if !file.link_exists("checkpoint") {
            return Err(refuse(
                "it holds no /checkpoint (the run was killed before its first one)",
            ));
        }
        if !has_layout("checkpoint") {
            return Err(refuse(
                "its /checkpoint does not record the file's frames and tables (written \
                 without resume support, e.g. by an older colloidem)",
            ));
        }
        let g = file.group("checkpoint").map_err(&e)?;
        let layout_text = read_text_attr(&g, "layout")
            .map_err(&e)?
            .unwrap_or_default();
        let layout: Layout = serde_json::from_str(&layout_text)
            .map_err(|_| refuse("its checkpoint's layout record is unreadable"))?;
        let session = read_text_attr(&g, "session").map_err(&e)?;
        let (frames, fluid_frames) = (|| -> hdf5::Result<_> {
            for (group, name, ds) in tables(&file)? {
                match layout.tables.get(&format!("{group}/{name}")) {
                    Some(&n) if ds.shape()[0] > n => ds.resize(n)?,
                    Some(_) => {}
                    None => file.group(&group)?.unlink(&name)?,
                }
            }
            for name in file.member_names()? {
                if let Ok(g) = file.group(&name)
                    && !matches!(name.as_str(), "frames" | "checkpoint" | "series" | "events")
                    && g.member_names()?.is_empty()
                {
                    file.unlink(&name)?; // a table begun after the checkpoint
                }
            }
            let fg = file.group("frames")?;
            let mut names = fg.member_names()?;
            names.sort();
            let mut frames = Vec::new();
            let mut fluid_frames = Vec::new();
            for (k, name) in names.into_iter().enumerate() {
                if k >= layout.frames {
                    fg.unlink(&name)?;
                    continue;
                }
                let frame = fg.group(&name)?;
                let time: f64 = frame.attr("time")?.read_scalar()?;
                let n = frame.dataset("particles/id")?.shape()[0];
                if frame.link_exists("fluid") {
                    let fl = frame.group("fluid")?;
                    let time: f64 = fl.attr("time")?.read_scalar()?;
                    let v3 = |a: &str| -> hdf5::Result<Vec3> {
                        let v: Vec<f64> = fl.attr(a)?.read_raw()?;
                        Ok(Vec3::new(v[0], v[1], v[2]))
                    };
                    let c: Vec<u64> = fl.attr("cells")?.read_raw()?;
                    let cells = [c[0] as usize, c[1] as usize, c[2] as usize];
                    fluid_frames.push((time, name.clone(), cells, v3("origin")?, v3("spacing")?));
                }
                let clusters = frame.link_exists("particles/attached");
                frames.push(Frame {
                    time,
                    particles: n,
                    name,
                    clusters,
                });
            }
            file.flush()?;
            Ok((frames, fluid_frames))
        })()
        .map_err(&e)?;
        if frames.len() != layout.frames {
            return Err(refuse("frames recorded by its checkpoint are missing"));
        }
        let open = |names: &[(&str, &str)]| -> hdf5::Result<Vec<Dataset>> {
            let sg = file.group("series")?;
            names.iter().map(|(n, _)| sg.dataset(n)).collect()
        };
        let series = open(&SERIES).map_err(&e)?;
        let fluid_series = if file.link_exists("series/fluid_time") {
            open(&FLUID_SERIES).map_err(&e)?
        } else {
            Vec::new()
        };
        let writer = Self {
            path: path.to_path_buf(),
            file,
            series,
            frames,
            fluid_series,
            fluid_frames,
        };
        writer.write_xdmf()?;
        Ok((writer, session))
    }

    /// Replaces `/checkpoint` with `state`.
    pub fn write_checkpoint(&mut self, state: &Checkpoint) -> Result<()> {
        self.write_resumable_checkpoint(state, None, None)
    }

    /// Replaces `/checkpoint` with `state`, recording with it the configuration of this
    /// moment (`config`, JSON: read back instead of `/config` on a restart, so a fluid
    /// attached after the file was created is restored), the caller's `session` text
    /// (what [`RunWriter::reopen`] returns) and the file's layout. The new checkpoint is
    /// written completely before it replaces the old one.
    pub fn write_resumable_checkpoint(
        &mut self,
        state: &Checkpoint,
        config: Option<&str>,
        session: Option<&str>,
    ) -> Result<()> {
        (|| -> hdf5::Result<()> {
            if self.file.link_exists(NEXT_CHECKPOINT) {
                self.file.unlink(NEXT_CHECKPOINT)?;
            }
            let layout = Layout {
                frames: self.frames.len(),
                tables: tables(&self.file)?
                    .into_iter()
                    .map(|(g, n, ds)| (format!("{g}/{n}"), ds.shape()[0]))
                    .collect(),
            };
            let g = self.file.create_group(NEXT_CHECKPOINT)?;
            if let Some(config) = config {
                text_attr(&g, "config", config)?;
            }
            if let Some(session) = session {
                text_attr(&g, "session", session)?;
            }
            g.new_attr::<f64>()
                .create("time")?
                .write_scalar(&state.time)?;
            g.new_attr::<u64>()
                .create("steps")?
                .write_scalar(&state.steps)?;
            g.new_attr::<u8>()
                .create("forces_pending")?
                .write_scalar(&u8::from(state.forces_pending))?;
            g.new_attr::<u64>()
                .shape(6)
                .create("escaped")?
                .write_raw(&state.escaped)?;
            let p = &state.particles;
            g.new_attr::<u64>()
                .create("next_id")?
                .write_scalar(&p.next_id)?;
            let rng: VarLenUnicode = state.rng.parse().unwrap_or_default();
            g.new_attr::<VarLenUnicode>()
                .create("rng")?
                .write_scalar(&rng)?;
            crate::io::events::write_state(&g, state.events.as_ref())?;
            let id = g.new_dataset_builder().with_data(&p.id).create("id")?;
            unit_attr(&id, "1")?;
            let species = g
                .new_dataset_builder()
                .with_data(&p.species)
                .create("species")?;
            unit_attr(&species, "1")?;
            for (name, v, unit) in [
                ("x", &p.x, "m"),
                ("v", &p.v, "m/s"),
                ("w", &p.w, "rad/s"),
                ("f", &p.f, "N"),
                ("t", &p.t, "N m"),
            ] {
                write_vec3(&g, name, v, unit)?;
            }
            for (name, v, unit) in [
                ("radius", &p.radius, "m"),
                ("mass", &p.mass, "kg"),
                ("inertia", &p.inertia, "kg m^2"),
                ("damping", &p.damping, "kg/s"),
            ] {
                let ds = g
                    .new_dataset_builder()
                    .with_data(v.as_slice())
                    .create(name)?;
                unit_attr(&ds, unit)?;
            }
            let mut offsets = Vec::with_capacity(state.histories.len() + 1);
            offsets.push(0u64);
            let (mut keys, mut xi) = (Vec::new(), Vec::new());
            for h in &state.histories {
                keys.extend(h.iter().map(|c| c.key));
                xi.extend(h.iter().map(|c| c.xi));
                offsets.push(keys.len() as u64);
            }
            for (name, values) in [("history_offsets", &offsets), ("history_keys", &keys)] {
                let ds = g
                    .new_dataset_builder()
                    .with_data(values.as_slice())
                    .create(name)?;
                unit_attr(&ds, "1")?;
            }
            write_vec3(&g, "history_xi", &xi, "m")?;
            if let Some(fluid) = &state.fluid {
                let fg = g.create_group("fluid")?;
                for (name, values) in &fluid.arrays {
                    let ds = fg
                        .new_dataset_builder()
                        .with_data(values.as_slice())
                        .create(name.as_str())?;
                    unit_attr(&ds, fluid_state_unit(name))?;
                }
            }
            let layout = serde_json::to_string(&layout).map_err(|e| e.to_string())?;
            text_attr(&g, "layout", &layout)?; // last: marks the checkpoint complete
            self.file.flush()?;
            if self.file.link_exists("checkpoint") {
                self.file.unlink("checkpoint")?;
            }
            self.file.relink(NEXT_CHECKPOINT, "checkpoint")?;
            self.file.flush()
        })()
        .map_err(err(&self.path))
    }
}

/// Reads `/checkpoint` of a run file and the configuration it was written with (its own
/// `config`, else `/config`).
pub fn read_checkpoint(path: &Path) -> Result<(String, Checkpoint)> {
    crate::io::heap_check::check_global_heaps(path)?;
    let e = err(path);
    let file = File::open(path).map_err(&e)?;
    // killed between removing the old checkpoint and renaming a complete new one
    let name = if !file.link_exists("checkpoint")
        && file
            .group(NEXT_CHECKPOINT)
            .and_then(|g| g.attr_names())
            .is_ok_and(|n| n.iter().any(|n| n == "layout"))
    {
        NEXT_CHECKPOINT
    } else {
        "checkpoint"
    };
    if !file.link_exists(name) {
        return Err(Error::Invalid {
            parameter: "checkpoint".into(),
            reason: format!(
                "{} holds no /checkpoint (write one with checkpoint_every or at the end of a run)",
                path.display()
            ),
        });
    }
    (|| -> hdf5::Result<(String, Checkpoint)> {
        let g = file.group(name)?;
        // the configuration when the checkpoint was written (with a fluid attached since)
        let config = match read_text_attr(&g, "config")? {
            Some(config) => config,
            None => checked_text(
                &file.dataset("config")?.read_scalar::<VarLenUnicode>()?,
                "/config",
            )?,
        };
        let vec3 = |name: &str| -> hdf5::Result<Vec<Vec3>> {
            let ds = g.dataset(name)?;
            let shape = ds.shape();
            if shape.len() != 2 || shape[1] != 3 {
                return Err(format!("checkpoint/{name}: shape {shape:?}, not (N, 3)").into());
            }
            Ok(unflat(&ds.read_2d::<f64>()?))
        };
        let ids_len = g.dataset("id")?.size();
        let particles = ParticleSet {
            id: g.dataset("id")?.read_raw()?,
            species: g.dataset("species")?.read_raw()?,
            x: vec3("x")?,
            v: vec3("v")?,
            w: vec3("w")?,
            f: vec3("f")?,
            t: vec3("t")?,
            // checkpoints before the fluid's implicit drag have none: no damping
            damping: match g.dataset("damping") {
                Ok(d) => d.read_raw()?,
                Err(_) => vec![0.0; ids_len],
            },
            radius: g.dataset("radius")?.read_raw()?,
            mass: g.dataset("mass")?.read_raw()?,
            inertia: g.dataset("inertia")?.read_raw()?,
            next_id: g.attr("next_id")?.read_scalar()?,
        };
        let offsets: Vec<u64> = g.dataset("history_offsets")?.read_raw()?;
        let keys: Vec<u64> = g.dataset("history_keys")?.read_raw()?;
        let xi = vec3("history_xi")?;
        let sorted = offsets.windows(2).all(|w| w[0] <= w[1]);
        if offsets.len() != ids_len + 1
            || !sorted
            || offsets.first() != Some(&0)
            || offsets.last().map(|&o| o as usize) != Some(keys.len())
            || keys.len() != xi.len()
        {
            return Err(format!(
                "checkpoint/history_offsets: {} offsets for {ids_len} particles and {} keys \
                 ({} xi): not a partition of the histories",
                offsets.len(),
                keys.len(),
                xi.len()
            )
            .into());
        }
        let histories = offsets
            .windows(2)
            .map(|w| {
                (w[0] as usize..w[1] as usize)
                    .map(|k| History {
                        key: keys[k],
                        xi: xi[k],
                    })
                    .collect()
            })
            .collect();
        let rng: VarLenUnicode = g.attr("rng")?.read_scalar()?;
        let fluid = if g.link_exists("fluid") {
            let fg = g.group("fluid")?;
            let mut state = FluidState::default();
            for name in fg.member_names()? {
                state.push(&name, fg.dataset(&name)?.read_raw()?);
            }
            Some(state)
        } else {
            None
        };
        Ok((
            config,
            Checkpoint {
                time: g.attr("time")?.read_scalar()?,
                steps: g.attr("steps")?.read_scalar()?,
                particles,
                histories,
                rng: checked_text(&rng, "checkpoint rng")?,
                fluid,
                events: crate::io::events::read_state(&g)?,
                // (checkpoints from before the flag: forces valid, as they were restored)
                forces_pending: g
                    .attr("forces_pending")
                    .is_ok_and(|a| a.read_scalar::<u8>().is_ok_and(|v| v != 0)),
                // (checkpoints from before the count: none escaped)
                escaped: match g.attr("escaped") {
                    Ok(a) => {
                        let v: Vec<u64> = a.read_raw()?;
                        v.try_into().map_err(|v: Vec<u64>| {
                            hdf5::Error::from(format!(
                                "checkpoint/escaped has {} values, wanted 6",
                                v.len()
                            ))
                        })?
                    }
                    Err(_) => [0; 6],
                },
            },
        ))
    })()
    .map_err(|x| Error::Invalid {
        parameter: "checkpoint".into(),
        reason: format!("{} cannot be read: {x}", path.display()),
    })
    .and_then(|(config, c)| Ok((config, c.validated()?)))
}
