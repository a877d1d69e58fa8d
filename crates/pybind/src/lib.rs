//! `colloidem._core`: the thin Python binding of colloidem-core. Configuration crosses
//! the boundary as JSON (the same text that is stored in every output file's `/config`),
//! results come back as numpy arrays; no physics lives here.

use std::path::PathBuf;

use colloidem_core::Error;
use colloidem_core::materials::{self, Material};
use colloidem_core::profile::{Extremum, Profile, ProfileRequest, profile as compute_profile};
use colloidem_core::properties::{WaterConfig, lifshitz_hamaker};
use numpy::IntoPyArray;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Maps a core error to the Python exception a user expects.
fn py_err(e: Error) -> PyErr {
    match e {
        Error::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn parse<T: DeserializeOwned>(what: &str, json: &str) -> PyResult<T> {
    serde_json::from_str(json).map_err(|e| PyValueError::new_err(format!("invalid {what}: {e}")))
}

fn to_json<T: Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The built-in material `name` as JSON.
#[pyfunction]
fn material(name: &str) -> PyResult<String> {
    to_json(&materials::get(name).map_err(py_err)?)
}

/// Names of the built-in materials.
#[pyfunction]
fn material_names() -> Vec<&'static str> {
    materials::LIBRARY.to_vec()
}

/// Validates a material given as JSON; returns it normalised.
#[pyfunction]
fn validate_material(json: &str) -> PyResult<String> {
    let m: Material = parse("material", json)?;
    to_json(&m.validated().map_err(py_err)?)
}

/// Resolves a water configuration (JSON) to its properties (JSON).
#[pyfunction]
fn water(json: &str) -> PyResult<String> {
    let cfg: WaterConfig = parse("water", json)?;
    to_json(&cfg.resolve().map_err(py_err)?)
}

/// Lifshitz Hamaker constant (J) of two materials across water.
#[pyfunction]
fn hamaker_constant(m1: &str, m2: &str, water: &str) -> PyResult<f64> {
    let m1: Material = parse("material", m1)?;
    let m2: Material = parse("material", m2)?;
    let w: WaterConfig = parse("water", water)?;
    let m1 = m1.validated().map_err(py_err)?;
    let m2 = m2.validated().map_err(py_err)?;
    Ok(lifshitz_hamaker(
        &m1.optical,
        &m2.optical,
        &w.resolve().map_err(py_err)?,
    ))
}

fn extremum<'py>(py: Python<'py>, e: &Option<Extremum>) -> PyResult<Option<Bound<'py, PyDict>>> {
    e.map(|e| {
        let d = PyDict::new(py);
        d.set_item("distance", e.distance)?;
        d.set_item("energy", e.energy)?;
        d.set_item("energy_kT", e.energy_kt)?;
        Ok(d)
    })
    .transpose()
}

fn run_profile(py: Python<'_>, json: &str) -> PyResult<(ProfileRequest, Profile)> {
    let request: ProfileRequest = parse("profile request", json)?;
    let p = py.detach(|| compute_profile(&request)).map_err(py_err)?;
    Ok((request, p))
}

/// Computes a potential profile from a request (JSON); returns a dict of numpy arrays
/// and derived quantities.
#[pyfunction]
fn profile<'py>(py: Python<'py>, request: &str) -> PyResult<Bound<'py, PyDict>> {
    let (_, p) = run_profile(py, request)?;
    let d = PyDict::new(py);
    let components = PyDict::new(py);
    for c in p.components {
        components.set_item(
            c.family.name(),
            (c.energy.into_pyarray(py), c.force.into_pyarray(py)),
        )?;
    }
    d.set_item("components", components)?;
    d.set_item("barrier", extremum(py, &p.barrier)?)?;
    d.set_item("secondary_minimum", extremum(py, &p.secondary_minimum)?)?;
    d.set_item("primary_minimum", extremum(py, &p.primary_minimum)?)?;
    d.set_item("max_attractive_force", p.max_attractive_force)?;
    d.set_item(
        "max_attractive_force_distance",
        p.max_attractive_force_distance,
    )?;
    d.set_item(
        "secondary_max_attractive_force",
        p.secondary_max_attractive_force,
    )?;
    d.set_item("stokes_velocity", p.stokes_velocity)?;
    d.set_item("thermal_energy", p.thermal_energy)?;
    d.set_item("viscosity", p.viscosity)?;
    d.set_item("parameters", to_json(&p.parameters)?)?;
    d.set_item("distance", p.distance.into_pyarray(py))?;
    d.set_item("energy", p.energy.into_pyarray(py))?;
    d.set_item("force", p.force.into_pyarray(py))?;
    Ok(d)
}

/// Computes a profile and writes it to an HDF5 file (the request is stored in `/config`).
#[pyfunction]
fn save_profile(py: Python<'_>, request: &str, path: PathBuf) -> PyResult<()> {
    let (req, p) = run_profile(py, request)?;
    let config = to_json(&req)?;
    py.detach(|| colloidem_core::io::hdf5::write_profile(&path, &p, &config))
        .map_err(py_err)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(material, m)?)?;
    m.add_function(wrap_pyfunction!(material_names, m)?)?;
    m.add_function(wrap_pyfunction!(validate_material, m)?)?;
    m.add_function(wrap_pyfunction!(water, m)?)?;
    m.add_function(wrap_pyfunction!(hamaker_constant, m)?)?;
    m.add_function(wrap_pyfunction!(profile, m)?)?;
    m.add_function(wrap_pyfunction!(save_profile, m)?)?;
    Ok(())
}
