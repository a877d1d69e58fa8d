//! Steady state: Picard iterations, each solving the coupled Stokes–Brinkman problem
//! `Ã u + Ĝ p = f̃, D̃ u = 0` by CG on the pressure Schur complement (module docs).

use std::sync::atomic::{AtomicBool, Ordering};

use colloidem_core::error::{Error, Result};

use super::cg::{Precond, pcg};
use super::par::{self, for_chunks};
use super::transient::face_fluxes;
use super::{AXES, CoefKey, FluidSolver, StepReport, pressure};

/// Relative tolerance of the inner momentum solves (Ã y = w) of the Schur operator.
const INNER_TOL: f64 = 1e-12;

impl FluidSolver {
    pub(super) fn steady(
        &mut self,
        tol: f64,
        max_iterations: usize,
        stop: &AtomicBool,
    ) -> Result<StepReport> {
        let interrupted = |outer: usize| Error::Invalid {
            parameter: "solve_steady".into(),
            reason: format!(
                "interrupted in outer iteration {outer}; the fluid holds the last complete iterate"
            ),
        };
        let g = &self.config.grid;
        let lmax = (0..3).map(|a| g.hi[a] - g.lo[a]).fold(0.0, f64::max);
        let dtau = 1e4 * lmax * lmax / self.nu;
        let inv_dt = 1.0 / dtau;
        let t = self.time;
        self.update_boundary_values(t);
        self.ensure_coefficients(CoefKey::Steady(dtau.to_bits()), inv_dt);
        let settings = self.config.settings.clone();
        let mut report = StepReport::default();
        let mut change = f64::INFINITY;
        let (mut previous, mut growing) = (f64::INFINITY, 0usize);
        // round-off of the fluxes the forcing can drive: floor of the continuity residual
        let amin = (0..3)
            .map(|a| self.lay.area(a))
            .fold(f64::INFINITY, f64::min);
        let vscale = self.velocity_scale(t);
        let flux_floor = 1e-14 * vscale * amin * (self.lay.ncell as f64).sqrt();
        for outer in 1..=max_iterations {
            if stop.load(Ordering::Relaxed) {
                return Err(interrupted(outer));
            }
            let lay = &self.lay;
            // momentum at the current pressure (convection and wall coupling lagged)
            for a in 0..3 {
                face_fluxes(lay, a, &self.u[a], &self.mom[a].eps_f, &mut self.flux[a]);
            }
            for a in 0..3 {
                report.momentum_iterations += self.solve_momentum(
                    a,
                    t,
                    inv_dt,
                    true,
                    INNER_TOL,
                    Precond::Multigrid,
                    &|| format!("steady momentum ({})", AXES[a]),
                )?;
            }
            // continuity residual r = −D̃ u
            self.fluxes_of_new();
            let lay = &self.lay;
            let pr = &mut self.pres;
            {
                let flux = [&self.flux[0][..], &self.flux[1][..], &self.flux[2][..]];
                pressure::divergence(lay, flux, &mut pr.r);
                pressure::throughflow(lay, flux, &mut pr.tmp);
            }
            let scale = par::norm(&pr.tmp);
            {
                let diag = &pr.mg.fine().diag;
                let ch = par::elem_chunk(pr.r.len());
                for_chunks(&mut pr.r, ch, |s, o| {
                    for (off, v) in o.iter_mut().enumerate() {
                        *v = if diag[s + off] > 0.0 { -*v } else { 0.0 };
                    }
                });
            }
            if !pr.floating.is_empty() {
                pr.floating.project(&mut pr.r);
            }
            par::copy(&self.p, &mut pr.pnew);
            let target = (settings.pressure_tolerance * scale)
                .max(flux_floor)
                .max(1e-300);
            let mut rr = par::dot(&pr.r, &pr.r);
            if !rr.is_finite() {
                return Err(super::cg::non_finite("steady continuity", rr));
            }
            if rr.sqrt() > target {
                // z = P r, d = z
                self.schur_precondition();
                let pr = &mut self.pres;
                par::copy(&pr.z, &mut pr.d);
                let mut rz = par::dot(&pr.r, &pr.z);
                let mut converged = false;
                for _ in 0..settings.max_linear_iterations {
                    if stop.load(Ordering::Relaxed) {
                        return Err(interrupted(outer));
                    }
                    report.pressure_iterations += 1;
                    // y_a = Ã⁻¹ Ĝ d, S d = −D̃ y
                    let lay = &self.lay;
                    for a in 0..3 {
                        let m = &mut self.mom[a];
                        pressure::gradient_op(
                            lay,
                            a,
                            &self.unknown[a],
                            &m.eps_f,
                            self.rho,
                            &self.pres.d,
                            &mut m.rhs,
                        );
                        par::zero(&mut m.y);
                        let out = pcg(
                            &mut m.mg,
                            &m.rhs,
                            &mut m.y,
                            &mut m.cg,
                            INNER_TOL,
                            0.0,
                            settings.max_linear_iterations,
                            Precond::Multigrid,
                            None,
                            &|| format!("steady Schur momentum ({})", AXES[a]),
                        )?;
                        report.momentum_iterations += out.iterations;
                        face_fluxes(lay, a, &m.y, &m.eps_f, &mut self.flux[a]);
                    }
                    let pr = &mut self.pres;
                    {
                        let flux = [&self.flux[0][..], &self.flux[1][..], &self.flux[2][..]];
                        pressure::divergence(lay, flux, &mut pr.sd);
                    }
                    {
                        let diag = &pr.mg.fine().diag;
                        let ch = par::elem_chunk(pr.sd.len());
                        for_chunks(&mut pr.sd, ch, |s, o| {
                            for (off, v) in o.iter_mut().enumerate() {
                                *v = if diag[s + off] > 0.0 { -*v } else { 0.0 };
                            }
                        });
                    }
                    let dsd = par::dot(&pr.d, &pr.sd);
                    if !(dsd.is_finite() && rz.is_finite()) {
                        return Err(super::cg::non_finite(
                            "steady pressure (Schur complement)",
                            dsd,
                        ));
                    }
                    if dsd <= 0.0 {
                        converged = true;
                        break;
                    }
                    let alpha = rz / dsd;
                    par::axpy(alpha, &pr.d, &mut pr.pnew);
                    for a in 0..3 {
                        let m = &mut self.mom[a];
                        par::axpy(-alpha, &m.y, &mut m.unew);
                    }
                    let pr = &mut self.pres;
                    par::axpy(-alpha, &pr.sd, &mut pr.r);
                    if !pr.floating.is_empty() {
                        pr.floating.project(&mut pr.r);
                    }
                    rr = par::dot(&pr.r, &pr.r);
                    if rr.sqrt() <= target {
                        converged = true;
                        break;
                    }
                    self.schur_precondition();
                    let pr = &mut self.pres;
                    let rz_new = par::dot(&pr.r, &pr.z);
                    let beta = rz_new / rz;
                    rz = rz_new;
                    par::xpby(&pr.z, beta, &mut pr.d);
                }
                if !converged {
                    return Err(Error::Invalid {
                        parameter: "steady pressure (Schur complement)".into(),
                        reason: format!(
                            "did not converge in {} iterations (residual {:.3e} of the throughflow, wanted {:.1e})",
                            settings.max_linear_iterations,
                            rr.sqrt() / scale.max(f64::MIN_POSITIVE),
                            settings.pressure_tolerance
                        ),
                    });
                }
            }
            // change of the velocity over this outer iteration
            let mut du: f64 = 0.0;
            let mut umax: f64 = 0.0;
            for a in 0..3 {
                let (un, uo) = (&self.mom[a].unew, &self.u[a]);
                du = du.max(par::max_blocks(un.len(), |s, e| {
                    (s..e).map(|f| (un[f] - uo[f]).abs()).fold(0.0, f64::max)
                }));
                umax = umax.max(par::max_blocks(un.len(), |s, e| {
                    un[s..e].iter().map(|v| v.abs()).fold(0.0, f64::max)
                }));
            }
            if !(du.is_finite() && umax.is_finite()) {
                return Err(super::cg::non_finite("steady velocity", du));
            }
            // relative to the largest velocity, with a floor far below any velocity the
            // forcing can drive (so that a fluid at rest converges despite round-off)
            let floor = 1e-10 * vscale;
            let umax = umax.max(floor);
            change = if umax > 0.0 { du / umax } else { 0.0 };
            for a in 0..3 {
                std::mem::swap(&mut self.u[a], &mut self.mom[a].unew);
            }
            std::mem::swap(&mut self.p, &mut self.pres.pnew);
            report.outer_iterations = outer;
            report.residual = change;
            if change < tol {
                break;
            }
            // the lagged convection diverges at higher Reynolds numbers: say so early
            growing = if outer > 2 && change > previous {
                growing + 1
            } else {
                0
            };
            previous = change;
            if growing >= 6 && change > 1e3 * tol {
                return Err(Error::Invalid {
                    parameter: "solve_steady".into(),
                    reason: format!(
                        "the outer iteration diverges (the velocity change grew for {growing} iterations, now \
                         {change:.3e}): the explicitly lagged convection of the steady solve needs a small Reynolds \
                         number (Re ≲ 1); reach this steady state by transient steps instead"
                    ),
                });
            }
        }
        if self.eps_old != self.eps {
            self.eps_old.copy_from_slice(&self.eps);
            for m in self.mom.iter_mut() {
                m.eps_old_f.copy_from_slice(&m.eps_f);
            }
        }
        self.pbc_old = self.pbc;
        self.update_cell_velocity();
        for a in 0..3 {
            face_fluxes(
                &self.lay,
                a,
                &self.u[a],
                &self.mom[a].eps_f,
                &mut self.flux[a],
            );
        }
        let (md, rd) = self.divergence_from_fluxes(0.0);
        report.max_divergence = md;
        report.relative_divergence = rd;
        if change >= tol {
            return Err(Error::Invalid {
                parameter: "solve_steady".into(),
                reason: format!(
                    "no steady state within {max_iterations} outer iterations: the velocity still changes by {change:.3e} \
                     (relative) per iteration, wanted < {tol:e}; raise max_iterations, or check that the flow has a \
                     steady state (walls, drag or a porous zone must resist it)"
                ),
            });
        }
        Ok(report)
    }

    /// A velocity no flow of this configuration exceeds by much (m/s): the largest of the
    /// inlet velocities, Δp L/η of the pressure conditions, |f| L²/η of the body force
    /// and the particle velocities, L the smallest domain extent.
    fn velocity_scale(&self, t: f64) -> f64 {
        let g = &self.config.grid;
        let l = (0..3)
            .map(|a| g.hi[a] - g.lo[a])
            .fold(f64::INFINITY, f64::min);
        let eta = self.config.viscosity;
        let mut v: f64 = self.config.body_force.norm() * l * l / eta;
        let (mut pmin, mut pmax) = (f64::INFINITY, f64::NEG_INFINITY);
        for b in &self.config.boundaries {
            match b {
                super::Boundary::VelocityInlet { velocity, .. } => {
                    v = v.max(velocity.value(t).abs())
                }
                _ => {
                    let p = b.pressure_at(t);
                    pmin = pmin.min(p);
                    pmax = pmax.max(p);
                }
            }
        }
        if pmax > pmin {
            v = v.max((pmax - pmin) * l / eta);
        }
        for (c, &k) in self.kpf.iter().enumerate() {
            if k > 0.0 {
                let up = (0..3).map(|a| self.kup[a][c].abs()).fold(0.0, f64::max) / k;
                v = v.max(up);
            }
        }
        v
    }

    /// z ← P⁻¹ r: the Cahouet–Chabard preconditioner of the Schur complement,
    /// ρν/(ε²V) r + M_α⁻¹ r (one V-cycle of the drag/Darcy-weighted Laplacian).
    fn schur_precondition(&mut self) {
        let pr = &mut self.pres;
        pr.mg.apply(&pr.r, &mut pr.z);
        let vol = self.lay.volume();
        let (r, eps, diag) = (&pr.r, &self.eps, &pr.mg.fine().diag);
        let k = self.rho * self.nu / vol;
        let ch = par::elem_chunk(pr.z.len());
        for_chunks(&mut pr.z, ch, |s, o| {
            for (off, v) in o.iter_mut().enumerate() {
                let c = s + off;
                if diag[c] > 0.0 {
                    *v += k / (eps[c] * eps[c]) * r[c];
                }
            }
        });
        if !pr.floating.is_empty() {
            pr.floating.project(&mut pr.z);
        }
    }
}
