//! Small HDF5 helpers of the run file: error mapping, Vec3 arrays as N × 3 datasets,
//! text attributes (checked to be UTF-8 when read) and the `unit` attribute every
//! numeric dataset carries.

use std::path::Path;

use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, Group};

use crate::Vec3;
use crate::error::Error;

pub(super) fn err(path: &Path) -> impl Fn(hdf5::Error) -> Error + '_ {
    move |e| Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}
fn flat(v: &[Vec3]) -> ndarray::Array2<f64> {
    let mut a = ndarray::Array2::zeros((v.len(), 3));
    for (i, x) in v.iter().enumerate() {
        for k in 0..3 {
            a[[i, k]] = x[k];
        }
    }
    a
}

pub(super) fn unflat(a: &ndarray::Array2<f64>) -> Vec<Vec3> {
    a.rows()
        .into_iter()
        .map(|r| Vec3::new(r[0], r[1], r[2]))
        .collect()
}

pub(super) fn write_vec3(g: &Group, name: &str, v: &[Vec3], unit: &str) -> hdf5::Result<()> {
    let ds = g.new_dataset_builder().with_data(&flat(v)).create(name)?;
    unit_attr(&ds, unit)
}

pub(super) fn text_attr(loc: &hdf5::Location, name: &str, text: &str) -> hdf5::Result<()> {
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

pub(super) fn read_text_attr(loc: &hdf5::Location, name: &str) -> hdf5::Result<Option<String>> {
    if !loc.attr_names()?.iter().any(|n| n == name) {
        return Ok(None);
    }
    let value: VarLenUnicode = loc.attr(name)?.read_scalar()?;
    Ok(Some(checked_text(&value, name)?))
}

pub(super) fn unit_attr(ds: &Dataset, unit: &str) -> hdf5::Result<()> {
    let u: VarLenUnicode = unit.parse().unwrap_or_default();
    ds.new_attr::<VarLenUnicode>()
        .create("unit")?
        .write_scalar(&u)
}
