//! Preconditioned conjugate gradients on a [`Multigrid`]'s fine operator, with the
//! multigrid V-cycle or the diagonal as preconditioner and an optional projection onto
//! the range of a singular (pure-Neumann) operator. Deterministic, allocation-free.

use colloidem_core::error::{Error, Result};

use super::multigrid::Multigrid;
use super::par;

/// Scratch vectors of one CG solve.
pub(crate) struct CgWork {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
}

impl CgWork {
    pub fn new(n: usize) -> Self {
        Self {
            r: vec![0.0; n],
            z: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
        }
    }
}

/// The floating (pure-Neumann) connected components of a pressure system: the solution
/// is defined up to a constant on each, and the right-hand side must sum to zero on each.
#[derive(Clone, Debug, Default)]
pub(crate) struct Floating {
    /// Component of each cell (`u32::MAX`: not floating).
    pub label: Vec<u32>,
    /// Cells per component.
    pub count: Vec<f64>,
    sums: Vec<f64>,
}

impl Floating {
    pub fn new(label: Vec<u32>, ncomp: usize) -> Self {
        let mut count = vec![0.0; ncomp];
        for &l in &label {
            if l != u32::MAX {
                count[l as usize] += 1.0;
            }
        }
        Self {
            label,
            count,
            sums: vec![0.0; ncomp],
        }
    }

    pub fn is_empty(&self) -> bool {
        self.count.is_empty()
    }

    /// Subtracts each floating component's mean from `v`.
    pub fn project(&mut self, v: &mut [f64]) {
        match self.count.len() {
            0 => {}
            1 => {
                let lab = &self.label;
                let s = par::sum_blocks(v.len(), |a, b| {
                    (a..b).filter(|&c| lab[c] != u32::MAX).map(|c| v[c]).sum()
                });
                let mean = s / self.count[0];
                let ch = par::elem_chunk(v.len());
                par::for_chunks(v, ch, |st, vs| {
                    for (o, x) in vs.iter_mut().enumerate() {
                        if lab[st + o] != u32::MAX {
                            *x -= mean;
                        }
                    }
                });
            }
            _ => {
                self.sums.fill(0.0);
                for (c, &l) in self.label.iter().enumerate() {
                    if l != u32::MAX {
                        self.sums[l as usize] += v[c];
                    }
                }
                for (s, n) in self.sums.iter_mut().zip(&self.count) {
                    *s /= n;
                }
                for (c, &l) in self.label.iter().enumerate() {
                    if l != u32::MAX {
                        v[c] -= self.sums[l as usize];
                    }
                }
            }
        }
    }
}

/// Outcome of a CG solve.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CgOutcome {
    pub iterations: usize,
    /// ‖b − A x‖₂ / ‖b‖₂ at exit (0 for b = 0).
    pub relative: f64,
}

/// Preconditioner choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Precond {
    Multigrid,
    Jacobi,
}

/// Solves A x = b (A = `mg`'s fine operator) from the initial guess in `x` until
/// ‖r‖ ≤ max(rel·‖b‖, abs). Inactive rows keep their value of x. `what` names the solve
/// in errors (non-finite residual, no convergence within `max_it`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn pcg(
    mg: &mut Multigrid,
    b: &[f64],
    x: &mut [f64],
    w: &mut CgWork,
    rel: f64,
    abs: f64,
    max_it: usize,
    precond: Precond,
    mut floating: Option<&mut Floating>,
    what: &dyn Fn() -> String,
) -> Result<CgOutcome> {
    let bnorm = par::norm(b);
    if !bnorm.is_finite() {
        return Err(non_finite(&what(), bnorm));
    }
    let mut rr = mg.fine().residual(b, x, &mut w.r);
    if let Some(f) = floating.as_deref_mut() {
        f.project(&mut w.r);
        rr = par::dot(&w.r, &w.r);
    }
    let target = (rel * bnorm).max(abs);
    let rel_of = |rr: f64| if bnorm > 0.0 { rr.sqrt() / bnorm } else { 0.0 };
    if !rr.is_finite() {
        return Err(non_finite(&what(), rr));
    }
    if rr.sqrt() <= target {
        return Ok(CgOutcome {
            iterations: 0,
            relative: rel_of(rr),
        });
    }
    let mut rz = precondition(mg, precond, &w.r, &mut w.z, floating.as_deref_mut());
    par::copy(&w.z, &mut w.p);
    for it in 1..=max_it {
        mg.fine().apply(&w.p, &mut w.q);
        let pq = par::dot(&w.p, &w.q);
        if !(pq.is_finite() && rz.is_finite()) {
            return Err(non_finite(&what(), pq));
        }
        if pq <= 0.0 {
            // exact solution reached (or a breakdown on a semi-definite system)
            return Ok(CgOutcome {
                iterations: it,
                relative: rel_of(rr),
            });
        }
        let alpha = rz / pq;
        rr = par::cg_update(alpha, &w.p, &w.q, x, &mut w.r);
        if !rr.is_finite() {
            return Err(non_finite(&what(), rr));
        }
        if rr.sqrt() <= target {
            return Ok(CgOutcome {
                iterations: it,
                relative: rel_of(rr),
            });
        }
        let rz_new = precondition(mg, precond, &w.r, &mut w.z, floating.as_deref_mut());
        let beta = rz_new / rz;
        rz = rz_new;
        par::xpby(&w.z, beta, &mut w.p);
    }
    Err(Error::Invalid {
        parameter: what(),
        reason: format!(
            "the linear solve did not converge in {max_it} iterations (relative residual {:.3e}, wanted {:.1e}); \
             raise settings.max_linear_iterations or check the configuration",
            rel_of(rr),
            target / bnorm.max(f64::MIN_POSITIVE)
        ),
    })
}

/// z ← M⁻¹ r; returns r · z.
fn precondition(
    mg: &mut Multigrid,
    precond: Precond,
    r: &[f64],
    z: &mut [f64],
    floating: Option<&mut Floating>,
) -> f64 {
    match precond {
        Precond::Multigrid => mg.apply(r, z),
        Precond::Jacobi => {
            let inv = &mg.fine().inv_diag;
            let ch = par::elem_chunk(z.len());
            par::for_chunks(z, ch, |s, zs| {
                for (o, v) in zs.iter_mut().enumerate() {
                    *v = inv[s + o] * r[s + o];
                }
            });
        }
    }
    if let Some(f) = floating {
        f.project(z);
    }
    par::dot(r, z)
}

/// The error of a non-finite residual.
pub(crate) fn non_finite(what: &str, value: f64) -> Error {
    Error::Invalid {
        parameter: what.into(),
        reason: format!(
            "non-finite residual ({value}) in the linear solve: check the time step, the exchange and voidage \
             fields and the boundary values for overflow"
        ),
    }
}
