//! The fluid solver for Python (`colloidem._core.Fluid`) and its attachment to a
//! simulation as a two-way coupling.

use colloidem_core::simulation::WallSpec;
use colloidem_core::walls::Wall;
use colloidem_fluid::solver::{FluidConfig, FluidSolver, Schedule};
use numpy::ndarray::{Array3, Array4};
use numpy::{IntoPyArray, PyArray3, PyArray4};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::{parse, py_err, to_json};

/// A fluid solver; `None` once it has been attached to a simulation.
#[pyclass(name = "Fluid", module = "colloidem._core")]
pub struct PyFluid {
    pub(crate) solver: Option<FluidSolver>,
}

impl PyFluid {
    fn solver(&self) -> PyResult<&FluidSolver> {
        self.solver.as_ref().ok_or_else(|| {
            PyValueError::new_err("this fluid is attached to a simulation; read it there")
        })
    }

    fn solver_mut(&mut self) -> PyResult<&mut FluidSolver> {
        self.solver.as_mut().ok_or_else(|| {
            PyValueError::new_err("this fluid is attached to a simulation; step it there")
        })
    }

    fn dims(&self) -> PyResult<(usize, usize, usize)> {
        let c = self.solver()?.grid().cells;
        Ok((c[0], c[1], c[2]))
    }
}

/// Builds walls from their JSON specifications.
pub(crate) fn walls_from_json(walls: &str) -> PyResult<Vec<Wall>> {
    let specs: Vec<WallSpec> = parse("walls", walls)?;
    specs
        .into_iter()
        .map(|w| Wall::new(w.name, w.shape).map_err(py_err))
        .collect()
}

#[pymethods]
impl PyFluid {
    #[new]
    fn new(config: &str, walls: &str) -> PyResult<Self> {
        let cfg: FluidConfig = parse("fluid configuration", config)?;
        let walls = walls_from_json(walls)?;
        Ok(Self {
            solver: Some(FluidSolver::new(cfg, &walls).map_err(py_err)?),
        })
    }

    fn solve_steady(
        &mut self,
        py: Python<'_>,
        tol: f64,
        max_iterations: usize,
    ) -> PyResult<String> {
        let solver = self.solver_mut()?;
        let report = crate::interrupt::interruptible(py, |stop| {
            solver.solve_steady_unless(tol, max_iterations, stop)
        })?
        .map_err(py_err)?;
        to_json(&report)
    }

    fn step(&mut self, py: Python<'_>, dt: f64, time: f64) -> PyResult<String> {
        let solver = self.solver_mut()?;
        let report = py.detach(|| solver.step(dt, time)).map_err(py_err)?;
        to_json(&report)
    }

    fn velocity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray4<f64>>> {
        let (nx, ny, nz) = self.dims()?;
        let u = self.solver()?.cell_velocity();
        let a = Array4::from_shape_fn((nx, ny, nz, 3), |(i, j, k, c)| u[(i * ny + j) * nz + k][c]);
        Ok(a.into_pyarray(py))
    }

    fn pressure<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let (nx, ny, nz) = self.dims()?;
        let p = self.solver()?.pressure().to_vec();
        Ok(Array3::from_shape_vec((nx, ny, nz), p)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py))
    }

    fn voidage<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let (nx, ny, nz) = self.dims()?;
        let v = self.solver()?.voidage().to_vec();
        Ok(Array3::from_shape_vec((nx, ny, nz), v)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py))
    }

    fn solid<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<bool>>> {
        let (nx, ny, nz) = self.dims()?;
        let s = self.solver()?.solid().to_vec();
        Ok(Array3::from_shape_vec((nx, ny, nz), s)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py))
    }

    fn pressure_drop(&self) -> PyResult<f64> {
        Ok(self.solver()?.pressure_drop())
    }

    fn superficial_velocity(&self) -> PyResult<f64> {
        Ok(self.solver()?.superficial_velocity())
    }
}

/// The automatic coupling interval (DEM steps per fluid step) of a fluid (configuration
/// JSON) at the DEM step `dt` (s), `colloidem_fluid::coupling::automatic_interval`.
#[pyfunction]
pub(crate) fn automatic_interval(config: &str, dt: f64) -> PyResult<u64> {
    let cfg: FluidConfig = parse("fluid configuration", config)?;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(PyValueError::new_err(format!(
            "dt = {dt:e} s is out of range: valid is > 0 s"
        )));
    }
    Ok(colloidem_fluid::coupling::automatic_interval(&cfg, dt))
}

/// A checked schedule of knots `times` (s) and `values`.
fn schedule(times: Vec<f64>, values: Vec<f64>) -> PyResult<Schedule> {
    Schedule::new(times, values).map_err(py_err)
}

/// The value at `t` (s) of the piecewise-linear schedule (`Schedule::value`).
#[pyfunction]
pub(crate) fn schedule_value(times: Vec<f64>, values: Vec<f64>, t: f64) -> PyResult<f64> {
    Ok(schedule(times, values)?.value(t))
}

/// ∫ value dt over [a, b] (s) of the schedule (`Schedule::integral`).
#[pyfunction]
pub(crate) fn schedule_integral(
    times: Vec<f64>,
    values: Vec<f64>,
    a: f64,
    b: f64,
) -> PyResult<f64> {
    Ok(schedule(times, values)?.integral(a, b))
}
