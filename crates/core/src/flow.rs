//! Prescribed (one-way) fluid fields and the fluid-coupling trait through which a fluid
//! solver exchanges momentum with the particles (DESIGN "Data flow"). The prescribed
//! fields apply Stokes drag F = 6πη a_h (u − v) and torque T = 8πη a_h³ (½ ∇×u − ω)
//! (SPEC §5, Stokes law) with a_h the hydrodynamic radius.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::Vec3;
use crate::error::{Check, Error, Result};

pub mod happel;

/// What a fluid needs to know about the particles, and where it writes its forces.
pub struct CouplingView<'a> {
    /// Centres, m.
    pub x: &'a [Vec3],
    /// Velocities, m/s.
    pub v: &'a [Vec3],
    /// Angular velocities, rad/s.
    pub w: &'a [Vec3],
    /// Hydrodynamic radii, m.
    pub hydrodynamic_radius: &'a [f64],
    /// Masses, kg.
    pub mass: &'a [f64],
    /// DEM step, s.
    pub dt: f64,
    /// Viscosity of the medium, Pa s.
    pub viscosity: f64,
    /// The integrator applies the drag exactly and adds Brownian kicks
    /// (`crate::brownian`): the coupling must leave its linear drag out of the force (−γv
    /// with γ into `damping`) and the rotational Stokes drag −8πη a_h³ ω out of the
    /// torque (the integrator applies it with that coefficient,
    /// [`crate::brownian::Mobility`]).
    pub exact_drag: bool,
}

/// The momentum exchanged at the last exchange step (N), for momentum-balance checks:
/// what the fluid received and what the particles got at that same step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExchangeBalance {
    /// Drag exchange the fluid felt, Σ_c K_c V_c (u_c − ⟨u_p⟩_c), with the sign of the
    /// drag on the particles (the fluid's force is its negative).
    pub exchange: Vec3,
    /// Σ of the drag forces F_i = β_i (u_f,i − u_p,i) on the particles.
    pub drag: Vec3,
    /// Σ of the pressure-gradient forces −V_p ∇p on the particles (not exchanged: the
    /// fluid's −ε∇p term holds its reaction).
    pub pressure_force: Vec3,
}

/// The restartable state of a coupled fluid: named arrays of numbers (stored under
/// `/checkpoint/fluid/<name>`), whatever the implementation needs to continue the same
/// trajectory.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FluidState {
    /// (name, values) pairs.
    pub arrays: Vec<(String, Vec<f64>)>,
}

impl FluidState {
    /// Appends an array.
    pub fn push(&mut self, name: &str, values: Vec<f64>) {
        self.arrays.push((name.to_string(), values));
    }

    /// The array `name` with `len` values.
    pub fn get(&self, name: &str, len: usize) -> Result<&[f64]> {
        let values = self
            .arrays
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
            .ok_or_else(|| Error::Invalid {
                parameter: format!("checkpoint.fluid.{name}"),
                reason: "missing from the checkpoint (written without this fluid?)".into(),
            })?;
        if values.len() != len {
            return Err(Error::Invalid {
                parameter: format!("checkpoint.fluid.{name}"),
                reason: format!(
                    "{} values stored, {len} expected: the checkpoint is of another grid",
                    values.len()
                ),
            });
        }
        Ok(values)
    }
}

/// The cell fields of a coupled fluid on its uniform grid (C order, index
/// (i·ny + j)·nz + k), for output and diagnostics.
#[derive(Clone, Copy, Debug)]
pub struct FluidFields<'a> {
    /// Lower corner of the grid, m.
    pub lo: Vec3,
    /// Cell edge lengths, m.
    pub spacing: Vec3,
    /// Cells per axis.
    pub cells: [usize; 3],
    /// Interstitial velocity per cell, m/s (the superficial velocity is ε u).
    pub velocity: &'a [Vec3],
    /// Pressure per cell, Pa.
    pub pressure: &'a [f64],
    /// Void fraction per cell.
    pub voidage: &'a [f64],
    /// Mean inlet minus mean outlet pressure, Pa.
    pub pressure_drop: f64,
    /// Flow rate through the outlets over their area, m/s.
    pub superficial_velocity: f64,
}

/// A fluid that exchanges momentum with the particles. `crates/fluid` implements it for
/// the finite-volume solver; [`Flow`] implements it for prescribed fields.
///
/// The simulation calls [`exchange`](Self::exchange) every [`interval`](Self::interval)
/// DEM steps (the fluid sees the particles and advances to the current time) and
/// [`add_forces`](Self::add_forces) at every DEM step (the particles see the fluid,
/// with the fluid field held between exchanges).
pub trait FluidCoupling: Send + Sync {
    /// Exchanges with the particles and advances the fluid to `time` (s).
    fn exchange(&mut self, view: &CouplingView<'_>, time: f64) -> Result<()>;
    /// Adds the hydrodynamic force (N) and torque (N m) on every particle. A coupling may
    /// leave a linear drag −γ_i v_i out of `force` and add its coefficient γ_i (kg/s) to
    /// `damping` instead: the integrator then applies it exactly over each half kick
    /// (`crate::integrate`), so drag relaxation times m/γ shorter than the step (dense
    /// cells) stay stable without capping the drag. A coupling may update what it holds
    /// per particle between exchanges (the fields at a particle's new position); the
    /// forces must depend only on the coupling's state and `view`, so that they are the
    /// same for any thread count and after a restart.
    fn add_forces(
        &mut self,
        view: &CouplingView<'_>,
        force: &mut [Vec3],
        torque: &mut [Vec3],
        damping: &mut [f64],
    );
    /// DEM steps between exchanges.
    fn interval(&self) -> u64 {
        1
    }
    /// The momentum exchanged at the last exchange (None: the fluid does not respond to
    /// the particles, or there was no exchange yet).
    fn last_balance(&self) -> Option<ExchangeBalance> {
        None
    }
    /// The fluid's cell fields (None: a prescribed field without a grid).
    fn fields(&self) -> Option<FluidFields<'_>> {
        None
    }
    /// The fluid's restartable state (None: nothing to save).
    fn state(&self) -> Option<FluidState> {
        None
    }
    /// Continues from a state saved by [`FluidCoupling::state`].
    fn restore(&mut self, _state: &FluidState) -> Result<()> {
        Ok(())
    }
    /// Integral state of a solved fluid (None for a prescribed field).
    fn observables(&self) -> Option<FluidObservables> {
        None
    }
    /// Particles were inserted or deleted since the last exchange: their appearance or
    /// removal is not a flow, so the next exchange must not read the voidage jump as
    /// ∂ε/∂t in continuity (SPEC §5).
    fn particles_changed(&mut self) {}
    /// The particles were reordered: the one at index k is the one that was at
    /// `order[k]` (what the coupling holds per particle must follow).
    fn particles_reordered(&mut self, _order: &[u32]) {}
    /// The fluid velocity a particle at `x` (m) sees now (m/s): what particles inserted
    /// into the flow start with.
    fn velocity_at(&self, _x: &Vec3) -> Vec3 {
        Vec3::zeros()
    }
    /// Seconds spent in the parts of the exchanges (None: not measured).
    fn timings(&self) -> Option<crate::timing::CouplingTimings> {
        None
    }
}

/// Integral quantities of a solved fluid that protocols and series read (SPEC §8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FluidObservables {
    /// Mean inlet-face minus mean outlet-face pressure, Pa.
    pub pressure_drop: f64,
    /// Flow rate through the outlet face over its area, m/s.
    pub superficial_velocity: f64,
    /// Mean void fraction over the fluid (non-solid) cells.
    pub mean_voidage: f64,
    /// Fluid steps (exchanges) so far in this run: with the two sums below, window means
    /// of the pressure drop and superficial velocity (SPEC §8, time-averaged windows)
    /// are differences of two readings.
    pub steps: u64,
    /// Σ of the pressure drop after each fluid step, Pa.
    pub pressure_drop_sum: f64,
    /// Σ of the superficial velocity after each fluid step, m/s.
    pub superficial_velocity_sum: f64,
}

/// A prescribed fluid velocity field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Flow {
    /// Fluid at rest (particles still feel Stokes drag against their own motion).
    Quiescent,
    /// Uniform velocity, m/s.
    Uniform {
        /// Velocity, m/s.
        velocity: Vec3,
    },
    /// Plane Poiseuille flow between plates at `lo` and `hi` along `normal_axis`, flowing
    /// along `flow_axis` with mean velocity `mean`: u = 6 ū s (1 − s), s = (y − lo)/(hi − lo).
    PlanePoiseuille {
        /// Axis of the flow (0, 1, 2).
        flow_axis: usize,
        /// Axis normal to the plates.
        normal_axis: usize,
        /// Lower plate position, m.
        lo: f64,
        /// Upper plate position, m.
        hi: f64,
        /// Mean velocity, m/s.
        mean: f64,
    },
    /// A velocity field sampled on a regular grid of nodes (e.g. from another solver or a
    /// user function), interpolated trilinearly; positions outside are clamped to the grid.
    Grid {
        /// Position of node (0, 0, 0), m.
        lo: Vec3,
        /// Node spacing per axis, m.
        spacing: Vec3,
        /// Nodes per axis (≥ 2 each).
        dims: [usize; 3],
        /// Velocities, m/s, node (i, j, k) at index (i·ny + j)·nz + k (C order of a numpy
        /// array of shape (nx, ny, nz, 3)).
        velocity: Vec<Vec3>,
    },
    /// Happel's sphere-in-cell Stokes flow past a spherical collector ([`happel`]): the
    /// packed-bed unit cell of the single-collector efficiency. Zero inside the collector,
    /// the approach flow beyond the cell radius b = a_c/(1 − ε)^{1/3}.
    Happel {
        /// Collector centre, m.
        centre: Vec3,
        /// Collector radius a_c, m.
        radius: f64,
        /// Porosity ε of the bed the cell stands for (0 < ε < 1).
        porosity: f64,
        /// Approach (superficial) velocity U ê, m/s (non-zero).
        velocity: Vec3,
    },
}

impl Flow {
    /// Checks the field's parameters.
    pub fn validated(self) -> Result<Self> {
        match &self {
            Flow::Quiescent => {}
            Flow::Uniform { velocity } => {
                for k in 0..3 {
                    Check::new("flow.velocity", "m/s", velocity[k]).finite()?;
                }
            }
            Flow::PlanePoiseuille {
                flow_axis,
                normal_axis,
                lo,
                hi,
                mean,
            } => {
                if *flow_axis > 2 || *normal_axis > 2 || flow_axis == normal_axis {
                    return Err(Error::Invalid {
                        parameter: "flow axes".into(),
                        reason: "flow_axis and normal_axis must be different axes 0, 1 or 2".into(),
                    });
                }
                Check::new("flow.lo", "m", *lo).finite()?;
                Check::new("flow.hi - flow.lo", "m", hi - lo).positive()?;
                Check::new("flow.mean", "m/s", *mean).finite()?;
            }
            Flow::Grid {
                lo,
                spacing,
                dims,
                velocity,
            } => {
                for k in 0..3 {
                    Check::new("flow.lo", "m", lo[k]).finite()?;
                    Check::new("flow.spacing", "m", spacing[k]).positive()?;
                    if dims[k] < 2 {
                        return Err(Error::Invalid {
                            parameter: "flow.dims".into(),
                            reason: format!(
                                "axis {k} has {} nodes; at least 2 are needed",
                                dims[k]
                            ),
                        });
                    }
                }
                if velocity.len() != dims.iter().product::<usize>() {
                    return Err(Error::Invalid {
                        parameter: "flow.velocity".into(),
                        reason: format!("{} vectors for {:?} nodes", velocity.len(), dims),
                    });
                }
                if !velocity.iter().all(|v| v.iter().all(|c| c.is_finite())) {
                    return Err(Error::Invalid {
                        parameter: "flow.velocity".into(),
                        reason: "non-finite value (m/s)".into(),
                    });
                }
            }
            Flow::Happel {
                centre,
                radius,
                porosity,
                velocity,
            } => {
                for k in 0..3 {
                    Check::new("flow.centre", "m", centre[k]).finite()?;
                    Check::new("flow.velocity", "m/s", velocity[k]).finite()?;
                }
                Check::new("flow.radius", "m", *radius).positive()?;
                if !(*porosity > 0.0 && *porosity < 1.0) {
                    return Err(Error::Invalid {
                        parameter: "flow.porosity".into(),
                        reason: format!("must be in (0, 1) (dimensionless), got {porosity}"),
                    });
                }
                if velocity.norm() == 0.0 {
                    return Err(Error::Invalid {
                        parameter: "flow.velocity".into(),
                        reason: "the approach velocity (m/s) must be non-zero".into(),
                    });
                }
            }
        }
        Ok(self)
    }

    /// The Happel cell's geometry (None for the other fields).
    fn happel(&self) -> Option<happel::Cell<'_>> {
        match self {
            Flow::Happel {
                centre,
                radius,
                porosity,
                velocity,
            } => Some(happel::Cell {
                centre,
                radius: *radius,
                porosity: *porosity,
                velocity,
            }),
            _ => None,
        }
    }

    /// Fluid velocity at `x`, m/s.
    pub fn velocity(&self, x: &Vec3) -> Vec3 {
        match self {
            Flow::Quiescent => Vec3::zeros(),
            Flow::Uniform { velocity } => *velocity,
            Flow::Happel { .. } => self.happel().map_or(Vec3::zeros(), |c| c.velocity(x)),
            Flow::PlanePoiseuille {
                flow_axis,
                normal_axis,
                lo,
                hi,
                mean,
            } => {
                let s = ((x[*normal_axis] - lo) / (hi - lo)).clamp(0.0, 1.0);
                let mut u = Vec3::zeros();
                u[*flow_axis] = 6.0 * mean * s * (1.0 - s);
                u
            }
            Flow::Grid {
                lo,
                spacing,
                dims,
                velocity,
            } => {
                let mut base = [0usize; 3];
                let mut frac = [0.0; 3];
                for k in 0..3 {
                    let u = ((x[k] - lo[k]) / spacing[k]).clamp(0.0, (dims[k] - 1) as f64);
                    base[k] = (u.floor() as usize).min(dims[k] - 2);
                    frac[k] = u - base[k] as f64;
                }
                let at = |i: usize, j: usize, k: usize| velocity[(i * dims[1] + j) * dims[2] + k];
                let mut u = Vec3::zeros();
                for (di, wi) in [(0, 1.0 - frac[0]), (1, frac[0])] {
                    for (dj, wj) in [(0, 1.0 - frac[1]), (1, frac[1])] {
                        for (dk, wk) in [(0, 1.0 - frac[2]), (1, frac[2])] {
                            u += at(base[0] + di, base[1] + dj, base[2] + dk) * (wi * wj * wk);
                        }
                    }
                }
                u
            }
        }
    }

    /// Vorticity ∇×u at `x`, 1/s (grids: central differences of the interpolant over
    /// half a node spacing).
    pub fn vorticity(&self, x: &Vec3) -> Vec3 {
        match self {
            Flow::Quiescent | Flow::Uniform { .. } => Vec3::zeros(),
            Flow::Happel { .. } => self.happel().map_or(Vec3::zeros(), |c| c.vorticity(x)),
            Flow::Grid { spacing, .. } => {
                let mut d = [Vec3::zeros(); 3]; // d[k] = ∂u/∂x_k
                for k in 0..3 {
                    let mut h = Vec3::zeros();
                    h[k] = 0.25 * spacing[k];
                    d[k] = (self.velocity(&(x + h)) - self.velocity(&(x - h))) / (2.0 * h[k]);
                }
                Vec3::new(d[1].z - d[2].y, d[2].x - d[0].z, d[0].y - d[1].x)
            }
            Flow::PlanePoiseuille {
                flow_axis,
                normal_axis,
                lo,
                hi,
                mean,
            } => {
                let h = hi - lo;
                let s = ((x[*normal_axis] - lo) / h).clamp(0.0, 1.0);
                let dudy = 6.0 * mean * (1.0 - 2.0 * s) / h;
                // ∇×u for u = u_f(y) e_f: (e_y × e_f) du/dy, with e_y the normal axis
                let mut ey = Vec3::zeros();
                ey[*normal_axis] = 1.0;
                let mut ef = Vec3::zeros();
                ef[*flow_axis] = 1.0;
                ey.cross(&ef) * dudy
            }
        }
    }
}

impl FluidCoupling for Flow {
    /// A prescribed field does not respond to the particles.
    fn exchange(&mut self, _view: &CouplingView<'_>, _time: f64) -> Result<()> {
        Ok(())
    }

    fn velocity_at(&self, x: &Vec3) -> Vec3 {
        self.velocity(x)
    }

    /// Stokes drag and torque, explicit (no damping: a prescribed field's particles have
    /// relaxation times far above the step); with `view.exact_drag`, F₀ = 6πη a_h u with
    /// γ = 6πη a_h into `damping`, and T₀ = 8πη a_h³ ½∇×u.
    fn add_forces(
        &mut self,
        view: &CouplingView<'_>,
        force: &mut [Vec3],
        torque: &mut [Vec3],
        damping: &mut [f64],
    ) {
        let eta = view.viscosity;
        if view.exact_drag {
            for i in 0..view.x.len() {
                let a = view.hydrodynamic_radius[i];
                let gamma = 6.0 * PI * eta * a;
                force[i] += gamma * self.velocity(&view.x[i]);
                damping[i] += gamma;
                torque[i] += 8.0 * PI * eta * a.powi(3) * (0.5 * self.vorticity(&view.x[i]));
            }
            return;
        }
        for i in 0..view.x.len() {
            let a = view.hydrodynamic_radius[i];
            force[i] += 6.0 * PI * eta * a * (self.velocity(&view.x[i]) - view.v[i]);
            torque[i] +=
                8.0 * PI * eta * a.powi(3) * (0.5 * self.vorticity(&view.x[i]) - view.w[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poiseuille_profile_mean_and_vorticity() {
        let f = Flow::PlanePoiseuille {
            flow_axis: 0,
            normal_axis: 2,
            lo: 0.0,
            hi: 2.0,
            mean: 1.0,
        }
        .validated()
        .unwrap();
        // centre: 1.5 × mean; walls: 0
        assert!((f.velocity(&Vec3::new(0.0, 0.0, 1.0)).x - 1.5).abs() < 1e-15);
        assert_eq!(f.velocity(&Vec3::new(0.0, 0.0, 0.0)).x, 0.0);
        // mean over the gap by Simpson's rule (exact for a parabola)
        let u = |z: f64| f.velocity(&Vec3::new(0.0, 0.0, z)).x;
        let mean = (u(0.0) + 4.0 * u(1.0) + u(2.0)) / 6.0;
        assert!((mean - 1.0).abs() < 1e-15);
        // ω_y = ∂u_x/∂z = 6ū/h at the lower wall = 3 1/s; ∇×(u_x(z) e_x) = (0, ∂u_x/∂z, 0)
        let w = f.vorticity(&Vec3::new(0.0, 0.0, 0.0));
        assert!((w - Vec3::new(0.0, 3.0, 0.0)).norm() < 1e-14, "{w}");
    }

    #[test]
    fn stokes_drag_of_a_particle_at_rest_in_uniform_flow() {
        let mut f = Flow::Uniform {
            velocity: Vec3::new(1e-3, 0.0, 0.0),
        };
        let (x, v, w, a) = ([Vec3::zeros()], [Vec3::zeros()], [Vec3::zeros()], [1e-6]);
        let view = CouplingView {
            x: &x,
            v: &v,
            w: &w,
            hydrodynamic_radius: &a,
            mass: &[1e-14],
            dt: 1e-9,
            viscosity: 1e-3,
            exact_drag: false,
        };
        let (mut force, mut torque, mut damping) = ([Vec3::zeros()], [Vec3::zeros()], [0.0]);
        f.add_forces(&view, &mut force, &mut torque, &mut damping);
        assert_eq!(damping[0], 0.0); // a prescribed field's drag is explicit
        assert_eq!(f.interval(), 1);
        // 6π · 1e-3 · 1e-6 · 1e-3 = 1.884956e-11 N
        assert!((force[0].x - 1.884_955_6e-11).abs() < 1e-18);
        assert_eq!(torque[0], Vec3::zeros());
    }

    #[test]
    fn grid_interpolates_linear_fields_exactly() {
        // u = (a + b·y, 0, 0) sampled on nodes is reproduced exactly inside the grid and its
        // vorticity is (0, 0, −b)
        let (nx, ny, nz) = (3, 4, 2);
        let h = 1e-6;
        let mut v = Vec::new();
        for _i in 0..nx {
            for j in 0..ny {
                for _k in 0..nz {
                    v.push(Vec3::new(1e-3 + 50.0 * (j as f64 * h), 0.0, 0.0));
                }
            }
        }
        let f = Flow::Grid {
            lo: Vec3::zeros(),
            spacing: Vec3::new(h, h, h),
            dims: [nx, ny, nz],
            velocity: v,
        }
        .validated()
        .unwrap();
        let x = Vec3::new(1.3 * h, 2.7 * h, 0.4 * h);
        assert!((f.velocity(&x).x - (1e-3 + 50.0 * 2.7 * h)).abs() < 1e-15);
        assert!((f.vorticity(&x) - Vec3::new(0.0, 0.0, -50.0)).norm() < 1e-6);
        // outside: clamped to the last node
        assert!((f.velocity(&Vec3::new(0.0, 10.0 * h, 0.0)).x - (1e-3 + 150.0 * h)).abs() < 1e-15);
    }

    #[test]
    fn grid_of_wrong_size_is_refused() {
        let f = Flow::Grid {
            lo: Vec3::zeros(),
            spacing: Vec3::new(1.0, 1.0, 1.0),
            dims: [2, 2, 2],
            velocity: vec![Vec3::zeros(); 7],
        };
        assert!(
            f.validated()
                .unwrap_err()
                .to_string()
                .contains("flow.velocity")
        );
    }

    #[test]
    fn happel_is_checked_and_round_trips() {
        let f = Flow::Happel {
            centre: Vec3::zeros(),
            radius: 150e-6,
            porosity: 0.4,
            velocity: Vec3::new(0.0, 0.0, 4.0 / 86400.0),
        };
        let json = serde_json::to_string(&f).unwrap();
        assert_eq!(serde_json::from_str::<Flow>(&json).unwrap(), f);
        let x = Vec3::new(0.0, 160e-6, 0.0);
        assert!(f.velocity(&x).z > 0.0 && f.vorticity(&x).norm() > 0.0);
        let err = |f: Flow| f.validated().unwrap_err().to_string();
        let bad = |porosity: f64, radius: f64, u: f64| Flow::Happel {
            centre: Vec3::zeros(),
            radius,
            porosity,
            velocity: Vec3::new(u, 0.0, 0.0),
        };
        assert!(err(bad(1.0, 1e-4, 1.0)).contains("flow.porosity"));
        assert!(err(bad(0.4, 0.0, 1.0)).contains("flow.radius"));
        assert!(err(bad(0.4, 1e-4, 0.0)).contains("flow.velocity"));
        assert!(bad(0.4, 1e-4, 1.0).validated().is_ok());
    }

    #[test]
    fn bad_axes_refused() {
        let f = Flow::PlanePoiseuille {
            flow_axis: 1,
            normal_axis: 1,
            lo: 0.0,
            hi: 1.0,
            mean: 1.0,
        };
        assert!(f.validated().is_err());
    }
}
