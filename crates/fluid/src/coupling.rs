//! Two-way CFD-DEM coupling (SPEC §5): the finite-volume fluid as a
//! [`colloidem_core::flow::FluidCoupling`].
//!
//! Every `every` DEM steps ([`FluidCoupling::exchange`]):
//! 1. the particles' solid volume (hydrodynamic radii) goes to the cells by the chosen
//!    void-fraction method, ε = 1 − V_s/V_cell floored at `min_voidage`, optionally
//!    smoothed conservatively over `smoothing_length`;
//! 2. each particle's drag coefficient β_i = |F_d|/|u_f − u_p| follows from the drag law
//!    at its interpolated ε and the fluid velocity it saw before the step; with the
//!    self-induced velocity correction (an option, [`crate::self_induced`]) it becomes
//!    β_i/(1 − β_i g_i), g_i the grid's mobility at the particle screened by the other
//!    particles' exchange;
//! 3. β_i and β_i u_p,i are deposited to the cells with the interpolation weights (and
//!    smoothed), giving K_pf = Σβ_i/V_cell and the β-weighted ⟨u_p⟩, and the fluid
//!    advances by `every`·Δt_DEM with the semi-implicit exchange R_pf = K_pf (u_f − ⟨u_p⟩);
//! 4. the velocity the particles see, u_seen = S u (S the same smoothing, identity
//!    without it), and the pressure gradient are held.
//!
//! At every DEM step ([`FluidCoupling::add_forces`]) a particle feels the drag of the
//! held fields at its current velocity, F = β_i (u_seen,i − u_p) − V_p ∇p_i − R_i (u_p −
//! u_p,i⁰), the last term the held fields' response to the particle's velocity since the
//! exchange (`Held::response`: the pressure force follows it with the local exchange,
//! and the fluid with volume continuity; without it the held fields lag a mobile dense
//! bed by an exchange and drive it unstable). The force is linear in u_p: the part
//! −(β_i + R_i) u_p goes to the integrator as a damping coefficient, which it applies
//! exactly over each half kick (`colloidem_core::integrate`), so β_i and R_i are not
//! capped however short the drag relaxation time m/β_i of a dense cell is against the
//! DEM step. β_i, u_seen,i, ∇p_i and R_i are taken at the exchange ([`Held`])
//! as long as the particle stays within [`HELD_REACH`] of a cell from where it was then
//! (the held fields do not change between exchanges, so this only drops the
//! interpolation's motion over the interval);
//! a particle that moved further, or was inserted, or whose index changed (reordering,
//! deletion), gets them interpolated afresh at its current position. Momentum balance:
//! deposition is the adjoint of interpolation and S is symmetric, so Σ_c (S b)_c u_c = Σ_c b_c (S u)_c and
//! Σ_i β_i (u_seen,i − u_p,i) equals the exchange Σ_c K_c V_c (u_c − ⟨u_p⟩_c) the fluid
//! received, to round-off with and without smoothing (S is a fixed polynomial of a
//! symmetric operator, [`crate::smoothing`]), at the exchange step, for every drag law:
//! β_i is evaluated from the same held fields in both places.

use std::f64::consts::PI;
use std::time::Instant;

use colloidem_core::Vec3;
use colloidem_core::error::{Check, Error, Result};
use colloidem_core::flow::{
    CouplingView, ExchangeBalance, FluidCoupling, FluidFields, FluidObservables, FluidState,
};
use colloidem_core::timing::{CouplingTimings, lap};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::drag::{DragLaw, pressure_gradient_force};
use crate::interpolate::{Stencil, deposit, deposit_vec};
use crate::self_induced::{MAX_BETA_G, SelfInduced};
use crate::smoothing::{Smoother, SmoothingScheme};
use crate::solver::{Boundary, FluidConfig, FluidSolver, Schedule};
use crate::voidage::{VoidageMethod, solid_volume, voidage_from_solid};

mod held;
#[cfg(test)]
mod tests;

pub use held::HELD_REACH;
use held::{Held, HeldForces};

/// Coupling settings (Python `cd.Coupling`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingConfig {
    /// DEM steps per fluid step; 0: from the time scales ([`automatic_interval`]).
    pub every: u64,
    /// Drag law.
    pub drag: DragLaw,
    /// Void-fraction method.
    pub voidage: VoidageMethod,
    /// Smallest void fraction of a cell (0.1 for permeable microgels, SPEC §1.4).
    pub min_voidage: f64,
    /// Conservative smoothing length of voidage and exchange fields, m (None: off).
    pub smoothing_length: Option<f64>,
    /// How the smoothing's diffusion is integrated ([`SmoothingScheme`]).
    #[serde(default)]
    pub smoothing_scheme: SmoothingScheme,
    /// Feed the drag law the undisturbed fluid velocity, without the particle's own
    /// disturbance ([`crate::self_induced`]). Off by default: it is validated for
    /// suspensions with cells ≥ d (settling within 1.3 % of Stokes, hindered settling of
    /// Richardson–Zaki), but dense beds in cells of about d (the study cases) are outside
    /// its range (β g up to 2) and are refused with it.
    #[serde(default)]
    pub self_induced_correction: bool,
    /// A fluid step that follows the inlet's speed ([`FollowInlet`]; None: every `every`
    /// DEM steps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub follow_inlet: Option<FollowInlet>,
}

/// A fluid step that follows the velocity inlets' schedules: at each exchange the fluid
/// steps by m·`every` DEM steps, m ≥ 1 the largest for which the step T = m·every·Δt is
/// at most `max_interval` and the fastest inlet speed U over [t, t + T] crosses at most
/// `cfl` of the smallest cell in it, U T ≤ cfl·h_min; the m − 1 exchanges due inside are
/// skipped. With `every` set for the schedule's fastest speed (the same rule), the step
/// is that one while the inlet is fastest and m times longer while it is m times slower,
/// so that a stepped backwash does not pay its last hold's fluid step over its first.
/// Without a velocity inlet m = 1. The held drag of the last exchange acts over the whole
/// step, as over any interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FollowInlet {
    /// Fraction of the smallest cell the fastest inlet flow may cross per fluid step.
    pub cfl: f64,
    /// Longest fluid step, s (e.g. the shortest ramp or hold of the schedule over the
    /// fluid steps that must resolve it).
    pub max_interval: f64,
}

/// A block of [`CoupledFluid::add_forces`]'s refresh: held drags, their positions, F₀
/// and γ.
type RefreshBlock<'a> = (
    ((&'a mut [Held], &'a mut [Vec3]), &'a mut [Vec3]),
    &'a mut [f64],
);

/// A block of [`CoupledFluid::add_forces`]'s additions: force, torque and damping.
type AddBlock<'a> = ((&'a mut [Vec3], &'a mut [Vec3]), &'a mut [f64]);

/// Particles per parallel task of the per-particle loops (each particle is independent,
/// so the results do not depend on the split).
const PARTICLES_PER_TASK: usize = 512;

/// Particles from which the per-step held forces run in parallel (on more than one
/// thread): a few ns per particle, against a hand-off to the pool and back that costs
/// two context switches (on one thread they were 20 % of a 2025-particle study-1 run).
/// 2048 with the kick passes' threshold (`colloidem_core::integrate::PARALLEL_THRESHOLD`,
/// where the measurement is).
const HELD_PARALLEL: usize = 2048;

/// Fraction of the fluid's time scale per fluid step of the automatic interval.
const AUTOMATIC_FRACTION: f64 = 0.1;

/// The automatic coupling interval (DEM steps per fluid step) for a DEM step `dt_dem`
/// (s): the fluid steps at a tenth of the shorter of the viscous time of a cell
/// ρ h_min²/η (momentum diffuses across a cell) and the convective time h_min/U (U the
/// largest speed of the velocity-inlet schedules), at least every DEM step.
pub fn automatic_interval(config: &FluidConfig, dt_dem: f64) -> u64 {
    let h = config.grid.spacing();
    let hmin = h.x.min(h.y).min(h.z);
    let mut t = config.density * hmin * hmin / config.viscosity;
    let speed = config
        .boundaries
        .iter()
        .filter_map(|b| match b {
            Boundary::VelocityInlet { velocity, .. } => {
                velocity.values.iter().map(|v| v.abs()).reduce(f64::max)
            }
            _ => None,
        })
        .fold(0.0, f64::max);
    if speed > 0.0 {
        t = t.min(hmin / speed);
    }
    ((AUTOMATIC_FRACTION * t / dt_dem).floor() as u64).max(1)
}

/// The fluid solver coupled to the particles.
pub struct CoupledFluid {
    solver: FluidSolver,
    config: CouplingConfig,
    dt_dem: f64,
    density: f64,
    correction: Option<SelfInduced>,
    /// The conservative smoothing over `config.smoothing_length` (None: off).
    smoother: Option<Smoother>,
    // per-cell scratch
    solid: Vec<f64>,
    eps: Vec<f64>,
    exchange: Vec<f64>,
    momentum: Vec<Vec3>,
    particle_velocity: Vec<Vec3>,
    grad_p: Vec<Vec3>,
    // held per-cell fields
    /// Velocity the particles see after the last step, S u (m/s).
    u_seen: Vec<Vec3>,
    /// u_seen before the last step: the slip of the drag coefficients (m/s).
    u_ref: Vec<Vec3>,
    /// Exchange field of the raw drag coefficients (kg m⁻³ s⁻¹): the screening of the
    /// self-induced correction.
    k_raw: Vec<f64>,
    // per particle, at the exchange
    beta: Vec<f64>,
    /// The drag held for each particle index (empty after insertion or deletion).
    held: Vec<Held>,
    /// Their linear forms, what every step reads.
    forces: HeldForces,
    /// Squared reach of the held drag, m².
    reach2: f64,
    scratch_beta_v: Vec<Vec3>,
    balance: Option<ExchangeBalance>,
    dropped_volume: f64,
    /// Particles were inserted or deleted since the last exchange (their voidage jump is
    /// not a flow: the next step gets no ∂ε/∂t from it).
    particles_changed: bool,
    /// (fluid steps, Σ pressure drop Pa, Σ superficial velocity m/s) since the start.
    window: (u64, f64, f64),
    /// Exchanges still to skip inside the current fluid step ([`FollowInlet`]).
    skip: u64,
    timings: CouplingTimings,
}

/// Checks that a fluid `grid` can be coupled to the DEM `domain`: on every axis the grid
/// covers the domain (to half a cell: particle volume outside the grid would be lost)
/// and the two agree on periodicity, a periodic axis with the same period (to 1e-9 of
/// it). Each refusal names the axis and both extents.
pub fn check_domain(
    grid: &crate::grid::Grid,
    domain: &colloidem_core::domain::Domain,
) -> Result<()> {
    for a in 0..3 {
        let axis = ["x", "y", "z"][a];
        let h = (grid.hi[a] - grid.lo[a]) / grid.cells[a] as f64;
        let (g, d) = ((grid.lo[a], grid.hi[a]), (domain.lo[a], domain.hi[a]));
        let refuse = |what: &str| Error::Invalid {
            parameter: "fluid grid".into(),
            reason: format!(
                "{what} on {axis}: the grid spans {:e}..{:e} m, the domain {:e}..{:e} m",
                g.0, g.1, d.0, d.1
            ),
        };
        if grid.periodic[a] != domain.periodic[a] {
            return Err(refuse(if domain.periodic[a] {
                "the domain is periodic and the grid is not"
            } else {
                "the grid is periodic and the domain is not"
            }));
        }
        if domain.periodic[a] {
            let period = d.1 - d.0;
            if ((g.1 - g.0) - period).abs() > 1e-9 * period || (g.0 - d.0).abs() > 1e-9 * period {
                return Err(refuse("a periodic axis with another period or origin"));
            }
        } else if g.0 > d.0 + 0.5 * h || g.1 < d.1 - 0.5 * h {
            return Err(refuse("the grid does not cover the domain"));
        }
    }
    Ok(())
}

impl CoupledFluid {
    /// Couples `solver` (fluid density `density`, kg/m³) to a DEM stepping at `dt_dem` (s).
    pub fn new(
        solver: FluidSolver,
        config: CouplingConfig,
        dt_dem: f64,
        density: f64,
    ) -> Result<Self> {
        let mut config = config;
        Check::new("coupling.min_voidage", "1", config.min_voidage).between_open(0.0, 1.0)?;
        if let Some(l) = config.smoothing_length {
            Check::new("coupling.smoothing_length", "m", l).positive()?;
        }
        Check::new("dt", "s", dt_dem).positive()?;
        if config.every == 0 {
            config.every = automatic_interval(solver.config(), dt_dem);
        }
        if let Some(f) = &config.follow_inlet {
            Check::new("coupling.follow_inlet.cfl", "1", f.cfl).positive()?;
            Check::new("coupling.follow_inlet.max_interval", "s", f.max_interval).positive()?;
        }
        let grid = solver.grid().clone();
        let n = grid.len();
        let correction = if config.self_induced_correction {
            Some(SelfInduced::new(
                &grid,
                solver.config().viscosity,
                config.smoothing_length,
                config.smoothing_scheme,
            )?)
        } else {
            None
        };
        let smoother = match config.smoothing_length {
            Some(l) => Some(Smoother::new(
                &grid,
                l,
                solver.solid(),
                config.smoothing_scheme,
            )?),
            None => None,
        };
        let mut s = Self {
            smoother,
            config,
            dt_dem,
            density: Check::new("fluid density", "kg/m^3", density).positive()?,
            correction,
            solid: vec![0.0; n],
            eps: vec![1.0; n],
            exchange: vec![0.0; n],
            momentum: vec![Vec3::zeros(); n],
            particle_velocity: vec![Vec3::zeros(); n],
            grad_p: vec![Vec3::zeros(); n],
            u_seen: vec![Vec3::zeros(); n],
            u_ref: vec![Vec3::zeros(); n],
            k_raw: vec![0.0; n],
            beta: Vec::new(),
            held: Vec::new(),
            forces: HeldForces::default(),
            reach2: {
                let h = grid.spacing();
                (HELD_REACH * h.x.min(h.y).min(h.z)).powi(2)
            },
            scratch_beta_v: Vec::new(),
            balance: None,
            dropped_volume: 0.0,
            particles_changed: false,
            window: (0, 0.0, 0.0),
            skip: 0,
            timings: CouplingTimings::default(),
            solver,
        };
        s.hold_fluid_fields()?;
        s.u_ref.copy_from_slice(&s.u_seen);
        Ok(s)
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
        self.balance.map_or(Vec3::zeros(), |b| b.exchange)
    }

    /// u_seen = S u and ∇p of the solver's current state.
    fn hold_fluid_fields(&mut self) -> Result<()> {
        self.u_seen.copy_from_slice(self.solver.cell_velocity());
        if let Some(s) = &mut self.smoother {
            s.smooth_vec(&mut self.u_seen)?;
        }
        self.solver.pressure_gradient_into(&mut self.grad_p);
        Ok(())
    }

    /// The void fraction at stencil `st`, floored at the minimum voidage.
    fn voidage_at(&self, st: &Stencil) -> f64 {
        st.interpolate(&self.eps)
            .clamp(self.config.min_voidage, 1.0)
    }

    /// Raw drag coefficient β (N s/m) of particle `i` with stencil `st`: the drag law at
    /// its interpolated voidage and the slip against the reference velocity. Not capped:
    /// the integrator applies the drag exactly, so a relaxation time m/β below the DEM
    /// step (dense cells at the minimum voidage) relaxes without overshoot.
    fn raw_coefficient(&self, view: &CouplingView<'_>, i: usize, st: &Stencil) -> f64 {
        let u_f = st.interpolate_vec(&self.u_ref);
        let eps = self.voidage_at(st);
        self.config.drag.coefficient(
            2.0 * view.hydrodynamic_radius[i],
            eps,
            (u_f - view.v[i]).norm(),
            self.density,
            view.viscosity,
        )
    }

    /// The coefficient particle `i` exchanges (N s/m): the raw one, or with the
    /// self-induced velocity correction β/(1 − β g) at the background exchange K_bg; and
    /// β g (0 without the correction).
    fn coefficient(&self, view: &CouplingView<'_>, i: usize, st: &Stencil) -> (f64, f64) {
        let beta = self.raw_coefficient(view, i, st);
        match &self.correction {
            None => (beta, 0.0),
            Some(c) => {
                let t = st.fractions;
                let own = beta * c.own_weight(t) / self.solver.grid().cell_volume();
                let k_bg = (st.interpolate(&self.k_raw) - own).max(0.0);
                c.corrected(beta, t, k_bg)
            }
        }
    }

    /// The drag of particle `i` from the held fields at its current position, its
    /// velocity at the exchange `v0`.
    fn held_at(&self, view: &CouplingView<'_>, i: usize, v0: Vec3) -> Held {
        let st = Stencil::new(self.solver.grid(), &view.x[i]);
        let (beta, _) = self.coefficient(view, i, &st);
        self.held_with(view, i, &st, beta, v0)
    }

    /// The drag of particle `i` with stencil `st`, coefficient `beta` (N s/m) and
    /// velocity at the exchange `v0` (m/s).
    fn held_with(
        &self,
        view: &CouplingView<'_>,
        i: usize,
        st: &Stencil,
        beta: f64,
        v0: Vec3,
    ) -> Held {
        let volume = 4.0 / 3.0 * PI * view.hydrodynamic_radius[i].powi(3);
        let grad_p = st.interpolate_vec(&self.grad_p);
        let response = Held::response(
            beta,
            volume,
            st.interpolate(&self.exchange),
            self.voidage_at(st),
        );
        Held::new(
            view.x[i],
            beta,
            st.interpolate_vec(&self.u_seen),
            pressure_gradient_force(volume, &grad_p),
            response,
            v0,
        )
    }

    /// The exchange field K_raw of the raw coefficients `self.beta` into `self.k_raw`
    /// (kg m⁻³ s⁻¹): the K of [`Self::deposit_exchange`] alone, which is all the
    /// self-induced correction reads of it (its smoothing the scalar one, bit for bit
    /// the same as in lockstep with β u_p, at a quarter of the passes' work).
    fn deposit_raw_exchange(&mut self, view: &CouplingView<'_>) -> Result<()> {
        let grid = self.solver.grid();
        deposit(grid, view.x, &self.beta, &mut self.k_raw);
        if let Some(s) = &mut self.smoother {
            s.smooth(&mut self.k_raw)?;
        }
        let v_cell = grid.cell_volume();
        for k in &mut self.k_raw {
            *k /= v_cell;
        }
        Ok(())
    }

    /// Deposits `self.beta` (and β u_p) into K (kg m⁻³ s⁻¹, into `self.exchange`) and the
    /// β-weighted particle velocity, smoothed if set.
    fn deposit_exchange(&mut self, view: &CouplingView<'_>) -> Result<()> {
        let grid = self.solver.grid();
        deposit(grid, view.x, &self.beta, &mut self.exchange);
        self.scratch_beta_v.clear();
        self.scratch_beta_v
            .extend(view.v.iter().zip(&self.beta).map(|(v, b)| v * *b));
        deposit_vec(grid, view.x, &self.scratch_beta_v, &mut self.momentum);
        if let Some(s) = &mut self.smoother {
            // conservative: Σ β and Σ β u_p are unchanged
            s.smooth_with_vec(&mut self.exchange, &mut self.momentum)?;
        }
        let v_cell = grid.cell_volume();
        for c in 0..grid.len() {
            let b = self.exchange[c];
            self.particle_velocity[c] = if b > 0.0 {
                self.momentum[c] / b
            } else {
                Vec3::zeros()
            };
            self.exchange[c] = b / v_cell;
        }
        Ok(())
    }
}

impl CoupledFluid {
    /// The number m of `every`-intervals the fluid step from `time` spans ([`FollowInlet`]).
    fn intervals(&self, time: f64) -> u64 {
        let Some(f) = &self.config.follow_inlet else {
            return 1;
        };
        let base = self.config.every as f64 * self.dt_dem;
        let h = self.solver.grid().spacing();
        let reach = f.cfl * h.x.min(h.y).min(h.z);
        let inlets: Vec<&Schedule> = self
            .solver
            .config()
            .boundaries
            .iter()
            .filter_map(|b| match b {
                Boundary::VelocityInlet { velocity, .. } => Some(velocity),
                _ => None,
            })
            .collect();
        if inlets.is_empty() {
            return 1;
        }
        let fastest = |t1: f64| {
            inlets
                .iter()
                .map(|s| {
                    let inside = s.times.iter().filter(|&&k| time < k && k < t1);
                    inside
                        .chain([time, t1].iter())
                        .map(|&k| s.value(k).abs())
                        .fold(0.0, f64::max)
                })
                .fold(0.0, f64::max)
        };
        let mut m = 1;
        loop {
            let t = (m + 1) as f64 * base;
            if t > f.max_interval || fastest(time + t) * t > reach {
                return m;
            }
            m += 1;
        }
    }
}

impl FluidCoupling for CoupledFluid {
    fn exchange(&mut self, view: &CouplingView<'_>, time: f64) -> Result<()> {
        if self.skip > 0 {
            self.skip -= 1;
            return Ok(());
        }
        let m = self.intervals(time);
        self.skip = m - 1;
        let t = Instant::now();
        let grid = self.solver.grid().clone();
        solid_volume(
            &grid,
            self.config.voidage,
            view.x,
            view.hydrodynamic_radius,
            &mut self.solid,
        )?;
        if let Some(s) = &mut self.smoother {
            s.smooth(&mut self.solid)?;
        }
        self.dropped_volume =
            voidage_from_solid(&grid, &self.solid, self.config.min_voidage, &mut self.eps)?;
        let t = lap(t, &mut self.timings.voidage);
        // the slip of the coefficients is against the velocity seen before this step
        self.u_ref.copy_from_slice(&self.u_seen);
        let n = view.x.len();
        let grid = &grid;
        self.beta = (0..n)
            .into_par_iter()
            .with_min_len(PARTICLES_PER_TASK)
            .map(|i| self.raw_coefficient(view, i, &Stencil::new(grid, &view.x[i])))
            .collect();
        if self.correction.is_some() {
            self.deposit_raw_exchange(view)?;
            let corrected: Vec<(f64, f64)> = (0..n)
                .into_par_iter()
                .with_min_len(PARTICLES_PER_TASK)
                .map(|i| self.coefficient(view, i, &Stencil::new(grid, &view.x[i])))
                .collect();
            for (i, &(beta, bg)) in corrected.iter().enumerate() {
                if bg > MAX_BETA_G {
                    return Err(Error::Invalid {
                        parameter: "coupling.self_induced_correction".into(),
                        reason: format!(
                            "particle {i} (d = {:e} m at {:?} m) is too large for the cells {:?} m: its \
                             self-induced velocity is β g = {bg:.3} of its slip (valid < {MAX_BETA_G}); use \
                             larger cells, a smoothing_length of about the cell size, or switch the \
                             correction off",
                            2.0 * view.hydrodynamic_radius[i],
                            view.x[i].as_slice(),
                            grid.spacing().as_slice()
                        ),
                    });
                }
                self.beta[i] = beta;
            }
        }
        self.deposit_exchange(view)?;
        let t = lap(t, &mut self.timings.drag);
        self.solver
            .set_particle_fields(&self.eps, &self.exchange, &self.particle_velocity)?;
        if std::mem::take(&mut self.particles_changed) {
            self.solver.reset_voidage_history();
        }
        self.solver
            .step((m * self.config.every) as f64 * self.dt_dem, time)?;
        let t = lap(t, &mut self.timings.fluid_solve);
        self.window.0 += 1;
        self.window.1 += self.solver.pressure_drop();
        self.window.2 += self.solver.superficial_velocity();
        self.hold_fluid_fields()?;
        let u = self.solver.cell_velocity();
        let v_cell = grid.cell_volume();
        let exchange = (0..grid.len())
            .map(|c| (u[c] - self.particle_velocity[c]) * (self.exchange[c] * v_cell))
            .sum();
        // the coefficients exchanged: the same inputs (u_ref, ε, K_raw) as after the step
        self.held = (0..n)
            .into_par_iter()
            .with_min_len(PARTICLES_PER_TASK)
            .map(|i| {
                let st = Stencil::new(grid, &view.x[i]);
                self.held_with(view, i, &st, self.beta[i], view.v[i])
            })
            .collect();
        self.forces = HeldForces::of(&self.held);
        // summed in particle order: the same for any thread count
        let (mut drag, mut pressure_force) = (Vec3::zeros(), Vec3::zeros());
        for (h, v) in self.held.iter().zip(view.v) {
            drag += h.drag(v);
            pressure_force += h.pressure;
        }
        self.balance = Some(ExchangeBalance {
            exchange,
            drag,
            pressure_force,
        });
        lap(t, &mut self.timings.interpolation);
        self.timings.exchanges += 1;
        Ok(())
    }

    /// F₀ into `force` and γ into `damping` ([`Held::linear`]); the rotational Stokes
    /// torque −8πηa³ω explicitly (its relaxation time, m/(20πηa), is far above the step),
    /// or left to the integrator with `view.exact_drag` (Brownian motion).
    ///
    /// A particle that left the reach of its held drag gets the drag at its current
    /// position, which is then held for it in turn ([`HELD_REACH`]): the held fields are
    /// interpolated once per reach travelled, not at every step, however long the
    /// interval. After an insertion or deletion every particle's drag is evaluated anew
    /// at the first step, with its velocity then as the reference of the response.
    fn add_forces(
        &mut self,
        view: &CouplingView<'_>,
        force: &mut [Vec3],
        torque: &mut [Vec3],
        damping: &mut [f64],
    ) {
        let (mut held, mut forces) = (
            std::mem::take(&mut self.held),
            std::mem::take(&mut self.forces),
        );
        let n = view.x.len();
        let fresh = held.len() != n;
        if fresh {
            held.clear();
            held.resize(n, Held::default());
            forces.clear();
        }
        forces.resize(n);
        let this = &*self;
        let parallel = n >= HELD_PARALLEL && rayon::current_num_threads() > 1;
        let chunk = PARTICLES_PER_TASK;
        // the drags out of reach (all of them when fresh) held anew
        let refresh = |(k, (((hs, xs), f0s), gs)): (usize, RefreshBlock<'_>)| {
            let first = k * chunk;
            let out = hs.iter_mut().zip(xs).zip(f0s).zip(gs);
            for (j, ((((h, xh), f0), g), x)) in out.zip(&view.x[first..]).enumerate() {
                if fresh || (*xh - x).norm_squared() > this.reach2 {
                    let i = first + j;
                    *h = this.held_at(view, i, if fresh { view.v[i] } else { h.v0 });
                    *xh = h.x;
                    (*f0, *g) = h.linear();
                }
            }
        };
        let (xs, f0s, gs) = (&mut forces.x, &mut forces.force0, &mut forces.gamma);
        if parallel {
            held.par_chunks_mut(chunk)
                .zip(xs.par_chunks_mut(chunk))
                .zip(f0s.par_chunks_mut(chunk))
                .zip(gs.par_chunks_mut(chunk))
                .enumerate()
                .for_each(refresh);
        } else {
            // one block: on this thread (no hand-off to the pool)
            refresh((
                0,
                (((&mut held[..], &mut xs[..]), &mut f0s[..]), &mut gs[..]),
            ));
        }
        // F₀ and γ added, and the rotational Stokes torque
        let eta8pi = 8.0 * PI * view.viscosity;
        let add = |(k, ((f, t), g)): (usize, AddBlock<'_>)| {
            let span = k * chunk..k * chunk + f.len();
            for (f, f0) in f.iter_mut().zip(&forces.force0[span.clone()]) {
                *f += f0;
            }
            for (g, gamma) in g.iter_mut().zip(&forces.gamma[span.clone()]) {
                *g += gamma;
            }
            let rotation = view.w[span.clone()]
                .iter()
                .zip(&view.hydrodynamic_radius[span]);
            // with exact drag the integrator applies the rotational drag
            if !view.exact_drag {
                for (t, (w, a)) in t.iter_mut().zip(rotation) {
                    *t -= (eta8pi * a * a * a) * w;
                }
            }
        };
        if parallel {
            force
                .par_chunks_mut(chunk)
                .zip(torque.par_chunks_mut(chunk))
                .zip(damping.par_chunks_mut(chunk))
                .enumerate()
                .for_each(add);
        } else {
            add((0, ((force, torque), damping)));
        }
        self.held = held;
        self.forces = forces;
    }

    fn interval(&self) -> u64 {
        self.config.every
    }

    /// The held u_seen (the smoothed velocity of the last exchange) interpolated to `x`.
    fn velocity_at(&self, x: &Vec3) -> Vec3 {
        Stencil::new(self.solver.grid(), x).interpolate_vec(&self.u_seen)
    }

    fn timings(&self) -> Option<CouplingTimings> {
        Some(self.timings)
    }

    fn last_balance(&self) -> Option<ExchangeBalance> {
        self.balance
    }

    /// The solver's state and the held fields that are not recomputed from it: the
    /// voidage, the reference velocity of the drag coefficients, the screening and the
    /// exchange field.
    fn state(&self) -> Option<FluidState> {
        let mut out = FluidState::default();
        self.solver.save_state(&mut out);
        out.push("coupling.eps", self.eps.clone());
        out.push("coupling.k_raw", self.k_raw.clone());
        out.push("coupling.exchange", self.exchange.clone());
        out.push(
            "coupling.u_ref",
            self.u_ref.iter().flat_map(|v| [v.x, v.y, v.z]).collect(),
        );
        out.push(
            "coupling.particles_changed",
            vec![f64::from(u8::from(self.particles_changed))],
        );
        out.push(
            "coupling.window",
            vec![self.window.0 as f64, self.window.1, self.window.2],
        );
        out.push("coupling.skip", vec![self.skip as f64]);
        out.push("coupling.held_count", vec![self.held.len() as f64]);
        out.push(
            "coupling.held",
            self.held.iter().flat_map(|h| h.to_values()).collect(),
        );
        Some(out)
    }

    fn restore(&mut self, state: &FluidState) -> Result<()> {
        let n = self.eps.len();
        self.solver.restore_state(state)?;
        self.eps.copy_from_slice(state.get("coupling.eps", n)?);
        self.k_raw.copy_from_slice(state.get("coupling.k_raw", n)?);
        // (checkpoints from before the pressure response have no exchange field: the
        // particles that move out of reach then get no response until the next exchange)
        if let Ok(k) = state.get("coupling.exchange", n) {
            self.exchange.copy_from_slice(k);
        }
        let u = state.get("coupling.u_ref", 3 * n)?;
        for (v, c) in self.u_ref.iter_mut().zip(u.chunks_exact(3)) {
            *v = Vec3::new(c[0], c[1], c[2]);
        }
        self.particles_changed = state.get("coupling.particles_changed", 1)?[0] != 0.0;
        // (checkpoints from before the running sums and the held drag have none: the
        // sums then restart and the drag is recomputed)
        if let Ok(w) = state.get("coupling.window", 3) {
            self.window = (w[0] as u64, w[1], w[2]);
        }
        // (checkpoints from before the inlet-following step: no exchange to skip)
        self.skip = state.get("coupling.skip", 1).map_or(0, |s| s[0] as u64);
        self.held = match state
            .get("coupling.held_count", 1)
            .and_then(|count| state.get("coupling.held", Held::LEN * count[0] as usize))
        {
            Ok(values) => values
                .chunks_exact(Held::LEN)
                .map(Held::from_values)
                .collect(),
            Err(_) => Vec::new(),
        };
        self.forces = HeldForces::of(&self.held);
        self.hold_fluid_fields()
    }

    fn particles_changed(&mut self) {
        self.particles_changed = true;
        self.held.clear();
        self.forces.clear();
    }

    fn particles_reordered(&mut self, order: &[u32]) {
        if self.held.len() == order.len() {
            self.held = order.iter().map(|&k| self.held[k as usize]).collect();
            self.forces = HeldForces::of(&self.held);
        }
    }

    fn fields(&self) -> Option<FluidFields<'_>> {
        let s = &self.solver;
        let g = s.grid();
        Some(FluidFields {
            lo: g.lo,
            spacing: g.spacing(),
            cells: g.cells,
            velocity: s.cell_velocity(),
            pressure: s.pressure(),
            voidage: s.voidage(),
            pressure_drop: s.pressure_drop(),
            superficial_velocity: s.superficial_velocity(),
        })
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
            steps: self.window.0,
            pressure_drop_sum: self.window.1,
            superficial_velocity_sum: self.window.2,
        })
    }
}
