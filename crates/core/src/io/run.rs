//! The HDF5 file of a DEM run (DESIGN "HDF5 layout"): root attributes and `/config`,
//! appended `/series/*`, one group per frame under `/frames/NNNNNN/particles`, and the
//! latest `/checkpoint`. Every call flushes before it returns, so a killed run leaves a
//! readable file holding every frame written so far. Every numeric dataset carries its
//! unit as the text attribute `unit` ("1" for counts, ids and fractions). An XDMF sidecar
//! (`<file>.xdmf`) is rewritten with each frame so ParaView shows the particles over time,
//! coloured by any per-particle dataset of [`PARTICLE_FIELDS`] (and [`CLUSTER_FIELDS`]
//! where a frame has them); a frame without particles is an empty grid (no data items,
//! which the XDMF readers refuse for zero rows).
//!
//! Resuming: every checkpoint records the length of every appended table (`layout`), the
//! configuration of that moment (`config`, with an attached fluid) and the caller's
//! `session` text; [`RunWriter::reopen`] truncates the file back to that record (frames,
//! rows and events written after the checkpoint are dropped) and appends from there. A
//! checkpoint is written beside the old one and renamed over it, so a run killed while
//! writing one keeps the previous checkpoint.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, Extent, File, Group};

use super::Checkpoint;
use crate::Vec3;
use crate::error::{Error, Result};
use crate::flow::{FluidFields, FluidState};
use crate::forces::History;
use crate::particles::ParticleSet;

fn err(path: &Path) -> impl Fn(hdf5::Error) -> Error + '_ {
    move |e| Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Names of the appended series, in file order, with their units.
pub const SERIES: [(&str, &str); 6] = [
    ("time", "s"),
    ("step", "1"),
    ("n_particles", "1"),
    ("n_contacts", "1"),
    ("kinetic_energy", "J"),
    ("max_speed", "m/s"),
];

/// One row of `/series`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeriesRow {
    /// Time, s.
    pub time: f64,
    /// Step.
    pub step: u64,
    /// Particle count.
    pub n_particles: usize,
    /// Contacts (overlapping pairs and wall contacts, each counted once per particle side).
    pub n_contacts: u64,
    /// Kinetic energy, J.
    pub kinetic_energy: f64,
    /// Largest particle speed, m/s.
    pub max_speed: f64,
}

/// How the XDMF sidecar lists a per-particle dataset: name, XDMF attribute type,
/// components per particle, XDMF number type and precision (bytes).
pub type XdmfField = (&'static str, &'static str, usize, &'static str, u8);

/// The per-particle datasets of every frame besides `position` (the geometry), as the
/// XDMF sidecar lists them.
pub const PARTICLE_FIELDS: [XdmfField; 6] = [
    ("id", "Scalar", 1, "UInt", 8),
    ("species", "Scalar", 1, "UInt", 2),
    ("radius", "Scalar", 1, "Float", 8),
    ("velocity", "Vector", 3, "Float", 8),
    ("omega", "Vector", 3, "Float", 8),
    ("coordination", "Scalar", 1, "UInt", 4),
];

/// The per-particle datasets [`RunWriter::write_frame_clusters`] adds to a frame.
pub const CLUSTER_FIELDS: [XdmfField; 2] = [
    ("attached", "Scalar", 1, "UChar", 1),
    ("cluster", "Scalar", 1, "UInt", 8),
];

/// A particle frame as the XDMF sidecar lists it.
#[derive(Clone, Debug)]
struct Frame {
    time: f64,
    particles: usize,
    name: String,
    /// The frame has the datasets of [`CLUSTER_FIELDS`].
    clusters: bool,
}

/// Writer of one run file.
pub struct RunWriter {
    path: PathBuf,
    file: File,
    series: Vec<Dataset>,
    frames: Vec<Frame>,
    /// `/series` of the fluid frames ([`FLUID_SERIES`]), created with the first.
    fluid_series: Vec<Dataset>,
    /// Fluid frames: time, frame name, cells and the grid's origin and spacing.
    fluid_frames: Vec<(f64, String, [usize; 3], Vec3, Vec3)>,
}

/// Names of the series appended with every fluid frame (their own cadence, so their own
/// time axis `fluid_time`), with units.
pub const FLUID_SERIES: [(&str, &str); 5] = [
    ("fluid_time", "s"),
    ("fluid_step", "1"),
    ("pressure_drop", "Pa"),
    ("superficial_velocity", "m/s"),
    ("mean_voidage", "1"),
];

fn flat(v: &[Vec3]) -> ndarray::Array2<f64> {
    let mut a = ndarray::Array2::zeros((v.len(), 3));
    for (i, x) in v.iter().enumerate() {
        for k in 0..3 {
            a[[i, k]] = x[k];
        }
    }
    a
}

fn unflat(a: &ndarray::Array2<f64>) -> Vec<Vec3> {
    a.rows()
        .into_iter()
        .map(|r| Vec3::new(r[0], r[1], r[2]))
        .collect()
}

fn write_vec3(g: &Group, name: &str, v: &[Vec3], unit: &str) -> hdf5::Result<()> {
    let ds = g.new_dataset_builder().with_data(&flat(v)).create(name)?;
    unit_attr(&ds, unit)
}

/// Group a new checkpoint is written to before it replaces `/checkpoint`.
const NEXT_CHECKPOINT: &str = "checkpoint_next";

fn text_attr(loc: &hdf5::Location, name: &str, text: &str) -> hdf5::Result<()> {
    let value: VarLenUnicode = text.parse().map_err(|_| "text attribute with a NUL byte")?;
    loc.new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&value)
}

/// The text of a string read from a file, checked to be UTF-8 (`VarLenUnicode::as_str`
/// trusts the file: a damaged one would hand invalid text on to Python).
pub(crate) fn checked_text(value: &VarLenUnicode, what: &str) -> hdf5::Result<String> {
    std::str::from_utf8(value.as_bytes())
        .map(str::to_string)
        .map_err(|_| format!("{what} is not UTF-8 text (a damaged file)").into())
}

fn read_text_attr(loc: &hdf5::Location, name: &str) -> hdf5::Result<Option<String>> {
    if !loc.attr_names()?.iter().any(|n| n == name) {
        return Ok(None);
    }
    let value: VarLenUnicode = loc.attr(name)?.read_scalar()?;
    Ok(Some(checked_text(&value, name)?))
}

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

fn unit_attr(ds: &Dataset, unit: &str) -> hdf5::Result<()> {
    let u: VarLenUnicode = unit.parse().unwrap_or_default();
    ds.new_attr::<VarLenUnicode>()
        .create("unit")?
        .write_scalar(&u)
}

/// Appends the XDMF grid of one particle frame to `s`: its points and every per-particle
/// dataset it has; a frame without particles is an empty grid (the readers refuse data
/// items of zero rows).
fn particle_grid(s: &mut String, h5: &str, frame: &Frame) {
    let Frame {
        time,
        particles: n,
        name,
        clusters,
    } = frame;
    let _ = write!(
        s,
        "<Grid Name=\"{name}\" GridType=\"Uniform\">\n<Time Value=\"{time:e}\"/>\n\
         <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\"/>\n"
    );
    if *n == 0 {
        s.push_str("<Geometry GeometryType=\"XYZ\"/>\n</Grid>\n");
        return;
    }
    let base = format!("{h5}:/frames/{name}/particles");
    let _ = writeln!(
        s,
        "<Geometry GeometryType=\"XYZ\"><DataItem Dimensions=\"{n} 3\" NumberType=\"Float\" \
         Precision=\"8\" Format=\"HDF\">{base}/position</DataItem></Geometry>"
    );
    let extra: &[XdmfField] = if *clusters { &CLUSTER_FIELDS } else { &[] };
    for (field, kind, components, number, precision) in PARTICLE_FIELDS.iter().chain(extra) {
        let dims = if *components == 1 {
            format!("{n}")
        } else {
            format!("{n} {components}")
        };
        let _ = writeln!(
            s,
            "<Attribute Name=\"{field}\" AttributeType=\"{kind}\" Center=\"Node\"><DataItem \
             Dimensions=\"{dims}\" NumberType=\"{number}\" Precision=\"{precision}\" \
             Format=\"HDF\">{base}/{field}</DataItem></Attribute>"
        );
    }
    s.push_str("</Grid>\n");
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
    /// Creates (truncates) the file and writes the configuration.
    pub fn create(path: &Path, config_json: &str) -> Result<Self> {
        let file = super::hdf5::create(path, config_json)?;
        let series = (|| -> hdf5::Result<Vec<Dataset>> {
            let g = file.create_group("series")?;
            SERIES
                .iter()
                .map(|(name, unit)| {
                    let ds = g
                        .new_dataset::<f64>()
                        .chunk(256)
                        .shape(Extent::resizable(0))
                        .create(*name)?;
                    unit_attr(&ds, unit)?;
                    Ok(ds)
                })
                .collect()
        })()
        .map_err(err(path))?;
        file.create_group("frames").map_err(err(path))?;
        file.flush().map_err(err(path))?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
            series,
            frames: Vec::new(),
            fluid_series: Vec::new(),
            fluid_frames: Vec::new(),
        })
    }

    /// Re-opens a run file to continue it from its `/checkpoint`: frames, table rows and
    /// events written after the checkpoint are dropped (the file then describes exactly
    /// the checkpointed state), the XDMF sidecar is rewritten, and the session text stored
    /// with the checkpoint is returned. Refused when the file holds no checkpoint, or one
    /// written before checkpoints recorded the file's layout.
    pub fn reopen(path: &Path) -> Result<(Self, Option<String>)> {
        super::heap_check::check_global_heaps(path)?;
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

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The open file and the group name of the last frame written (for the analysis
    /// datasets of `io::events`).
    pub(crate) fn file_and_last_frame(&self) -> (&File, Option<&str>) {
        (&self.file, self.frames.last().map(|f| f.name.as_str()))
    }

    /// Records that the last frame has the datasets of [`CLUSTER_FIELDS`] and rewrites
    /// the XDMF sidecar to list them.
    pub(crate) fn mark_clusters(&mut self) -> Result<()> {
        if let Some(f) = self.frames.last_mut() {
            f.clusters = true;
        }
        self.write_xdmf()
    }

    /// Appends one row to every series.
    pub fn append_series(&mut self, row: &SeriesRow) -> Result<()> {
        let values = [
            row.time,
            row.step as f64,
            row.n_particles as f64,
            row.n_contacts as f64,
            row.kinetic_energy,
            row.max_speed,
        ];
        (|| -> hdf5::Result<()> {
            for (ds, v) in self.series.iter().zip(values) {
                let n = ds.shape()[0];
                ds.resize(n + 1)?;
                ds.write_slice(&[v], n..n + 1)?;
            }
            self.file.flush()
        })()
        .map_err(err(&self.path))
    }

    /// Writes a frame of the particle state; `contacts` per particle.
    pub fn write_frame(
        &mut self,
        time: f64,
        step: u64,
        p: &ParticleSet,
        contacts: &[u32],
    ) -> Result<()> {
        let name = format!("{:06}", self.frames.len());
        (|| -> hdf5::Result<()> {
            let g = self.file.group("frames")?.create_group(&name)?;
            g.new_attr::<f64>().create("time")?.write_scalar(&time)?;
            g.new_attr::<u64>().create("step")?.write_scalar(&step)?;
            let q = g.create_group("particles")?;
            let id = q.new_dataset_builder().with_data(&p.id).create("id")?;
            unit_attr(&id, "1")?;
            write_vec3(&q, "position", &p.x, "m")?;
            write_vec3(&q, "velocity", &p.v, "m/s")?;
            write_vec3(&q, "omega", &p.w, "rad/s")?;
            let r = q
                .new_dataset_builder()
                .with_data(&p.radius)
                .create("radius")?;
            unit_attr(&r, "m")?;
            let species = q
                .new_dataset_builder()
                .with_data(&p.species)
                .create("species")?;
            unit_attr(&species, "1")?;
            let coordination = q
                .new_dataset_builder()
                .with_data(contacts)
                .create("coordination")?;
            unit_attr(&coordination, "1")?;
            self.file.flush()
        })()
        .map_err(err(&self.path))?;
        self.frames.push(Frame {
            time,
            particles: p.len(),
            name,
            clusters: false,
        });
        self.write_xdmf()
    }

    /// Adds the fluid's cell fields to the last frame, as `/frames/NNNNNN/fluid/{velocity,
    /// pressure, voidage}` with the grid's `origin`, `spacing` (m) and `cells` as
    /// attributes, and appends [`FLUID_SERIES`] (the mean voidage over the cells). The
    /// arrays are stored x fastest — shapes (nz, ny, nx, 3) and (nz, ny, nx) — as XDMF and
    /// VTK expect, so the sidecar's `fluid` grid overlays the particles in ParaView.
    pub fn write_fluid(&mut self, time: f64, step: u64, fields: &FluidFields<'_>) -> Result<()> {
        let Some(Frame { name, .. }) = self.frames.last().cloned() else {
            return Err(Error::Invalid {
                parameter: "fluid frame".into(),
                reason: "a fluid frame is added to a particle frame: write one first".into(),
            });
        };
        let [nx, ny, nz] = fields.cells;
        let n = nx * ny * nz;
        if fields.velocity.len() != n || fields.pressure.len() != n || fields.voidage.len() != n {
            return Err(Error::Invalid {
                parameter: "fluid fields".into(),
                reason: format!("{n} cells expected for {:?} cells", fields.cells),
            });
        }
        // C order (i, j, k) → x fastest (k, j, i)
        let transposed = |f: &dyn Fn(usize) -> f64| {
            ndarray::Array3::from_shape_fn((nz, ny, nx), |(k, j, i)| f((i * ny + j) * nz + k))
        };
        let velocity = ndarray::Array4::from_shape_fn((nz, ny, nx, 3), |(k, j, i, a)| {
            fields.velocity[(i * ny + j) * nz + k][a]
        });
        let pressure = transposed(&|c| fields.pressure[c]);
        let voidage = transposed(&|c| fields.voidage[c]);
        let mean_voidage = fields.voidage.iter().sum::<f64>() / n as f64;
        (|| -> hdf5::Result<()> {
            let g = self
                .file
                .group("frames")?
                .group(&name)?
                .create_group("fluid")?;
            g.new_attr::<f64>().create("time")?.write_scalar(&time)?;
            g.new_attr_builder()
                .with_data(fields.lo.as_slice())
                .create("origin")?;
            g.new_attr_builder()
                .with_data(fields.spacing.as_slice())
                .create("spacing")?;
            g.new_attr_builder()
                .with_data(&fields.cells.map(|c| c as u64))
                .create("cells")?;
            for (ds, unit) in [
                (
                    g.new_dataset_builder()
                        .with_data(&velocity)
                        .create("velocity")?,
                    "m/s",
                ),
                (
                    g.new_dataset_builder()
                        .with_data(&pressure)
                        .create("pressure")?,
                    "Pa",
                ),
                (
                    g.new_dataset_builder()
                        .with_data(&voidage)
                        .create("voidage")?,
                    "1",
                ),
            ] {
                unit_attr(&ds, unit)?;
            }
            if self.fluid_series.is_empty() {
                let sg = self.file.group("series")?;
                for (name, unit) in FLUID_SERIES {
                    let ds = sg
                        .new_dataset::<f64>()
                        .chunk(256)
                        .shape(Extent::resizable(0))
                        .create(name)?;
                    unit_attr(&ds, unit)?;
                    self.fluid_series.push(ds);
                }
            }
            let values = [
                time,
                step as f64,
                fields.pressure_drop,
                fields.superficial_velocity,
                mean_voidage,
            ];
            for (ds, v) in self.fluid_series.iter().zip(values) {
                let m = ds.shape()[0];
                ds.resize(m + 1)?;
                ds.write_slice(&[v], m..m + 1)?;
            }
            self.file.flush()
        })()
        .map_err(err(&self.path))?;
        self.fluid_frames
            .push((time, name, fields.cells, fields.lo, fields.spacing));
        self.write_xdmf()
    }

    fn write_xdmf(&self) -> Result<()> {
        let h5 = self
            .path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut s = String::from(
            "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n<Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
        );
        for frame in &self.frames {
            particle_grid(&mut s, &h5, frame);
        }
        s.push_str("</Grid>\n");
        if !self.fluid_frames.is_empty() {
            s.push_str(
                "<Grid Name=\"fluid\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
            );
            for (time, name, [nx, ny, nz], lo, h) in &self.fluid_frames {
                let base = format!("{h5}:/frames/{name}/fluid");
                let cells = format!("{nz} {ny} {nx}");
                let _ = write!(
                    s,
                    "<Grid Name=\"fluid {name}\" GridType=\"Uniform\">\n<Time Value=\"{time:e}\"/>\n\
                     <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"{} {} {}\"/>\n\
                     <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\
                     <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">{:e} {:e} {:e}</DataItem>\
                     <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">{:e} {:e} {:e}</DataItem>\
                     </Geometry>\n\
                     <Attribute Name=\"fluid_velocity\" AttributeType=\"Vector\" Center=\"Cell\"><DataItem Dimensions=\"{cells} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{base}/velocity</DataItem></Attribute>\n\
                     <Attribute Name=\"pressure\" AttributeType=\"Scalar\" Center=\"Cell\"><DataItem Dimensions=\"{cells}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{base}/pressure</DataItem></Attribute>\n\
                     <Attribute Name=\"voidage\" AttributeType=\"Scalar\" Center=\"Cell\"><DataItem Dimensions=\"{cells}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{base}/voidage</DataItem></Attribute>\n\
                     </Grid>\n",
                    nz + 1,
                    ny + 1,
                    nx + 1,
                    lo.z,
                    lo.y,
                    lo.x,
                    h.z,
                    h.y,
                    h.x
                );
            }
            s.push_str("</Grid>\n");
        }
        s.push_str("</Domain>\n</Xdmf>\n");
        let xdmf = self.path.with_extension("xdmf");
        std::fs::write(&xdmf, s).map_err(|e| Error::Io {
            path: xdmf.display().to_string(),
            reason: e.to_string(),
        })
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
            super::events::write_state(&g, state.events.as_ref())?;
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

    /// Appends one row to the table group `group` (created on first use): one resizable
    /// dataset per column `(name, unit, value)`. A column that first appears in a table
    /// with rows (a run resumed by a newer version) starts with NaN for the earlier rows,
    /// so that every column keeps one value per row.
    pub fn append_row(&mut self, group: &str, columns: &[(&str, &str, f64)]) -> Result<()> {
        (|| -> hdf5::Result<()> {
            let g = if self.file.link_exists(group) {
                self.file.group(group)?
            } else {
                self.file.create_group(group)?
            };
            let rows = match g.member_names()?.first() {
                Some(m) => g.dataset(m)?.shape()[0],
                None => 0,
            };
            for (name, unit, value) in columns {
                let ds = if g.link_exists(name) {
                    g.dataset(name)?
                } else {
                    let ds = g
                        .new_dataset::<f64>()
                        .chunk(256)
                        .shape(Extent::resizable(0))
                        .create(*name)?;
                    unit_attr(&ds, unit)?;
                    if rows > 0 {
                        ds.resize(rows)?;
                        ds.write_slice(&vec![f64::NAN; rows], 0..rows)?;
                    }
                    ds
                };
                let n = ds.shape()[0];
                ds.resize(n + 1)?;
                ds.write_slice(&[*value], n..n + 1)?;
            }
            self.file.flush()
        })()
        .map_err(err(&self.path))
    }

    /// Writes (or replaces) a root text dataset `name`, e.g. `/run`: the JSON description
    /// of the geometry, protocol and case around the simulation's own `/config`.
    pub fn write_text(&mut self, name: &str, text: &str) -> Result<()> {
        (|| -> hdf5::Result<()> {
            if self.file.link_exists(name) {
                self.file.unlink(name)?;
            }
            let value: VarLenUnicode = text.parse().unwrap_or_default();
            self.file
                .new_dataset::<VarLenUnicode>()
                .create(name)?
                .write_scalar(&value)?;
            self.file.flush()
        })()
        .map_err(err(&self.path))
    }
}

/// Reads `/checkpoint` of a run file and the configuration it was written with (its own
/// `config`, else `/config`).
pub fn read_checkpoint(path: &Path) -> Result<(String, Checkpoint)> {
    super::heap_check::check_global_heaps(path)?;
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
                events: super::events::read_state(&g)?,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::Clusters;
    use crate::analysis::events::{Event, EventKind};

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
}
