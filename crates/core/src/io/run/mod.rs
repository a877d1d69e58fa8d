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

mod h5;
mod restart;
#[cfg(test)]
mod tests;
mod xdmf;

use std::path::{Path, PathBuf};

use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, Extent, File};

use crate::Vec3;
use crate::error::{Error, Result};
use crate::flow::FluidFields;
use crate::particles::ParticleSet;
use h5::{err, unit_attr, write_vec3};

pub(crate) use h5::checked_text;
pub use restart::read_checkpoint;
pub use xdmf::{CLUSTER_FIELDS, PARTICLE_FIELDS, XdmfField};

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

impl RunWriter {
    /// Creates (truncates) the file and writes the configuration.
    pub fn create(path: &Path, config_json: &str) -> Result<Self> {
        let file = crate::io::hdf5::create(path, config_json)?;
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
