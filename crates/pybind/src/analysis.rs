//! The analysis layer for Python (`colloidem.analysis`): contact graphs of arrays or of a
//! live simulation, slab profiles, solid fractions, backwash efficiency, the event log,
//! mean-squared displacements, diffusion coefficients, collector efficiencies and the
//! single-collector deposition run.
//! Conversion only; the physics is in `colloidem_core::analysis`.

use colloidem_core::Vec3;
use colloidem_core::analysis::{
    self, BondRules, Clusters, ContactGraph, EventKind, SlabSpec, State, VolumeMethod,
};
use colloidem_core::domain::Domain;
use colloidem_core::simulation::Simulation;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::fluid::walls_from_json;
use crate::{parse, py_err, vec3s};

fn index_pairs(pairs: impl Iterator<Item = [i64; 2]>) -> Array2<i64> {
    let rows: Vec<[i64; 2]> = pairs.collect();
    let mut a = Array2::zeros((rows.len(), 2));
    for (k, r) in rows.iter().enumerate() {
        a[[k, 0]] = r[0];
        a[[k, 1]] = r[1];
    }
    a
}

/// The graph and its clusters as a dict of numpy arrays.
fn graph_dict<'py>(
    py: Python<'py>,
    graph: ContactGraph,
    clusters: Clusters,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let z = analysis::coordination(&graph);
    d.set_item(
        "pairs",
        index_pairs(graph.pairs.iter().map(|p| [p[0] as i64, p[1] as i64])).into_pyarray(py),
    )?;
    d.set_item("gaps", graph.gaps.into_pyarray(py))?;
    d.set_item("distances", graph.distances.into_pyarray(py))?;
    d.set_item(
        "wall_pairs",
        index_pairs(
            graph
                .walls
                .iter()
                .map(|b| [b.particle as i64, b.wall as i64]),
        )
        .into_pyarray(py),
    )?;
    d.set_item(
        "wall_gaps",
        graph
            .walls
            .iter()
            .map(|b| b.gap)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item("coordination", z.into_pyarray(py))?;
    d.set_item("clusters", clusters.label.into_pyarray(py))?;
    let (labels, sizes): (Vec<u64>, Vec<i64>) =
        clusters.sizes.iter().map(|&(l, s)| (l, s as i64)).unzip();
    d.set_item("cluster_labels", labels.into_pyarray(py))?;
    d.set_item("cluster_sizes", sizes.into_pyarray(py))?;
    d.set_item("attached", clusters.attached.into_pyarray(py))?;
    Ok(d)
}

fn domain_from_json(json: &str) -> PyResult<Domain> {
    let d: Domain = parse("domain", json)?;
    Domain::new(d.lo, d.hi, d.periodic).map_err(py_err)
}

/// Contact graph of arrays: `positions` (N, 3) m, `radii` (N,) m, the box (JSON), walls (JSON list), one bond gap for pairs and
/// one for walls (m, default 0 = touching or overlapping), optional ids (default 0..N).
#[pyfunction]
#[pyo3(signature = (positions, radii, domain, walls, bond_gap, wall_gap, ids=None))]
#[allow(clippy::too_many_arguments)]
fn contacts<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'_, f64>,
    radii: PyReadonlyArray1<'_, f64>,
    domain: &str,
    walls: &str,
    bond_gap: Option<f64>,
    wall_gap: Option<f64>,
    ids: Option<PyReadonlyArray1<'_, u64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let x = vec3s(&positions, "positions")?;
    let r = radii.as_slice()?.to_vec();
    let domain = domain_from_json(domain)?;
    let walls = walls_from_json(walls)?;
    let n = x.len();
    let ids: Vec<u64> = match ids {
        Some(a) => a.as_slice()?.to_vec(),
        None => (0..n as u64).collect(),
    };
    let mut sorted = ids.clone();
    sorted.sort_unstable();
    if sorted.windows(2).any(|w| w[0] == w[1]) {
        return Err(PyValueError::new_err("ids must be distinct"));
    }
    let bond = bond_gap.unwrap_or(0.0);
    let rules = BondRules::uniform(walls.len(), bond, wall_gap.unwrap_or(bond)).map_err(py_err)?;
    let species = vec![0u16; n];
    let state = State {
        domain: &domain,
        ids: &ids,
        species: &species,
        positions: &x,
        radii: &r,
        walls: &walls,
    };
    let (graph, clusters) = py
        .detach(|| {
            let g = analysis::contact_graph(&state, &rules)?;
            let c = analysis::clusters(&ids, &g)?;
            Ok((g, c))
        })
        .map_err(py_err)?;
    graph_dict(py, graph, clusters)
}

fn live_graph(
    sim: &Simulation,
    bond_gap: Option<f64>,
    wall_gap: Option<f64>,
) -> PyResult<(ContactGraph, Clusters)> {
    colloidem_run::run::live_graph(sim, bond_gap, wall_gap).map_err(py_err)
}

/// The contact graph of a live simulation as a dict (clusters labelled by particle id).
pub(crate) fn simulation_contacts<'py>(
    py: Python<'py>,
    sim: &Simulation,
    bond_gap: Option<f64>,
    wall_gap: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let (g, c) = live_graph(sim, bond_gap, wall_gap)?;
    graph_dict(py, g, c)
}

/// Every event so far as a dict of arrays (`kind` as codes, `kinds` the names).
pub(crate) fn simulation_events<'py>(
    py: Python<'py>,
    sim: &Simulation,
) -> PyResult<Bound<'py, PyDict>> {
    let events = sim.events().map_or(&[][..], |e| e.events());
    let d = PyDict::new(py);
    d.set_item(
        "time",
        events
            .iter()
            .map(|e| e.time)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "step",
        events
            .iter()
            .map(|e| e.step)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "kind",
        events
            .iter()
            .map(|e| e.kind.code())
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "particle",
        events
            .iter()
            .map(|e| e.particle as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "other",
        events
            .iter()
            .map(|e| e.other)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "gap",
        events
            .iter()
            .map(|e| e.gap.unwrap_or(f64::NAN))
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "partner",
        events
            .iter()
            .map(|e| e.partner)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "partner_time",
        events
            .iter()
            .map(|e| e.partner_time.unwrap_or(f64::NAN))
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item("kinds", event_kinds())?;
    Ok(d)
}

/// Names of the event kinds in code order.
#[pyfunction]
fn event_kinds() -> Vec<&'static str> {
    EventKind::ALL.iter().map(|k| k.name()).collect()
}

/// Slab profiles along `axis` from `lo` to `hi` (m) in slabs of `width` (m) over the
/// cross-section `area` (m², default the domain's): contact pairs (M, 2) and the
/// coordination of each particle from a contact graph.
#[pyfunction]
#[pyo3(signature = (positions, radii, domain, pairs, coordination, axis, lo, hi, width, area=None))]
#[allow(clippy::too_many_arguments)]
fn slab_profiles<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'_, f64>,
    radii: PyReadonlyArray1<'_, f64>,
    domain: &str,
    pairs: PyReadonlyArray2<'_, i64>,
    coordination: PyReadonlyArray1<'_, u32>,
    axis: usize,
    lo: f64,
    hi: f64,
    width: f64,
    area: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let x = vec3s(&positions, "positions")?;
    let domain = domain_from_json(domain)?;
    let p = pairs.as_array();
    if p.ncols() != 2 && !p.is_empty() {
        return Err(PyValueError::new_err(format!(
            "pairs must have shape (M, 2), got {:?}",
            p.shape()
        )));
    }
    let n = x.len() as i64;
    let mut list = Vec::with_capacity(p.nrows());
    for r in p.rows() {
        if r[0] < 0 || r[1] < 0 || r[0] >= n || r[1] >= n {
            return Err(PyValueError::new_err(format!(
                "pairs: ({}, {}) is not a pair of particle indices 0..{n}",
                r[0], r[1]
            )));
        }
        list.push([r[0] as u32, r[1] as u32]);
    }
    let spec = SlabSpec {
        axis,
        lo,
        hi,
        width,
        area,
    };
    let prof = analysis::slab_profiles(
        &domain,
        &x,
        radii.as_slice()?,
        &list,
        coordination.as_slice()?,
        &spec,
    )
    .map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("centre", prof.centre.into_pyarray(py))?;
    d.set_item("lower", prof.lower.into_pyarray(py))?;
    d.set_item("upper", prof.upper.into_pyarray(py))?;
    d.set_item("contact_distance", prof.contact_distance.into_pyarray(py))?;
    d.set_item("coordination", prof.coordination.into_pyarray(py))?;
    d.set_item("solid_fraction", prof.solid_fraction.into_pyarray(py))?;
    let count = |v: Vec<usize>| v.into_iter().map(|c| c as i64).collect::<Vec<_>>();
    d.set_item("n_contacts", count(prof.n_contacts).into_pyarray(py))?;
    d.set_item("n_particles", count(prof.n_particles).into_pyarray(py))?;
    Ok(d)
}

/// Solid fraction of the box [lo, hi] (m) and the method used ("slab" or "box").
#[pyfunction]
#[pyo3(signature = (positions, radii, lo, hi, domain=None))]
fn solid_fraction(
    positions: PyReadonlyArray2<'_, f64>,
    radii: PyReadonlyArray1<'_, f64>,
    lo: [f64; 3],
    hi: [f64; 3],
    domain: Option<&str>,
) -> PyResult<(f64, String)> {
    let x = vec3s(&positions, "positions")?;
    let domain = domain.map(domain_from_json).transpose()?;
    let (phi, method) = analysis::solid_fraction(
        &x,
        radii.as_slice()?,
        &Vec3::from(lo),
        &Vec3::from(hi),
        domain.as_ref(),
    )
    .map_err(py_err)?;
    let method = match method {
        VolumeMethod::Slab(axis) => format!("slab along axis {axis}"),
        VolumeMethod::Box => "box".to_string(),
    };
    Ok((phi, method))
}

/// η = 1 − N(t)/N(0) of a series of attached counts.
#[pyfunction]
fn backwash_efficiency(n_attached: PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    analysis::backwash_efficiency(n_attached.as_slice()?).map_err(py_err)
}

/// Positions of shape (frames, particles, 3) as one frame after the other, with the
/// particle count.
fn trajectories(a: &PyReadonlyArray3<'_, f64>) -> PyResult<(Vec<Vec3>, usize)> {
    let view = a.as_array();
    let shape = view.shape();
    if shape[2] != 3 {
        return Err(PyValueError::new_err(format!(
            "positions must have shape (frames, particles, 3), got {shape:?}"
        )));
    }
    let x = view
        .outer_iter()
        .flat_map(|frame| {
            frame
                .outer_iter()
                .map(|r| Vec3::new(r[0], r[1], r[2]))
                .collect::<Vec<_>>()
        })
        .collect();
    Ok((x, shape[1]))
}

/// Mean-squared displacement per axis (m²), one row per lag (frames).
#[pyfunction]
#[pyo3(signature = (positions, lags, domain=None))]
fn msd<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray3<'_, f64>,
    lags: Vec<usize>,
    domain: Option<&str>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (x, n) = trajectories(&positions)?;
    let domain = domain.map(domain_from_json).transpose()?;
    let m = analysis::msd(&x, n, &lags, domain.as_ref()).map_err(py_err)?;
    let mut a = Array2::zeros((m.len(), 3));
    for (k, row) in m.iter().enumerate() {
        for c in 0..3 {
            a[[k, c]] = row[c];
        }
    }
    Ok(a.into_pyarray(py))
}

/// D fitted to the MSD over `lags`, summing `axes`: a dict of coefficient, std_error,
/// intercept, groups.
#[pyfunction]
#[pyo3(signature = (positions, frame_dt, lags, axes, domain=None))]
fn diffusion_coefficient<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray3<'_, f64>,
    frame_dt: f64,
    lags: Vec<usize>,
    axes: Vec<usize>,
    domain: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let (x, n) = trajectories(&positions)?;
    let domain = domain.map(domain_from_json).transpose()?;
    let fit = analysis::diffusion_coefficient(&x, n, frame_dt, &lags, &axes, domain.as_ref())
        .map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("coefficient", fit.coefficient)?;
    d.set_item("std_error", fit.std_error)?;
    d.set_item("intercept", fit.intercept)?;
    d.set_item("groups", fit.groups)?;
    Ok(d)
}

/// Single-collector efficiency (η, lower, upper) with the Wilson interval.
#[pyfunction]
#[pyo3(signature = (attached, released, area_ratio=1.0, confidence=0.95))]
fn collector_efficiency(
    attached: u64,
    released: u64,
    area_ratio: f64,
    confidence: f64,
) -> PyResult<(f64, f64, f64)> {
    let e = analysis::collector_efficiency(attached, released, area_ratio, confidence)
        .map_err(py_err)?;
    Ok((e.eta, e.lower, e.upper))
}

/// Single-collector deposition by Brownian trajectories in Happel's cell
/// (`colloidem_core::analysis::collector`): a dict of the counts, the area ratio and the
/// release radius of each particle that reached the collector.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn collector_deposit<'py>(
    py: Python<'py>,
    collector_radius: f64,
    porosity: f64,
    approach_velocity: f64,
    particle_radius: f64,
    particle_density: f64,
    fluid_density: f64,
    viscosity: f64,
    temperature: f64,
    gravity: f64,
    released: usize,
    release_radius: f64,
    dt: f64,
    max_time: f64,
    seed: u64,
    wall_mobility: String,
    hamaker: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let setup = analysis::Deposition {
        collector_radius,
        porosity,
        approach_velocity,
        particle_radius,
        particle_density,
        fluid_density,
        viscosity,
        temperature,
        gravity,
        released,
        release_radius,
        dt,
        max_time,
        seed,
        wall_mobility: wall_mobility.try_into().map_err(py_err)?,
        hamaker,
    };
    let c = py.detach(|| analysis::deposit(&setup)).map_err(py_err)?;
    let d = PyDict::new(py);
    d.set_item("released", c.released)?;
    d.set_item("reached", c.reached)?;
    d.set_item("passed", c.passed)?;
    d.set_item("remaining", c.remaining)?;
    d.set_item("steps", c.steps)?;
    d.set_item("area_ratio", c.area_ratio)?;
    d.set_item("reached_from", c.reached_from)?;
    Ok(d)
}

/// Deposition onto the walls of a plane channel by Brownian trajectories
/// (`colloidem_core::analysis::channel`): a dict of the counts, the inlet flux, the x of
/// each deposit, and per bin of `edges` (m) the local Sherwood number, its standard error
/// and the Lévêque value.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn channel_deposit<'py>(
    py: Python<'py>,
    height: f64,
    length: f64,
    mean_velocity: f64,
    particle_radius: f64,
    particle_density: f64,
    viscosity: f64,
    temperature: f64,
    released: usize,
    dt: f64,
    max_time: f64,
    seed: u64,
    edges: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let setup = analysis::ChannelDeposition {
        height,
        length,
        mean_velocity,
        particle_radius,
        particle_density,
        viscosity,
        temperature,
        released,
        dt,
        max_time,
        seed,
    };
    let ascending = |e: &[f64]| e[0].partial_cmp(&e[1]) == Some(std::cmp::Ordering::Less);
    if edges.len() < 2 || !edges.windows(2).all(ascending) {
        return Err(PyValueError::new_err(format!(
            "edges: give at least two ascending bin edges in m, got {edges:?}"
        )));
    }
    let c = py
        .detach(|| analysis::deposit_in_channel(&setup))
        .map_err(py_err)?;
    let bins = analysis::channel::sherwood(&setup, &c, &edges);
    let d = PyDict::new(py);
    d.set_item("released", c.released)?;
    d.set_item("reached", c.reached)?;
    d.set_item("passed", c.passed)?;
    d.set_item("remaining", c.remaining)?;
    d.set_item("steps", c.steps)?;
    d.set_item("inlet_flux", c.inlet_flux)?;
    d.set_item("diffusivity", setup.diffusivity())?;
    d.set_item("shear_rate", setup.shear_rate())?;
    d.set_item("deposited_at", c.deposited_at)?;
    d.set_item("x", bins.iter().map(|b| b.0).collect::<Vec<_>>())?;
    d.set_item("sherwood", bins.iter().map(|b| b.1).collect::<Vec<_>>())?;
    d.set_item(
        "sherwood_error",
        bins.iter().map(|b| b.2).collect::<Vec<_>>(),
    )?;
    let leveque: Vec<f64> = bins.iter().map(|b| setup.leveque_sherwood(b.0)).collect();
    d.set_item("leveque", leveque)?;
    Ok(d)
}

/// The Wilson score interval (lower, upper) of k/n at z standard deviations.
#[pyfunction]
fn wilson_interval(k: u64, n: u64, z: f64) -> PyResult<(f64, f64)> {
    analysis::wilson_interval(k, n, z).map_err(py_err)
}

/// Adds the analysis functions to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(contacts, m)?)?;
    m.add_function(wrap_pyfunction!(slab_profiles, m)?)?;
    m.add_function(wrap_pyfunction!(solid_fraction, m)?)?;
    m.add_function(wrap_pyfunction!(backwash_efficiency, m)?)?;
    m.add_function(wrap_pyfunction!(msd, m)?)?;
    m.add_function(wrap_pyfunction!(diffusion_coefficient, m)?)?;
    m.add_function(wrap_pyfunction!(collector_efficiency, m)?)?;
    m.add_function(wrap_pyfunction!(wilson_interval, m)?)?;
    m.add_function(wrap_pyfunction!(collector_deposit, m)?)?;
    m.add_function(wrap_pyfunction!(channel_deposit, m)?)?;
    m.add_function(wrap_pyfunction!(event_kinds, m)?)?;
    Ok(())
}
