//! Two-way CFD-DEM coupling (SPEC §5): the finite-volume fluid as a
//! [`colloidem_core::flow::FluidCoupling`].
//!
//! Every `every` DEM steps ([`FluidCoupling::exchange`]):
//! 1. the particles' solid volume (hydrodynamic radii) goes to the cells by the chosen
//!    void-fraction method, ε = 1 − V_s/V_cell floored at `min_voidage`, optionally
//!    smoothed conservatively over `smoothing_length`;
//! 2. each particle's drag coefficient β_i = |F_d|/|u_f − u_p| follows from the drag law
//!    at its interpolated ε and fluid velocity;
//! 3. β_i and β_i u_p,i are deposited to the cells with the interpolation weights,
//!    giving K_pf = Σβ_i/V_cell and the β-weighted ⟨u_p⟩, and the fluid advances by
//!    `every`·Δt_DEM with the semi-implicit exchange R_pf = K_pf (u_f − ⟨u_p⟩);
//! 4. the new fluid velocity and pressure gradient at each particle are held.
//!
//! At every DEM step ([`FluidCoupling::add_forces`]) a particle feels the drag of the
//! held fluid fields at its current position and velocity, F = β_i (u_f,i − u_p) − V_p ∇p_i
//! (recomputed per step from the grid fields, so insertion, deletion and reordering of
//! particles between exchanges are harmless). Because deposition uses the adjoint
//! weights of the interpolation, Σ_i β_i (u_f,i − u_p,i) equals the exchange
//! Σ_c K_c V_c (u_c − ⟨u_p⟩_c) the fluid received, to round-off, at the exchange step.

use std::f64::consts::PI;

use colloidem_core::Vec3;
use colloidem_core::error::{Check, Result};
use colloidem_core::flow::{CouplingView, FluidCoupling, FluidObservables};
use serde::{Deserialize, Serialize};

use crate::drag::{DragLaw, drag, pressure_gradient_force};
use crate::interpolate::{deposit, deposit_vec, trilinear, trilinear_vec};
use crate::solver::FluidSolver;
use crate::voidage::{VoidageMethod, smooth, smooth_vec, solid_volume, voidage_from_solid};

/// Coupling settings (Python `cd.Coupling`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingConfig {
    /// DEM steps per fluid step.
    pub every: u64,
    /// Drag law.
    pub drag: DragLaw,
    /// Void-fraction method.
    pub voidage: VoidageMethod,
    /// Smallest void fraction of a cell (0.1 for permeable microgels, SPEC §1.4).
    pub min_voidage: f64,
    /// Conservative smoothing length of voidage and exchange fields, m (None: off).
    pub smoothing_length: Option<f64>,
}

/// The fluid solver coupled to the particles.
pub struct CoupledFluid {
    solver: FluidSolver,
    config: CouplingConfig,
    dt_dem: f64,
    density: f64,
    // per-cell scratch
    solid: Vec<f64>,
    eps: Vec<f64>,
    exchange: Vec<f64>,
    momentum: Vec<Vec3>,
    particle_velocity: Vec<Vec3>,
    grad_p: Vec<Vec3>,
    // per particle, at the exchange
    beta: Vec<f64>,
    scratch_beta_v: Vec<Vec3>,
    last_exchange: Vec3,
    dropped_volume: f64,
}

impl CoupledFluid {
    /// Couples `solver` (fluid density `density`, kg/m³) to a DEM stepping at `dt_dem` (s).
    pub fn new(
        solver: FluidSolver,
        config: CouplingConfig,
        dt_dem: f64,
        density: f64,
    ) -> Result<Self> {
        if config.every == 0 {
            return Err(colloidem_core::Error::Invalid {
                parameter: "coupling.every".into(),
                reason: "must be at least 1 DEM step".into(),
            });
        }
        Check::new("coupling.min_voidage", "1", config.min_voidage).between_open(0.0, 1.0)?;
        if let Some(l) = config.smoothing_length {
            Check::new("coupling.smoothing_length", "m", l).positive()?;
        }
        Check::new("dt", "s", dt_dem).positive()?;
        let n = solver.grid().len();
        Ok(Self {
            solver,
            config,
            dt_dem,
            density: Check::new("fluid density", "kg/m^3", density).positive()?,
            solid: vec![0.0; n],
            eps: vec![1.0; n],
            exchange: vec![0.0; n],
            momentum: vec![Vec3::zeros(); n],
            particle_velocity: vec![Vec3::zeros(); n],
            grad_p: vec![Vec3::zeros(); n],
            beta: Vec::new(),
            scratch_beta_v: Vec::new(),
            last_exchange: Vec3::zeros(),
            dropped_volume: 0.0,
        })
    }

    /// The fluid solver.
    pub fn solver(&self) -> &FluidSolver {
        &self.solver
    }

    /// Solid volume (m³) the minimum-voidage floor removed at the last exchange (the floor
    /// is where exact volume conservation is given up, by design: permeable gels).
    pub fn dropped_volume(&self) -> f64 {
        self.dropped_volume
    }

    /// Total momentum exchange rate Σ_c K_c V_c (u_c − ⟨u_p⟩_c) given to the fluid at the
    /// last exchange (N), for momentum-balance checks.
    pub fn last_exchange(&self) -> Vec3 {
        self.last_exchange
    }

    /// Drag coefficient β (N s/m) and fluid velocity at particle `i`.
    fn particle_drag(&self, view: &CouplingView<'_>, i: usize) -> (f64, Vec3) {
        let grid = self.solver.grid();
        let x = &view.x[i];
        let u_f = trilinear_vec(grid, self.solver.cell_velocity(), x);
        let eps = trilinear(grid, &self.eps, x).clamp(self.config.min_voidage, 1.0);
        let d = 2.0 * view.hydrodynamic_radius[i];
        (
            drag(
                self.config.drag,
                d,
                eps,
                &u_f,
                &view.v[i],
                self.density,
                view.viscosity,
            )
            .1,
            u_f,
        )
    }
}

impl FluidCoupling for CoupledFluid {
    fn exchange(&mut self, view: &CouplingView<'_>, time: f64) -> Result<()> {
        let grid = self.solver.grid().clone();
        let blocked = self.solver.solid().to_vec();
        solid_volume(
            &grid,
            self.config.voidage,
            view.x,
            view.hydrodynamic_radius,
            &mut self.solid,
        )?;
        if let Some(l) = self.config.smoothing_length {
            smooth(&grid, &mut self.solid, l, &blocked)?;
        }
        self.dropped_volume =
            voidage_from_solid(&grid, &self.solid, self.config.min_voidage, &mut self.eps)?;
        let beta: Vec<f64> = (0..view.x.len())
            .map(|i| self.particle_drag(view, i).0)
            .collect();
        self.beta = beta;
        let v_cell = grid.cell_volume();
        deposit(&grid, view.x, &self.beta, &mut self.exchange);
        self.scratch_beta_v.clear();
        self.scratch_beta_v
            .extend(view.v.iter().zip(&self.beta).map(|(v, b)| v * *b));
        deposit_vec(&grid, view.x, &self.scratch_beta_v, &mut self.momentum);
        if let Some(l) = self.config.smoothing_length {
            // conservative: Σ β and Σ β u_p are unchanged, so momentum still balances
            smooth(&grid, &mut self.exchange, l, &blocked)?;
            smooth_vec(&grid, &mut self.momentum, l, &blocked)?;
        }
        for c in 0..grid.len() {
            let b = self.exchange[c];
            self.particle_velocity[c] = if b > 0.0 {
                self.momentum[c] / b
            } else {
                Vec3::zeros()
            };
            self.exchange[c] = b / v_cell;
        }
        self.solver
            .set_particle_fields(&self.eps, &self.exchange, &self.particle_velocity)?;
        self.solver
            .step(self.config.every as f64 * self.dt_dem, time)?;
        self.solver.pressure_gradient_into(&mut self.grad_p);
        let u = self.solver.cell_velocity();
        self.last_exchange = (0..grid.len())
            .map(|c| (u[c] - self.particle_velocity[c]) * (self.exchange[c] * v_cell))
            .sum();
        Ok(())
    }

    fn add_forces(&self, view: &CouplingView<'_>, force: &mut [Vec3], torque: &mut [Vec3]) {
        let grid = self.solver.grid();
        for i in 0..view.x.len() {
            let a = view.hydrodynamic_radius[i];
            let volume = 4.0 / 3.0 * PI * a.powi(3);
            let (beta, u_f) = self.particle_drag(view, i);
            let grad_p = trilinear_vec(grid, &self.grad_p, &view.x[i]);
            force[i] += beta * (u_f - view.v[i]) + pressure_gradient_force(volume, &grad_p);
            torque[i] -= 8.0 * PI * view.viscosity * a.powi(3) * view.w[i];
        }
    }

    fn interval(&self) -> u64 {
        self.config.every
    }

    fn observables(&self) -> Option<FluidObservables> {
        let solid = self.solver.solid();
        let (sum, n) = self
            .solver
            .voidage()
            .iter()
            .zip(solid)
            .filter(|(_, s)| !**s)
            .fold((0.0, 0usize), |(a, n), (e, _)| (a + e, n + 1));
        Some(FluidObservables {
            pressure_drop: self.solver.pressure_drop(),
            superficial_velocity: self.solver.superficial_velocity(),
            mean_voidage: if n > 0 { sum / n as f64 } else { 1.0 },
        })
    }
}
