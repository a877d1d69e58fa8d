//! One transient step (incremental projection, module docs) and the kernels it shares
//! with the steady solver: boundary values, face coefficients and operators, the
//! momentum solves, fluxes, divergence and the cell-centred velocity.
//!
//! A step commits the new state (velocities, pressure, voidage history, clock) only
//! after every solve succeeded and the result is finite.

use colloidem_core::Vec3;
use colloidem_core::error::Result;

use super::cg::{self, Precond, pcg};
use super::layout::{FaceBc, Layout};
use super::momentum::{RhsInputs, add_couplings, assemble_rhs};
use super::par::{self, for_chunks};
use super::{AXES, Boundary, CoefKey, Face, FluidSolver, InletFace, StepReport, pressure};

impl FluidSolver {
    /// The body of [`FluidSolver::step`]; commits the new state only on success.
    pub(super) fn transient_step(&mut self, dt: f64, time: f64) -> Result<StepReport> {
        let t_new = time + dt;
        let inv_dt = 1.0 / dt;
        self.update_boundary_values(t_new);
        self.ensure_coefficients(CoefKey::Transient(dt.to_bits()), inv_dt);
        let settings = self.config.settings.clone();
        let lay = &self.lay;
        let mut report = StepReport {
            outer_iterations: 1,
            substeps: 1,
            ..Default::default()
        };

        // old-level fluxes (for convection)
        for a in 0..3 {
            face_fluxes(
                lay,
                a,
                &self.u[a],
                &self.mom[a].eps_old_f,
                &mut self.flux[a],
            );
        }
        let hmin = lay.h.iter().cloned().fold(f64::INFINITY, f64::min);
        // diagonal preconditioning suffices while the viscous number ν Δt/h² is small
        let precond = if self.nu * dt / (hmin * hmin) < 0.5 {
            Precond::Jacobi
        } else {
            Precond::Multigrid
        };
        for a in 0..3 {
            report.momentum_iterations += self.solve_momentum(
                a,
                t_new,
                inv_dt,
                false,
                settings.momentum_tolerance,
                precond,
                &|| format!("momentum ({}) at t = {t_new:e} s", AXES[a]),
            )?;
        }

        // pressure correction
        self.fluxes_of_new();
        let lay = &self.lay;
        let flux = [&self.flux[0][..], &self.flux[1][..], &self.flux[2][..]];
        let pr = &mut self.pres;
        pressure::divergence(lay, flux, &mut pr.rhs);
        pressure::throughflow(lay, flux, &mut pr.tmp);
        let scale = par::norm(&pr.tmp);
        let vol = lay.volume();
        {
            let (eps, eps_old, diag) = (&self.eps, &self.eps_old, &pr.mg.fine().diag);
            let ch = par::elem_chunk(pr.rhs.len());
            for_chunks(&mut pr.rhs, ch, |s, out| {
                for (o, v) in out.iter_mut().enumerate() {
                    let c = s + o;
                    *v = if diag[c] > 0.0 {
                        -(*v + vol * (eps[c] - eps_old[c]) * inv_dt)
                    } else {
                        0.0
                    };
                }
            });
        }
        par::copy(&pr.rhs, &mut pr.tmp);
        // boundary-pressure increments: Dirichlet values of φ on the pressure faces
        let mut phi_bc = [0.0; 6];
        for (f, v) in phi_bc.iter_mut().enumerate() {
            *v = self.pbc[f] - self.pbc_old[f];
        }
        if phi_bc.iter().any(|&v| v != 0.0) {
            for pf in &self.pfaces {
                let m = &self.mom[pf.axis];
                let w =
                    lay.area(pf.axis) * m.eps_f[pf.face] * m.coef[pf.face] / (0.5 * lay.h[pf.axis]);
                pr.rhs[pf.cell] += w * phi_bc[Face::new(pf.axis, pf.outward > 0.0).index()];
            }
        }
        if !pr.floating.is_empty() {
            pr.floating.project(&mut pr.rhs);
        }
        let floating = if pr.floating.is_empty() {
            None
        } else {
            Some(&mut pr.floating)
        };
        let out = pcg(
            &mut pr.mg,
            &pr.rhs,
            &mut self.phi,
            &mut pr.cg,
            settings.pressure_tolerance,
            1e-14 * scale,
            settings.max_linear_iterations,
            Precond::Multigrid,
            floating,
            &|| format!("pressure at t = {t_new:e} s"),
        );
        let out = match out {
            Ok(o) => o,
            Err(e) => {
                self.phi.fill(0.0);
                return Err(e);
            }
        };
        report.pressure_iterations = out.iterations;
        report.residual = out.relative;
        for a in 0..3 {
            let m = &mut self.mom[a];
            pressure::correct(
                lay,
                a,
                &self.unknown[a],
                &m.coef,
                &self.phi,
                &phi_bc,
                &mut m.unew,
            );
        }
        {
            // rotational form: p^{n+1} = p^n + φ − ρν (∇·(εu*) + ∂ε/∂t)/ε², the divergence
            // being −rhs/V (rhs of the Poisson equation before any boundary term)
            let (p, phi, diag, b, eps) =
                (&self.p, &self.phi, &pr.mg.fine().diag, &pr.tmp, &self.eps);
            let rot = if settings.rotational {
                self.rho * self.nu / vol
            } else {
                0.0
            };
            let ch = par::elem_chunk(pr.pnew.len());
            for_chunks(&mut pr.pnew, ch, |s, out| {
                for (o, v) in out.iter_mut().enumerate() {
                    let c = s + o;
                    *v = if diag[c] > 0.0 {
                        p[c] + phi[c] + rot * b[c] / (eps[c] * eps[c])
                    } else {
                        p[c]
                    };
                }
            });
        }
        let (max_div, rel_div) = self.divergence_of_new(inv_dt);
        if !(max_div.is_finite() && self.pres.pnew.iter().all(|v| v.is_finite())) {
            self.phi.fill(0.0);
            return Err(cg::non_finite(
                &format!("fluid step at t = {t_new:e} s"),
                max_div,
            ));
        }
        report.max_divergence = max_div;
        report.relative_divergence = rel_div;

        // commit
        for a in 0..3 {
            std::mem::swap(&mut self.u[a], &mut self.mom[a].unew);
        }
        std::mem::swap(&mut self.p, &mut self.pres.pnew);
        if self.eps_old != self.eps {
            self.eps_old.copy_from_slice(&self.eps);
            for m in self.mom.iter_mut() {
                m.eps_old_f.copy_from_slice(&m.eps_f);
            }
        }
        self.pbc_old = self.pbc;
        self.time = t_new;
        self.steps += 1;
        self.update_cell_velocity();
        Ok(report)
    }

    /// Solves momentum component `a` into `mom[a].unew` (returns the CG iterations):
    /// u_new ← u with the inlet values at time `t`, the right-hand side (module docs,
    /// predictor) with the deferred wall couplings, then PCG to `tol`. Transient: the
    /// old-level ε^n and boundary pressures of the last step; `steady`: the current ε (the
    /// pseudo-time term) and boundary pressures. `what` names the solve in errors.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn solve_momentum(
        &mut self,
        a: usize,
        t: f64,
        inv_dt: f64,
        steady: bool,
        tol: f64,
        precond: Precond,
        what: &dyn Fn() -> String,
    ) -> Result<usize> {
        let m = &mut self.mom[a];
        par::copy(&self.u[a], &mut m.unew);
        for x in self.inlets.iter().filter(|x| x.axis == a) {
            m.unew[x.face] = inlet_value(&self.config.boundaries, x, &self.eps, t);
        }
        let inp = RhsInputs {
            lay: &self.lay,
            a,
            unknown: &self.unknown[a],
            u: &self.u[a],
            flux: [&self.flux[0], &self.flux[1], &self.flux[2]],
            eps_f: &m.eps_f,
            eps_old_f: if steady { &m.eps_f } else { &m.eps_old_f },
            kup_f: &m.kup_f,
            p: &self.p,
            pbc: if steady { self.pbc } else { self.pbc_old },
            inv_dt,
            rho: self.rho,
            body: self.config.body_force[a],
            convection: self.config.settings.convection,
        };
        assemble_rhs(&inp, &mut m.rhs);
        add_couplings(&m.parts, &m.unew, &self.u[a], &mut m.rhs);
        let out = pcg(
            &mut m.mg,
            &m.rhs,
            &mut m.unew,
            &mut m.cg,
            tol,
            0.0,
            self.config.settings.max_linear_iterations,
            precond,
            None,
            what,
        )?;
        Ok(out.iterations)
    }

    /// Pressures of the pressure conditions at time `t`.
    pub(super) fn update_boundary_values(&mut self, t: f64) {
        for f in Face::ALL {
            if let FaceBc::Bc(i) = self.lay.bc[f.index()] {
                self.pbc[f.index()] = self.config.boundaries[i].pressure_at(t);
            }
        }
    }

    /// Rebuilds the face coefficients and operators if Δt (or the mode) or the particle
    /// fields changed.
    pub(super) fn ensure_coefficients(&mut self, key: CoefKey, inv_dt: f64) {
        if self.coef_key == Some(key) && !self.fields_dirty {
            return;
        }
        let lay = &self.lay;
        for a in 0..3 {
            let m = &mut self.mom[a];
            let d = lay.fd[a];
            let area = lay.area(a);
            let (eps, kpf, kup, darcy, unknown, rho) = (
                &self.eps,
                &self.kpf,
                &self.kup[a],
                &self.darcy,
                &self.unknown[a],
                self.rho,
            );
            let op = m.mg.fine_mut();
            let eps_old = &self.eps_old;
            let out = [
                &mut m.eps_f,
                &mut m.eps_old_f,
                &mut m.kup_f,
                &mut m.coef,
                &mut op.extra,
            ]
            .map(|v| par::SharedMut(v.as_mut_ptr()));
            let nf = lay.nface(a);
            par::for_row_starts(d, |q0, q1, base| {
                let rc = lay.row_cells(a, q0, q1);
                for k in 0..d[2] {
                    let (f, q) = (base + k, [q0, q1, k]);
                    let (lo, hi) = rc.at(k);
                    let avg = |v: &[f64], none: f64| match (lo, hi) {
                        (Some(l), Some(h)) => 0.5 * (v[l] + v[h]),
                        (Some(c), None) | (None, Some(c)) => v[c],
                        _ => none,
                    };
                    let e = avg(eps, 1.0);
                    let alpha = e * inv_dt + avg(kpf, 0.0) / rho + avg(darcy, 0.0);
                    let vol = lay.cv_length(a, q[a]) * area;
                    assert!(f < nf);
                    // SAFETY: every array has nf elements and each index is written by one
                    // iteration only.
                    unsafe {
                        out[0].write(f, e);
                        out[1].write(f, avg(eps_old, 1.0));
                        out[2].write(f, avg(kup, 0.0) / rho);
                        out[3].write(f, if alpha > 0.0 { e / (rho * alpha) } else { 0.0 });
                        out[4].write(f, if unknown[f] { vol * alpha } else { 0.0 });
                    }
                }
            });
            m.mg.rebuild();
        }
        let unknown = [
            &self.unknown[0][..],
            &self.unknown[1][..],
            &self.unknown[2][..],
        ];
        let eps_f = [
            &self.mom[0].eps_f[..],
            &self.mom[1].eps_f[..],
            &self.mom[2].eps_f[..],
        ];
        let coef = [
            &self.mom[0].coef[..],
            &self.mom[1].coef[..],
            &self.mom[2].coef[..],
        ];
        pressure::assemble_poisson(lay, unknown, eps_f, coef, self.pres.mg.fine_mut());
        self.pres.mg.rebuild();
        self.coef_key = Some(key);
        self.fields_dirty = false;
    }

    /// max |∇·(εu) + ∂ε/∂t| of the velocities in `mom[a].unew` (1/s), and relative to
    /// the largest cell throughflow.
    fn divergence_of_new(&mut self, inv_dt: f64) -> (f64, f64) {
        self.fluxes_of_new();
        self.divergence_from_fluxes(inv_dt)
    }

    /// flux ← A ε_f u of the velocities in `mom[a].unew`, every axis.
    pub(super) fn fluxes_of_new(&mut self) {
        for a in 0..3 {
            face_fluxes(
                &self.lay,
                a,
                &self.mom[a].unew,
                &self.mom[a].eps_f,
                &mut self.flux[a],
            );
        }
    }

    /// As [`Self::divergence_of_new`] from the fluxes in `self.flux`.
    pub(super) fn divergence_from_fluxes(&mut self, inv_dt: f64) -> (f64, f64) {
        let lay = &self.lay;
        let flux = [&self.flux[0][..], &self.flux[1][..], &self.flux[2][..]];
        let pr = &mut self.pres;
        pressure::divergence(lay, flux, &mut pr.r);
        pressure::throughflow(lay, flux, &mut pr.tmp);
        let vol = lay.volume();
        let (eps, eps_old, solid, r, tmp) = (&self.eps, &self.eps_old, &self.solid, &pr.r, &pr.tmp);
        let n = r.len();
        let max_div = par::max_blocks(n, |s, e| {
            (s..e)
                .filter(|&c| !solid[c])
                .map(|c| (r[c] / vol + (eps[c] - eps_old[c]) * inv_dt).abs())
                .fold(0.0, f64::max)
        });
        let max_flow = par::max_blocks(n, |s, e| (s..e).map(|c| tmp[c] / vol).fold(0.0, f64::max));
        (
            max_div,
            if max_flow > 0.0 {
                max_div / max_flow
            } else {
                0.0
            },
        )
    }

    /// Cell-centred velocities from the face values.
    pub(super) fn update_cell_velocity(&mut self) {
        let lay = &self.lay;
        let (u, solid) = (&self.u, &self.solid);
        par::for_rows(lay.n, &mut self.ucell, |i, j, row| {
            let rf = [0, 1, 2].map(|a| lay.row_faces(a, i, j));
            let base = lay.cell([i, j, 0]);
            for (k, v) in row.iter_mut().enumerate() {
                if solid[base + k] {
                    *v = Vec3::zeros();
                    continue;
                }
                for a in 0..3 {
                    let (fl, fh) = rf[a].at(k);
                    v[a] = 0.5 * (u[a][fl] + u[a][fh]);
                }
            }
        });
    }
}

/// Face value of a velocity inlet at time t: ε u·n = the schedule's velocity, inward.
fn inlet_value(boundaries: &[Boundary], x: &InletFace, eps: &[f64], t: f64) -> f64 {
    match &boundaries[x.bc] {
        Boundary::VelocityInlet { velocity, .. } => x.sign * velocity.value(t) / eps[x.cell],
        _ => 0.0,
    }
}

/// flux ← A_a ε_f u on the faces of axis a.
pub(super) fn face_fluxes(lay: &Layout, a: usize, u: &[f64], eps_f: &[f64], flux: &mut [f64]) {
    let area = lay.area(a);
    let ch = par::elem_chunk(flux.len());
    for_chunks(flux, ch, |s, o| {
        let len = o.len();
        for (v, (e, x)) in o
            .iter_mut()
            .zip(eps_f[s..s + len].iter().zip(&u[s..s + len]))
        {
            *v = area * e * x;
        }
    });
}
