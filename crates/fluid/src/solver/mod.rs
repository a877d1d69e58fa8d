//! The finite-volume solver of the volume-averaged incompressible Navier–Stokes
//! equations (SPEC §5) on the structured grid of [`crate::grid`].
//!
//! # Equations (SPEC §5)
//! With ε the fluid volume fraction, u the **interstitial** fluid velocity (εu is the
//! superficial velocity), p the pressure, ν = η/ρ_f:
//!
//! ```text
//! ∂(εu)/∂t + ∇·(ε u u) = −ε ∇p/ρ_f + ν ∇²u − K_pf (u − ⟨u_p⟩)/ρ_f − β u + ε f/ρ_f
//! ∂ε/∂t + ∇·(ε u) = 0
//! ```
//! - K_pf (kg m⁻³ s⁻¹) is the particles' momentum-exchange coefficient per cell and
//!   ⟨u_p⟩ their mean velocity (SPEC §5 R_pf = K_pf (u_f − ⟨u_p⟩)); the K_pf u part is
//!   implicit, the K_pf ⟨u_p⟩ part explicit ("semi-implicit").
//! - β = ν/k is the Darcy sink S_m = −(ν/k) u of porous zones, k = thickness/R
//!   (SPEC §5 "Porous membrane zone"); a cell partly inside a zone gets β in proportion
//!   to the shared volume, so ∫β dx = ν R across the zone exactly.
//! - The viscous term is SPEC §5's ∇·τ, τ = ν(∇u + ∇uᵀ), in its Laplacian form ν∇²u:
//!   the ∇(∇·u) part vanishes where ε is uniform and is dropped (standard textbook form,
//!   as SPEC §5 leaves it open); it is applied to the interstitial velocity.
//! - f is an optional body force (N/m³), entering like −∇p (driving gradient of a
//!   periodic channel, ρ_f g).
//!
//! # Discretisation
//! - Staggered (MAC) grid: p, ε, K_pf, ⟨u_p⟩, β at cell centres; u_a on the faces normal
//!   to a. Face values of ε, K_pf, β are the means of the two adjacent cells. Mass is
//!   conserved in the discrete form Σ_faces A ε_f u_f + V (ε^{n+1} − ε^n)/Δt = 0 per cell.
//! - Viscous term: second-order central differences. No-slip walls at half a cell from
//!   a tangential velocity use the quadratic closure u_ghost = −2u₀ + u₁/3 (second order at
//!   the wall, exact for plane Poiseuille), split into an implicit diagonal and a deferred
//!   explicit coupling so every matrix stays symmetric positive definite;
//!   `SolverSettings::second_order_walls = false` gives OpenFOAM's half-cell linear
//!   closure. A face next to the edge of a solid block sees the block's zero normal
//!   velocity at distance h.
//! - Convection ∇·(εuu): conservative central scheme on the staggered control volumes,
//!   mass fluxes averaged from the main-grid fluxes A ε u, explicit (old time level).
//!   Its stability bound Δt ≤ ν/|u|² ([`FluidSolver::convective_time_step`]) is far
//!   above the coupling interval in filtration (Re ≤ 0.1), but not in the backwash's
//!   pore at 450 mm/s (about 0.4 µs against the 2 µs interval); a longer step is split
//!   into equal substeps within the bound.
//! - Boundaries: a velocity inlet fixes ε u·n on its open faces (uniform) and zero
//!   tangential velocity; pressure inlets/outlets fix p on the face (half a cell from
//!   the first pressure node) with zero normal gradient of the velocity where the fluid
//!   leaves; where it enters (a backwash through the outlet, a TMP inlet) the fluid comes
//!   from rest, so with convection p_b is its total pressure (static p_b − ½ρu_n²,
//!   OpenFOAM's `totalPressure`) and it brings no tangential velocity. Without this the
//!   inflow brings its kinetic energy in for free and the backwash's jet through the
//!   pore grew without bound at 450 mm/s (about 0.1 ms after the step). Other bounded
//!   faces are no-slip walls; solid cells (centre inside a [`Wall`]) are no-slip
//!   obstacles.
//!
//! # Transient step: rotational incremental projection, implicit Euler
//! 1. Predictor, one SPD solve per component (implicit viscous, drag and Darcy terms;
//!    the boundary pressures of the previous step):
//!    `(ε^{n+1}/Δt + K/ρ + β − ν∇²) u* = ε^n u^n/Δt − ∇·(εuu)^n − ε^{n+1}∇p^n/ρ + K⟨u_p⟩/ρ + εf/ρ`.
//! 2. Pressure correction: u^{n+1} = u* − c ∇φ with c = ε/(ρ α), α = ε/Δt + K/ρ + β
//!    (the drag and Darcy terms are in the correction, so a stiff membrane is projected
//!    consistently); continuity gives the Poisson equation
//!    `∇·(ε c ∇φ) = ∇·(ε u*) + (ε^{n+1} − ε^n)/Δt`, with φ = p_b^{n+1} − p_b^n on the
//!    pressure boundaries (a scheduled TMP enters through the projection).
//! 3. Rotational pressure update (Timmermans et al. 1996; Guermond & Shen 2004):
//!    `p^{n+1} = p^n + φ − ρν (∇·(εu*) + ∂ε/∂t)/ε²`, which removes the viscous splitting
//!    error of the standard form (exactly in periodic flow), so that even ν Δt/h² ≫ 1
//!    converges to the steady state in a few tens of steps (`SolverSettings::rotational`).
//!    The fixed point of the scheme is the steady discrete problem in both forms.
//! 4. Boundary schedules are evaluated at the new time `time + dt`.
//!
//! # Steady solve: Schur-complement CG (Uzawa–CG) with Picard iterations
//! Each outer iteration solves the coupled linear problem `Ã u + Ĝ p = f̃`, `D̃ u = 0`
//! exactly (to tolerance) by conjugate gradients on the pressure Schur complement
//! `S = ρ Ĝᵀ Ã⁻¹ Ĝ` (SPD), with the Cahouet–Chabard preconditioner
//! `S⁻¹ ≈ ρν/(ε²V) + (∇·ε c∇)⁻¹` (Stokes part plus the drag/Darcy-weighted Laplacian),
//! every Ã⁻¹ an inner multigrid-PCG solve. Convection and the deferred wall coupling
//! are lagged (Picard) with a pseudo-time term ε/Δτ, Δτ = 10⁴ L²/ν, until the velocity
//! changes by less than `tol` (about a factor 10 per outer iteration). The lagged
//! convection limits the steady solve to small Reynolds numbers (Re ≲ 1, the studies
//! run at ≤ 0.1); a diverging outer iteration is reported as an error, and such steady
//! states are reached by transient steps instead.
//!
//! # Linear algebra (DESIGN "Performance plan")
//! Conjugate gradients preconditioned by a geometric multigrid V-cycle (aggregation
//! 2×2×2, re-discretisation-scaled Galerkin coarse operators, red–black Gauss–Seidel,
//! dense Cholesky on the coarsest level), for the pressure and for each momentum
//! component (or the diagonal when the viscous number νΔt/h² is below 0.5). All kernels
//! are rayon-parallel over slabs of grid planes; every reduction is summed in fixed
//! blocks, so results are bitwise identical for any thread count. The operator kernels
//! run over whole planes and rows without per-cell branches (`stencil`), and the
//! V-cycle of a thin box (the studies' chips: 10 cells along z, the fastest axis) runs
//! its levels with the longest axis innermost (`order`), the system and its vectors
//! staying in C order. Solves are warm-started (momentum from u^n, the pressure
//! increment from the previous one); operators are rebuilt only when Δt, ε or K_pf
//! change, their coarse levels by the next V-cycle that needs them; a step allocates
//! nothing (tested with a counting allocator). A step or steady solve runs inside the
//! current rayon pool (`rayon::scope`), so a caller outside the pool pays one hand-off
//! per step rather than one per kernel; grids below 16 384 elements run their loops on
//! one thread. Measured on the OpenFOAM icoFoam duct (tests/throughput.rs, 2-core Xeon
//! VM): 1.3e6 cell-updates/s at 131k cells and 8.3e5 at 1M on one thread, against
//! icoFoam's 3.4e5–5.2e5 and 1.1e5–1.2e5 (`benches/compare_openfoam.sh`).
//!
//! # For the coupling
//! - Pass ε, K_pf = Σ_i β_i / V_cell (kg m⁻³ s⁻¹) and ⟨u_p⟩ per cell (C order) to
//!   [`FluidSolver::set_particle_fields`] before each step; the fluid then feels
//!   −K_pf (u − ⟨u_p⟩) and the particles must get +β_i (u − u_p) each, so that the
//!   exchange balances when u is taken from the same cell field.
//! - [`FluidSolver::cell_velocity`] is the **interstitial** velocity u (what the drag
//!   laws of `crate::drag` take); the superficial velocity is ε u.
//! - [`FluidSolver::pressure_gradient`] is ∇p (Pa/m) for the particles' −V_p ∇p.
//! - The change of ε between steps enters continuity as ∂ε/∂t; call
//!   [`FluidSolver::reset_voidage_history`] after inserting or deleting particles.

// Axis loops `for a in 0..3` index several per-axis arrays at once; iterators would
// obscure them.
#![allow(clippy::needless_range_loop)]

mod cells;
mod cg;
mod config;
mod faces;
mod layout;
mod momentum;
mod multigrid;
pub(crate) mod order;
mod par;
mod porous;
mod pressure;
mod regions;
mod state;
mod steady;
mod stencil;
mod systems;
mod transient;

use std::sync::atomic::AtomicBool;

use colloidem_core::Vec3;
use colloidem_core::error::{Check, Error, Result};
use colloidem_core::flow::FluidState;
use colloidem_core::walls::Wall;
use rayon::prelude::*;

/// Most substeps one [`FluidSolver::step`] takes for the explicit convection's bound
/// before it reports the step as too long.
const MAX_SUBSTEPS: u32 = 1000;

pub use config::{
    Boundary, Face, FluidConfig, PorousZone, Schedule, SolverSettings, StepReport, uniform_grid,
};

use crate::grid::Grid;
use cg::{CgWork, Floating};
use faces::{FaceClasses, classify_faces};
use layout::Layout;
use momentum::ViscousParts;
use multigrid::Multigrid;

/// A velocity-inlet face of the staggered grid.
#[derive(Clone, Copy, Debug)]
struct InletFace {
    axis: usize,
    face: usize,
    cell: usize,
    bc: usize,
    /// +1 on a lower domain face, −1 on an upper one.
    sign: f64,
}

/// An unknown face on a domain face with a pressure condition.
#[derive(Clone, Copy, Debug)]
struct PressureFace {
    axis: usize,
    face: usize,
    cell: usize,
    bc: usize,
    /// +1 if the outward normal points along +axis.
    outward: f64,
}

/// One velocity component's system and scratch.
struct Momentum {
    mg: Multigrid,
    cg: CgWork,
    parts: ViscousParts,
    eps_f: Vec<f64>,
    eps_old_f: Vec<f64>,
    kup_f: Vec<f64>,
    coef: Vec<f64>,
    rhs: Vec<f64>,
    unew: Vec<f64>,
    y: Vec<f64>,
}

/// The pressure system and cell scratch.
struct PressureSys {
    mg: Multigrid,
    cg: CgWork,
    floating: Floating,
    rhs: Vec<f64>,
    pnew: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    d: Vec<f64>,
    sd: Vec<f64>,
    tmp: Vec<f64>,
}

/// What the face coefficients were last built for.
#[derive(Clone, Copy, Debug, PartialEq)]
enum CoefKey {
    Transient(u64),
    Steady(u64),
}

/// The finite-volume VANS solver. See the module documentation for the equations and
/// numerics.
pub struct FluidSolver {
    config: FluidConfig,
    lay: Layout,
    nu: f64,
    rho: f64,
    solid: Vec<bool>,
    eps: Vec<f64>,
    eps_old: Vec<f64>,
    kpf: Vec<f64>,
    kup: [Vec<f64>; 3],
    darcy: Vec<f64>,
    unknown: [Vec<bool>; 3],
    inlets: Vec<InletFace>,
    pfaces: Vec<PressureFace>,
    u: [Vec<f64>; 3],
    p: Vec<f64>,
    phi: Vec<f64>,
    ucell: Vec<Vec3>,
    mom: [Momentum; 3],
    pres: PressureSys,
    flux: [Vec<f64>; 3],
    pbc: [f64; 6],
    /// Boundary pressures of the last committed step (the predictor's; the increment
    /// to the new values is the Dirichlet value of φ).
    pbc_old: [f64; 6],
    flow_axis: usize,
    time: f64,
    steps: usize,
    coef_key: Option<CoefKey>,
    fields_dirty: bool,
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl FluidSolver {
    /// Builds the solver: validates the configuration, marks solid cells (cell centre
    /// inside any of `walls`), classifies the faces and assembles the constant parts of
    /// the operators. Faces that are neither inlet, outlet nor periodic are no-slip walls.
    ///
    /// Errors (each naming the parameter, unit and valid range, or the location): a grid
    /// axis with no cells (the cell larger than the domain), non-positive viscosity or
    /// density, a schedule with non-increasing times, a condition on a periodic face or
    /// two on one face, inlets without a pressure outlet, an inlet face entirely covered
    /// by solid cells, or solid cells that cut every path from an inlet to an outlet
    /// (reported with the blocked cross-section and the walls that close it), a porous
    /// zone outside the domain.
    ///
    /// The steps, in order (private modules of `solver`): the solid mask (`cells`), the
    /// face classes (`faces`), the pressure regions with the inlet checks (`regions`),
    /// the flow axis and Darcy sink (`porous`), the momentum and pressure systems
    /// (`systems`); then the boundary values at t = 0.
    pub fn new(config: FluidConfig, walls: &[Wall]) -> Result<Self> {
        config.validate()?;
        let g = &config.grid;
        let hv = g.spacing();
        let lay = Layout::new(
            g.cells,
            [hv.x, hv.y, hv.z],
            g.lo,
            g.periodic,
            &config.boundaries,
        );
        let nu = config.viscosity / config.density;
        let rho = config.density;
        let ncell = lay.ncell;

        let solid = cells::solid_cells(&lay, walls);
        let FaceClasses {
            unknown,
            inlets,
            pfaces,
        } = classify_faces(&lay, &config.boundaries, &solid);
        let floating = regions::pressure_regions(
            &lay,
            &config.boundaries,
            walls,
            &solid,
            &unknown,
            &inlets,
            &pfaces,
        )?;
        let flow_axis = porous::flow_axis(&config);
        let darcy = porous::darcy_sink(&config, &lay, nu, &solid, flow_axis)?;
        let mom = systems::momentum_systems(&lay, &unknown, &solid, &inlets, nu, &config.settings);
        let pres = systems::pressure_system(&lay, floating, config.settings.smoothing_sweeps);
        let flux = [0, 1, 2].map(|a| vec![0.0; lay.nface(a)]);
        let u = [0, 1, 2].map(|a| vec![0.0; lay.nface(a)]);
        let mut s = Self {
            lay,
            nu,
            rho,
            solid,
            eps: vec![1.0; ncell],
            eps_old: vec![1.0; ncell],
            kpf: vec![0.0; ncell],
            kup: [vec![0.0; ncell], vec![0.0; ncell], vec![0.0; ncell]],
            darcy,
            unknown,
            inlets,
            pfaces,
            u,
            p: vec![0.0; ncell],
            phi: vec![0.0; ncell],
            ucell: vec![Vec3::zeros(); ncell],
            mom,
            pres,
            flux,
            pbc: [0.0; 6],
            pbc_old: [0.0; 6],
            flow_axis: flow_axis.unwrap_or(0),
            time: 0.0,
            steps: 0,
            coef_key: None,
            fields_dirty: true,
            config,
        };
        s.update_boundary_values(0.0);
        s.pbc_old = s.pbc;
        Ok(s)
    }

    /// Sets the particle fields of every cell (C order, like the grid): the void fraction
    /// ε (0 < ε ≤ 1; 1 = clear fluid), the momentum-exchange coefficient K_pf ≥ 0
    /// (kg m⁻³ s⁻¹, Σ_i β_i / V_cell of the drag law) and the mean particle velocity
    /// ⟨u_p⟩ (m/s). The fluid then feels −K_pf (u_f − ⟨u_p⟩) per unit volume, with
    /// K_pf u_f implicit. Values in solid cells are ignored. The voidage change since the
    /// last step enters the next step's continuity equation as ∂ε/∂t; before the first
    /// step (and after [`FluidSolver::reset_voidage_history`]) there is no change.
    pub fn set_particle_fields(
        &mut self,
        voidage: &[f64],
        exchange: &[f64],
        particle_velocity: &[Vec3],
    ) -> Result<()> {
        let n = self.lay.ncell;
        for (name, len) in [
            ("voidage", voidage.len()),
            ("exchange", exchange.len()),
            ("particle_velocity", particle_velocity.len()),
        ] {
            if len != n {
                return Err(Error::Invalid {
                    parameter: name.into(),
                    reason: format!(
                        "{len} values given, the grid has {n} cells (one value per cell, C order)"
                    ),
                });
            }
        }
        // cheap tests first; a failing value gets its named, formatted error
        for c in 0..n {
            if self.solid[c] {
                continue;
            }
            let v = particle_velocity[c];
            if !(voidage[c] > 0.0 && voidage[c] <= 1.0) {
                Check::new(&format!("voidage[{c}]"), "1", voidage[c]).open_closed(0.0, 1.0)?;
            }
            if !(exchange[c].is_finite() && exchange[c] >= 0.0) {
                Check::new(&format!("exchange[{c}]"), "kg/(m^3 s)", exchange[c]).non_negative()?;
            }
            if !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()) {
                for a in 0..3 {
                    Check::new(&format!("particle_velocity[{c}].{}", AXES[a]), "m/s", v[a])
                        .finite()?;
                }
            }
        }
        for c in 0..n {
            let fluid = !self.solid[c];
            self.eps[c] = if fluid { voidage[c] } else { 1.0 };
            self.kpf[c] = if fluid { exchange[c] } else { 0.0 };
            for a in 0..3 {
                self.kup[a][c] = if fluid {
                    exchange[c] * particle_velocity[c][a]
                } else {
                    0.0
                };
            }
        }
        if self.steps == 0 {
            self.eps_old.copy_from_slice(&self.eps);
        }
        // (ε_old face values are rebuilt with the coefficients)
        self.fields_dirty = true;
        Ok(())
    }

    /// Forgets the voidage of the last step, so the next step sees no ∂ε/∂t (e.g. after
    /// inserting or deleting particles, whose voidage jump is not a flow).
    pub fn reset_voidage_history(&mut self) {
        self.eps_old.copy_from_slice(&self.eps);
        self.fields_dirty = true;
    }

    /// One transient step from `time` to `time + dt` (s): incremental projection with
    /// implicit Euler (module docs); boundary schedules are evaluated at `time + dt`.
    /// On error (a non-finite residual, a solve that does not converge) the state is
    /// left as it was before the step.
    ///
    /// A step longer than the explicit convection's stability bound
    /// ([`FluidSolver::convective_time_step`]) is taken as the fewest equal substeps
    /// within it (`StepReport::substeps`); the voidage change of the step then enters the
    /// first substep, so the displaced volume is the same.
    pub fn step(&mut self, dt: f64, time: f64) -> Result<StepReport> {
        Check::new("dt", "s", dt).positive()?;
        Check::new("time", "s", time).finite()?;
        let limit = self.convective_time_step();
        let n = (dt / limit).ceil().max(1.0);
        if n > f64::from(MAX_SUBSTEPS) {
            return Err(Error::Invalid {
                parameter: format!("fluid step at t = {time:e} s"),
                reason: format!(
                    "dt = {dt:e} s is more than {MAX_SUBSTEPS} times the explicit convection's \
                     stability bound {limit:e} s (ν/|u|², max |u| = {:e} m/s): reduce dt, or \
                     the flow has blown up",
                    self.max_speed()
                ),
            });
        }
        let n = n as u32;
        if n == 1 {
            let pbc_before = self.pbc;
            // run on a worker of the current rayon pool, so that the kernels of the step
            // do not each pay a hand-off from a foreign thread
            let out = rayon::scope(|_| self.transient_step(dt, time));
            if out.is_err() {
                self.pbc = pbc_before;
                self.phi.fill(0.0);
            }
            return out;
        }
        let mut before = FluidState::default();
        self.save_state(&mut before);
        let h = dt / f64::from(n);
        let out = rayon::scope(|_| {
            let mut total = StepReport::default();
            for k in 0..n {
                let t = if k + 1 == n {
                    time + dt - h
                } else {
                    time + f64::from(k) * h
                };
                let r = self.transient_step(h, t)?;
                total.pressure_iterations += r.pressure_iterations;
                total.momentum_iterations += r.momentum_iterations;
                total.outer_iterations = 1;
                total.residual = total.residual.max(r.residual);
                total.max_divergence = r.max_divergence;
                total.relative_divergence = r.relative_divergence;
            }
            total.substeps = n as usize;
            Ok(total)
        });
        if out.is_err() {
            self.restore_state(&before)?;
        }
        out
    }

    /// The longest step the explicit convection is stable for at the current flow (s),
    /// the smaller of
    /// - ν / max|u|², half the von Neumann bound 2ν/|u|² of central differences
    ///   with explicit Euler convection and implicit diffusion (every mode of
    ///   |G|² = (1 + (Σ C_a sin θ_a)²)/(1 + Σ 4 D_a sin²(θ_a/2))² ≤ 1 when
    ///   Σ C_a²/D_a = |u|²Δt/ν ≤ 2, by Cauchy–Schwarz; C_a = u_a Δt/h_a,
    ///   D_a = νΔt/h_a²), the margin for the variable coefficients; |u|² of a cell is
    ///   Σ_a of the larger square of its two a-faces;
    /// - h_a / (2|u_n|) on the pressure faces the fluid enters by: the explicit −½ρu_n²
    ///   of the total-pressure inflow damps at the rate 2|u_n|/h_a on their half-cell
    ///   control volumes, stable for rate × Δt ≤ 2, here with a factor 2 margin.
    ///
    /// Unbounded without convection or flow.
    pub fn convective_time_step(&self) -> f64 {
        if !self.config.settings.convection {
            return f64::INFINITY;
        }
        let (lay, u) = (&self.lay, &self.u);
        let u2 = (0..lay.ncell)
            .into_par_iter()
            .with_min_len(4096)
            .map(|c| {
                let cc = lay.cell_coords(c);
                (0..3)
                    .map(|a| {
                        let (fl, fh) = lay.cell_faces(a, cc);
                        (u[a][fl] * u[a][fl]).max(u[a][fh] * u[a][fh])
                    })
                    .sum::<f64>()
            })
            .reduce(|| 0.0, f64::max);
        let mut limit = if u2 > 0.0 {
            self.nu / u2
        } else {
            f64::INFINITY
        };
        for pf in &self.pfaces {
            let un = self.u[pf.axis][pf.face] * pf.outward;
            if un < 0.0 {
                limit = limit.min(0.5 * self.lay.h[pf.axis] / -un);
            }
        }
        limit
    }

    /// Largest face velocity component magnitude, m/s.
    fn max_speed(&self) -> f64 {
        self.u
            .iter()
            .flat_map(|u| u.iter())
            .fold(0.0_f64, |m, v| m.max(v.abs()))
    }

    /// Solves for the steady state (Schur-complement CG per outer iteration, Picard on
    /// convection and the deferred wall coupling; module docs) at the current boundary
    /// values (the schedules at the time of the last step, 0 before any), ignoring
    /// ∂ε/∂t. Stops when the velocity changes by less than `tol` (relative to its
    /// maximum) over an outer iteration; more than `max_iterations` outer iterations is
    /// an error (the state then holds the last iterate).
    pub fn solve_steady(&mut self, tol: f64, max_iterations: usize) -> Result<StepReport> {
        self.solve_steady_unless(tol, max_iterations, &AtomicBool::new(false))
    }

    /// [`FluidSolver::solve_steady`] that stops with an error when `stop` is set (checked
    /// at every pressure iteration, so within milliseconds at the studies' sizes; set from
    /// another thread, e.g. on Ctrl-C). The state then holds the last complete outer
    /// iterate: a valid flow field, not yet steady.
    pub fn solve_steady_unless(
        &mut self,
        tol: f64,
        max_iterations: usize,
        stop: &AtomicBool,
    ) -> Result<StepReport> {
        Check::new("tol", "1", tol).between_open(0.0, 1.0)?;
        Check::new("max_iterations", "1", max_iterations as f64).within(1.0, 1e9)?;
        rayon::scope(|_| self.steady(tol, max_iterations, stop))
    }

    /// Cell-centred interstitial velocity u (m/s): the mean of each component's two face
    /// values (0 in solid cells). The superficial velocity is ε u.
    pub fn cell_velocity(&self) -> &[Vec3] {
        &self.ucell
    }

    /// Cell-centred pressure, Pa (0 in solid cells; defined up to a constant, fixed to
    /// zero mean, in regions without a pressure condition).
    pub fn pressure(&self) -> &[f64] {
        &self.p
    }

    /// Cell-centred pressure gradient ∇p, Pa/m: the mean of the face gradients on each
    /// axis (one-sided next to walls and solid cells; 0 in solid cells). For the
    /// particles' pressure-gradient force −V_p ∇p.
    pub fn pressure_gradient(&self) -> Vec<Vec3> {
        let mut out = vec![Vec3::zeros(); self.lay.ncell];
        self.pressure_gradient_into(&mut out);
        out
    }

    /// [`FluidSolver::pressure_gradient`] into a caller's buffer (no allocation), the
    /// cells walked with their coordinates ([`par::for_box`]: no index division per face).
    pub fn pressure_gradient_into(&self, out: &mut [Vec3]) {
        let lay = &self.lay;
        let (p, pbc) = (&self.p, &self.pbc);
        par::for_box(lay.n, out, |cc, c, g| {
            *g = Vec3::zeros();
            if self.solid[c] {
                return;
            }
            for a in 0..3 {
                let u = &self.unknown[a];
                g[a] = match (
                    pressure::face_gradient(lay, a, cc, u, p, pbc),
                    pressure::face_gradient(lay, a, lay.upper_face(a, cc), u, p, pbc),
                ) {
                    (Some(x), Some(y)) => 0.5 * (x + y),
                    (Some(x), None) | (None, Some(x)) => x,
                    (None, None) => 0.0,
                };
            }
        });
    }

    /// Void fraction per cell.
    pub fn voidage(&self) -> &[f64] {
        &self.eps
    }

    /// Solid cells (cell centre inside a wall).
    pub fn solid(&self) -> &[bool] {
        &self.solid
    }

    /// Mean pressure over the open faces of the inlets minus that of the outlets, Pa. On a
    /// velocity inlet the face pressure is extrapolated linearly from the first two cells.
    /// Without inlets and outlets (a periodic channel driven by the body force), the
    /// equivalent drop f·L along the flow axis.
    pub fn pressure_drop(&self) -> f64 {
        let b = &self.config.boundaries;
        let has_in = b.iter().any(|x| x.is_inlet());
        let has_out = b.iter().any(|x| !x.is_inlet());
        if has_in && has_out {
            let (mut pin, mut nin, mut pout, mut nout) = (0.0, 0usize, 0.0, 0usize);
            for pf in &self.pfaces {
                let v = self.pbc[Face::new(pf.axis, pf.outward > 0.0).index()];
                if b[pf.bc].is_inlet() {
                    pin += v;
                    nin += 1;
                } else {
                    pout += v;
                    nout += 1;
                }
            }
            for x in &self.inlets {
                pin += self.extrapolated_face_pressure(x.axis, x.cell, x.sign);
                nin += 1;
            }
            if nin == 0 || nout == 0 {
                return 0.0;
            }
            pin / nin as f64 - pout / nout as f64
        } else {
            let a = self.flow_axis;
            self.config.body_force[a] * (self.config.grid.hi[a] - self.config.grid.lo[a])
        }
    }

    /// Flow rate through the outlet faces divided by their total area (m/s): the mean
    /// superficial velocity leaving the domain. Without an outlet, the flow rate through
    /// the lower domain face normal to the flow axis (a periodic plane) over its area.
    pub fn superficial_velocity(&self) -> f64 {
        let lay = &self.lay;
        let g = &self.config.grid;
        let ext = g.hi - g.lo;
        let outlets: Vec<Face> = self
            .config
            .boundaries
            .iter()
            .filter(|b| matches!(b, Boundary::PressureOutlet { .. }))
            .map(|b| b.face())
            .collect();
        if !outlets.is_empty() {
            let mut q = 0.0;
            for pf in &self.pfaces {
                if matches!(
                    self.config.boundaries[pf.bc],
                    Boundary::PressureOutlet { .. }
                ) {
                    q += pf.outward
                        * lay.area(pf.axis)
                        * self.eps[pf.cell]
                        * self.u[pf.axis][pf.face];
                }
            }
            let area: f64 = outlets
                .iter()
                .map(|f| ext[(f.axis() + 1) % 3] * ext[(f.axis() + 2) % 3])
                .sum();
            q / area
        } else {
            let a = self.flow_axis;
            let d = lay.fd[a];
            let mut q = 0.0;
            for j in 0..d[(a + 1) % 3] {
                for k in 0..d[(a + 2) % 3] {
                    let mut qq = [0; 3];
                    qq[(a + 1) % 3] = j;
                    qq[(a + 2) % 3] = k;
                    let f = lay.face(a, qq);
                    let (lo, hi) = lay.face_cells(a, qq);
                    let e = match (lo, hi) {
                        (Some(l), Some(h)) => 0.5 * (self.eps[l] + self.eps[h]),
                        (Some(c), None) | (None, Some(c)) => self.eps[c],
                        _ => 1.0,
                    };
                    q += lay.area(a) * e * self.u[a][f];
                }
            }
            q / (ext[(a + 1) % 3] * ext[(a + 2) % 3])
        }
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.config.grid
    }

    /// The configuration.
    pub fn config(&self) -> &FluidConfig {
        &self.config
    }

    /// Time of the current state, s (the end of the last step).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Staggered velocity component `axis` on its faces (m/s, interstitial): a box of
    /// `face_dims(axis)` faces in C order, face q_a being the lower face of cell q_a.
    pub fn face_velocity(&self, axis: usize) -> &[f64] {
        &self.u[axis]
    }

    /// Dimensions of the face box of component `axis`: the grid's cells with one more
    /// along `axis` when it is bounded.
    pub fn face_dims(&self, axis: usize) -> [usize; 3] {
        self.lay.fd[axis]
    }

    /// Pressure on a velocity-inlet face, extrapolated from the first two cells inward.
    fn extrapolated_face_pressure(&self, axis: usize, cell: usize, sign: f64) -> f64 {
        let lay = &self.lay;
        let mut cc = lay.cell_coords(cell);
        let p0 = self.p[cell];
        let next = if sign > 0.0 {
            (cc[axis] + 1 < lay.n[axis]).then(|| cc[axis] + 1)
        } else {
            cc[axis].checked_sub(1)
        };
        match next {
            Some(n) => {
                cc[axis] = n;
                let c1 = lay.cell(cc);
                if self.solid[c1] {
                    p0
                } else {
                    p0 + 0.5 * (p0 - self.p[c1])
                }
            }
            None => p0,
        }
    }
}
