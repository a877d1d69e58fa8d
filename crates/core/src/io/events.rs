//! The analysis part of a run file (DESIGN "HDF5 layout"): the event log
//! `/events/{time, step, kind, particle, other, gap, partner, partner_time}` (appended,
//! flushed at every call; `kind` is a `u8` code whose attribute `names` lists the kinds in
//! code order, comma separated; `gap` and `partner_time` are NaN where an event has none,
//! `partner` −1; a file begun before `partner` existed gets the columns filled so), the series `/series/n_attached` and
//! `/series/n_clusters` (one row per frame), the per-frame particle datasets `attached`
//! (u8, 0/1) and `cluster` (u64 label), listed in the XDMF sidecar once written, and the
//! event detector's state in `/checkpoint` (attribute `events`, JSON).

use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, Extent, Group, H5Type};

use super::run::RunWriter;
use crate::analysis::Clusters;
use crate::analysis::events::{Event, EventKind, EventState};
use crate::error::{Error, Result};

/// Datasets of `/events` with their units.
pub const EVENT_FIELDS: [(&str, &str); 8] = [
    ("time", "s"),
    ("step", "1"),
    ("kind", "1"),
    ("particle", "1"),
    ("other", "1"),
    ("gap", "m"),
    ("partner", "1"),
    ("partner_time", "s"),
];

fn text_attr(loc: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v: VarLenUnicode = value
        .parse()
        .map_err(|_| "text attribute with a NUL byte")?;
    loc.new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&v)
}

/// The resizable 1-D dataset `name` of `group`, created on first use.
fn column<T: H5Type>(group: &Group, name: &str, unit: &str) -> hdf5::Result<Dataset> {
    if group.link_exists(name) {
        return group.dataset(name);
    }
    let ds = group
        .new_dataset::<T>()
        .chunk(256)
        .shape(Extent::resizable(0))
        .create(name)?;
    text_attr(&ds, "unit", unit)?;
    Ok(ds)
}

fn append<T: H5Type + Copy>(ds: &Dataset, values: &[T]) -> hdf5::Result<()> {
    let n = ds.shape()[0];
    ds.resize(n + values.len())?;
    ds.write_slice(values, n..n + values.len())
}

fn events_group(file: &hdf5::File) -> hdf5::Result<Group> {
    if file.link_exists("events") {
        let g = file.group("events")?;
        if !g.link_exists("partner") {
            // a log begun before events were attributed: none of its events has a cause
            let n = g.dataset("time")?.shape()[0];
            append(&column::<i64>(&g, "partner", "1")?, &vec![-1; n])?;
            append(&column::<f64>(&g, "partner_time", "s")?, &vec![f64::NAN; n])?;
        }
        return Ok(g);
    }
    let g = file.create_group("events")?;
    let names: Vec<&str> = EventKind::ALL.iter().map(|k| k.name()).collect();
    let kind = column::<u8>(&g, "kind", "1")?;
    text_attr(&kind, "names", &names.join(","))?;
    column::<f64>(&g, "time", "s")?;
    column::<u64>(&g, "step", "1")?;
    column::<i64>(&g, "particle", "1")?;
    column::<i64>(&g, "other", "1")?;
    column::<f64>(&g, "gap", "m")?;
    column::<i64>(&g, "partner", "1")?;
    column::<f64>(&g, "partner_time", "s")?;
    Ok(g)
}

fn io_err(w: &RunWriter) -> impl Fn(hdf5::Error) -> Error + '_ {
    move |e| Error::Io {
        path: w.path().display().to_string(),
        reason: e.to_string(),
    }
}

impl RunWriter {
    /// Appends `events` to `/events` (creating it, empty, on the first call) and flushes.
    pub fn append_events(&mut self, events: &[Event]) -> Result<()> {
        let (file, _) = self.file_and_last_frame();
        (|| -> hdf5::Result<()> {
            let g = events_group(file)?;
            let time: Vec<f64> = events.iter().map(|e| e.time).collect();
            let step: Vec<u64> = events.iter().map(|e| e.step).collect();
            let kind: Vec<u8> = events.iter().map(|e| e.kind.code()).collect();
            let particle: Vec<i64> = events.iter().map(|e| e.particle as i64).collect();
            let other: Vec<i64> = events.iter().map(|e| e.other).collect();
            let gap: Vec<f64> = events.iter().map(|e| e.gap.unwrap_or(f64::NAN)).collect();
            let partner: Vec<i64> = events.iter().map(|e| e.partner).collect();
            let partner_time: Vec<f64> = events
                .iter()
                .map(|e| e.partner_time.unwrap_or(f64::NAN))
                .collect();
            append(&g.dataset("time")?, &time)?;
            append(&g.dataset("step")?, &step)?;
            append(&g.dataset("kind")?, &kind)?;
            append(&g.dataset("particle")?, &particle)?;
            append(&g.dataset("other")?, &other)?;
            append(&g.dataset("gap")?, &gap)?;
            append(&g.dataset("partner")?, &partner)?;
            append(&g.dataset("partner_time")?, &partner_time)?;
            file.flush()
        })()
        .map_err(io_err(self))
    }

    /// Writes the clusters of the last frame (`attached`, `cluster` beside its particles)
    /// and appends a row to `/series/n_attached` and `/series/n_clusters` (clusters of two
    /// or more), and rewrites the XDMF sidecar to list the two datasets. Call right after
    /// [`RunWriter::write_frame`].
    pub fn write_frame_clusters(&mut self, clusters: &Clusters) -> Result<()> {
        let (file, frame) = self.file_and_last_frame();
        let Some(frame) = frame else {
            return Err(Error::Invalid {
                parameter: "frame".into(),
                reason: "no frame has been written yet".into(),
            });
        };
        (|| -> hdf5::Result<()> {
            let q = file.group(&format!("frames/{frame}/particles"))?;
            let attached: Vec<u8> = clusters.attached.iter().map(|&a| a as u8).collect();
            let a = q
                .new_dataset_builder()
                .with_data(&attached)
                .create("attached")?;
            text_attr(&a, "unit", "1")?;
            let c = q
                .new_dataset_builder()
                .with_data(&clusters.label)
                .create("cluster")?;
            text_attr(&c, "unit", "1")?;
            let s = file.group("series")?;
            append(
                &column::<f64>(&s, "n_attached", "1")?,
                &[clusters.n_attached() as f64],
            )?;
            append(
                &column::<f64>(&s, "n_clusters", "1")?,
                &[clusters.n_clusters() as f64],
            )?;
            file.flush()
        })()
        .map_err(io_err(self))?;
        self.mark_clusters()
    }
}

/// Stores the detector state as the JSON attribute `events` of the checkpoint group.
pub(crate) fn write_state(g: &Group, state: Option<&EventState>) -> hdf5::Result<()> {
    match state {
        Some(s) => {
            let json = serde_json::to_string(s).map_err(|e| e.to_string())?;
            text_attr(g, "events", &json)
        }
        None => Ok(()),
    }
}

/// Reads the detector state of a checkpoint group (None when it has none).
pub(crate) fn read_state(g: &Group) -> hdf5::Result<Option<EventState>> {
    if !g.attr_names()?.iter().any(|n| n == "events") {
        return Ok(None);
    }
    let json: VarLenUnicode = g.attr("events")?.read_scalar()?;
    let text = super::run::checked_text(&json, "checkpoint events")?;
    let state = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    Ok(Some(state))
}
