//! HDF5 writers (hdf5-metno, HDF5 linked statically). Every writer opens, writes and
//! flushes before returning, so a file is complete as soon as the call returns.

use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use hdf5::types::VarLenUnicode;
use hdf5::{File, Group, Location};

use super::FORMAT_VERSION;
use crate::error::{Error, Result};
use crate::profile::{Extremum, Profile};

fn io_err(path: &Path) -> impl Fn(hdf5::Error) -> Error + '_ {
    move |e| Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

fn text(s: &str) -> VarLenUnicode {
    // VarLenUnicode rejects interior NUL bytes only; JSON and our names have none.
    s.replace('\0', " ").parse().unwrap_or_default()
}

fn write_text_attr(loc: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    loc.new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&text(value))
}

fn write_f64_attr(loc: &Location, name: &str, value: f64) -> hdf5::Result<()> {
    loc.new_attr::<f64>().create(name)?.write_scalar(&value)
}

fn write_array(group: &Group, name: &str, data: &[f64], unit: &str) -> hdf5::Result<()> {
    let ds = group.new_dataset_builder().with_data(data).create(name)?;
    write_text_attr(&ds, "unit", unit)
}

/// Creates a file with the root attributes and `/config` (JSON).
pub fn create(path: &Path, config_json: &str) -> Result<File> {
    let err = io_err(path);
    let file = File::create(path).map_err(&err)?;
    let created = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0);
    (|| -> hdf5::Result<()> {
        file.new_attr::<u32>()
            .create("format_version")?
            .write_scalar(&FORMAT_VERSION)?;
        write_text_attr(&file, "colloidem_version", env!("CARGO_PKG_VERSION"))?;
        write_f64_attr(&file, "created_unix_s", created)?;
        write_text_attr(&file, "units", "SI")?;
        file.new_dataset::<VarLenUnicode>()
            .shape(())
            .create("config")?
            .write_scalar(&text(config_json))?;
        Ok(())
    })()
    .map_err(&err)?;
    Ok(file)
}

fn write_extremum(group: &Group, name: &str, e: &Option<Extremum>) -> hdf5::Result<()> {
    let (d, w, kt) = e.map_or((f64::NAN, f64::NAN, f64::NAN), |e| {
        (e.distance, e.energy, e.energy_kt)
    });
    write_f64_attr(group, &format!("{name}_distance"), d)?;
    write_f64_attr(group, &format!("{name}_energy"), w)?;
    write_f64_attr(group, &format!("{name}_kT"), kt)
}

/// Writes a potential profile: `/profile/{distance, energy, force}`,
/// `/profile/components/<family>/{energy, force}` and the derived quantities as
/// attributes of `/profile` (NaN where an extremum does not exist).
pub fn write_profile(path: &Path, profile: &Profile, config_json: &str) -> Result<()> {
    let file = create(path, config_json)?;
    (|| -> hdf5::Result<()> {
        let g = file.create_group("profile")?;
        write_array(&g, "distance", &profile.distance, "m")?;
        write_array(&g, "energy", &profile.energy, "J")?;
        write_array(&g, "force", &profile.force, "N")?;
        let c = g.create_group("components")?;
        for comp in &profile.components {
            let f = c.create_group(comp.family.name())?;
            write_array(&f, "energy", &comp.energy, "J")?;
            write_array(&f, "force", &comp.force, "N")?;
        }
        write_extremum(&g, "barrier", &profile.barrier)?;
        write_extremum(&g, "secondary_minimum", &profile.secondary_minimum)?;
        write_extremum(&g, "primary_minimum", &profile.primary_minimum)?;
        write_f64_attr(&g, "max_attractive_force", profile.max_attractive_force)?;
        write_f64_attr(&g, "stokes_velocity", profile.stokes_velocity)?;
        write_f64_attr(&g, "thermal_energy", profile.thermal_energy)?;
        write_f64_attr(&g, "hamaker", profile.parameters.hamaker)?;
        write_f64_attr(&g, "debye_length", profile.parameters.debye_length)?;
        file.flush()
    })()
    .map_err(io_err(path))
}
