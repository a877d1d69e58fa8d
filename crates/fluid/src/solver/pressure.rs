//! Pressure–velocity coupling on the staggered grid: superficial face fluxes, the cell
//! divergence ∇·(εu), the pressure-correction (Poisson) operator with face weights
//! w_f = A_f ε_f c_f / d_f (c_f = ε_f/(ρ α_f)), the velocity correction, and the
//! gradient operator Ĝ of the steady Schur-complement solve.

use super::config::Face;
use super::layout::Layout;
use super::par;
use super::stencil::Stencil;

/// out_c ← Σ_faces (outflow flux) of every cell: the integrated divergence of ε u.
pub(crate) fn divergence(lay: &Layout, flux: [&[f64]; 3], out: &mut [f64]) {
    par::for_rows(lay.n, out, |i, j, row| {
        let rf = [0, 1, 2].map(|a| lay.row_faces(a, i, j));
        for (k, v) in row.iter_mut().enumerate() {
            let mut s = 0.0;
            for a in 0..3 {
                let (lo, hi) = rf[a].at(k);
                if lo != hi {
                    s += flux[a][hi] - flux[a][lo];
                }
            }
            *v = s;
        }
    });
}

/// out_c ← Σ_faces |flux| / 2 of every cell (its throughflow).
pub(crate) fn throughflow(lay: &Layout, flux: [&[f64]; 3], out: &mut [f64]) {
    par::for_rows(lay.n, out, |i, j, row| {
        let rf = [0, 1, 2].map(|a| lay.row_faces(a, i, j));
        for (k, v) in row.iter_mut().enumerate() {
            let mut s = 0.0;
            for a in 0..3 {
                let (lo, hi) = rf[a].at(k);
                if lo != hi {
                    s += flux[a][hi].abs() + flux[a][lo].abs();
                }
            }
            *v = 0.5 * s;
        }
    });
}

/// Poisson weights into `op` (cell grid): links between fluid cells across unknown
/// faces, Dirichlet terms on unknown faces with a pressure condition; `extra` = 0.
pub(crate) fn assemble_poisson(
    lay: &Layout,
    unknown: [&[bool]; 3],
    eps_f: [&[f64]; 3],
    coef: [&[f64]; 3],
    op: &mut Stencil,
) {
    let area = [0, 1, 2].map(|a| lay.area(a));
    let weight =
        |a: usize, f: usize, qa: usize| area[a] * eps_f[a][f] * coef[a][f] / lay.cv_length(a, qa);
    let n = lay.n;
    for a in 0..3 {
        par::for_rows(n, &mut op.link[a], |i, j, row| {
            let rf = lay.row_faces(a, i, j);
            for (k, v) in row.iter_mut().enumerate() {
                let cc = [i, j, k];
                *v = 0.0;
                if cc[a] + 1 < n[a] || (lay.periodic[a] && n[a] > 1) {
                    let (_, hi) = rf.at(k);
                    if unknown[a][hi] {
                        let qa = if cc[a] + 1 < n[a] { cc[a] + 1 } else { 0 };
                        *v = weight(a, hi, qa);
                    }
                }
            }
        });
    }
    op.extra.fill(0.0);
    par::for_rows(n, &mut op.bcd, |i, j, row| {
        let rf = [0, 1, 2].map(|a| lay.row_faces(a, i, j));
        for (k, v) in row.iter_mut().enumerate() {
            let cc = [i, j, k];
            let mut s = 0.0;
            for a in 0..3 {
                if lay.periodic[a] {
                    continue;
                }
                let (lo, hi) = rf[a].at(k);
                if cc[a] == 0 && unknown[a][lo] {
                    s += weight(a, lo, 0);
                }
                if cc[a] + 1 == n[a] && unknown[a][hi] {
                    s += weight(a, hi, n[a]);
                }
            }
            *v = s;
        }
    });
}

/// u ← u − c_f (φ_hi − φ_lo)/d_f on the unknown faces of axis `a` (φ = `phi_bc` of the
/// domain face beyond a pressure boundary).
pub(crate) fn correct(
    lay: &Layout,
    a: usize,
    unknown: &[bool],
    coef: &[f64],
    phi: &[f64],
    phi_bc: &[f64; 6],
    u: &mut [f64],
) {
    let (blo, bhi) = (
        phi_bc[Face::new(a, false).index()],
        phi_bc[Face::new(a, true).index()],
    );
    par::for_rows(lay.fd[a], u, |q0, q1, row| {
        let rc = lay.row_cells(a, q0, q1);
        let base = lay.face(a, [q0, q1, 0]);
        for (k, v) in row.iter_mut().enumerate() {
            let f = base + k;
            if !unknown[f] {
                continue;
            }
            let (lo, hi) = rc.at(k);
            let dphi = hi.map_or(bhi, |c| phi[c]) - lo.map_or(blo, |c| phi[c]);
            *v -= coef[f] * dphi / lay.cv_length(a, [q0, q1, k][a]);
        }
    });
}

/// out_f ← A_a ε_f (q_hi − q_lo)/ρ on the unknown faces of axis `a` (q = 0 beyond a
/// pressure boundary), 0 on fixed faces: the homogeneous gradient operator Ĝ.
pub(crate) fn gradient_op(
    lay: &Layout,
    a: usize,
    unknown: &[bool],
    eps_f: &[f64],
    rho: f64,
    q: &[f64],
    out: &mut [f64],
) {
    let area = lay.area(a);
    par::for_rows(lay.fd[a], out, |q0, q1, row| {
        let rc = lay.row_cells(a, q0, q1);
        let base = lay.face(a, [q0, q1, 0]);
        for (k, v) in row.iter_mut().enumerate() {
            let f = base + k;
            if !unknown[f] {
                *v = 0.0;
                continue;
            }
            let (lo, hi) = rc.at(k);
            let dq = hi.map_or(0.0, |c| q[c]) - lo.map_or(0.0, |c| q[c]);
            *v = area * eps_f[f] * dq / rho;
        }
    });
}

/// Pressure gradient ∂p/∂x_a on the face at `q` (face-grid coordinates) of axis a
/// (Pa/m), None on fixed faces.
#[inline]
pub(crate) fn face_gradient(
    lay: &Layout,
    a: usize,
    q: [usize; 3],
    unknown: &[bool],
    p: &[f64],
    pbc: &[f64; 6],
) -> Option<f64> {
    if !unknown[lay.face(a, q)] {
        return None;
    }
    let (lo, hi) = lay.face_cells(a, q);
    let plo = lo.map_or(pbc[Face::new(a, false).index()], |c| p[c]);
    let phi = hi.map_or(pbc[Face::new(a, true).index()], |c| p[c]);
    Some((phi - plo) / lay.cv_length(a, q[a]))
}
