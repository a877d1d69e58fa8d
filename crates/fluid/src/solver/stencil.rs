//! Symmetric 7-point operators on a box of cells (the pressure cells, or the control
//! volumes of one staggered velocity component), with the kernels the solvers need:
//! y = A x, r = b − A x, red–black Gauss–Seidel and damped Jacobi sweeps. Loops run in
//! parallel over slabs of planes of the first axis.
//!
//! A row is `diag_c x_c − Σ_nb link · x_nb` with `diag = extra + bcd + Σ links`:
//! `link[b][c]` couples c to its +b neighbour (wrapping on periodic axes), `extra` holds
//! mass-like terms (time derivative, drag, Darcy) and `bcd` the couplings to Dirichlet
//! values outside the unknowns. A row with zero diagonal is inactive (a solid cell, a
//! fixed face): its unknown stays as it is and nothing couples to it.

use super::par::{PAR_MIN, SharedMut, for_chunks, sum_blocks};
use rayon::prelude::*;

/// Neighbour rows of one (i, j) row of the box.
#[derive(Clone, Copy)]
pub(crate) struct Row {
    pub base: usize,
    pub xm: Option<usize>,
    pub xp: Option<usize>,
    pub ym: Option<usize>,
    pub yp: Option<usize>,
    pub zwrap: bool,
}

/// A symmetric 7-point operator.
#[derive(Clone, Debug, Default)]
pub(crate) struct Stencil {
    pub dims: [usize; 3],
    pub periodic: [bool; 3],
    pub link: [Vec<f64>; 3],
    pub extra: Vec<f64>,
    pub bcd: Vec<f64>,
    pub diag: Vec<f64>,
    pub inv_diag: Vec<f64>,
    /// Whether the red–black colouring is valid (no periodic axis of odd length > 1).
    pub rb_ok: bool,
}

impl Stencil {
    /// An operator of the given shape with all coefficients zero.
    pub fn zeros(dims: [usize; 3], periodic: [bool; 3]) -> Self {
        let n = dims[0] * dims[1] * dims[2];
        let rb_ok = (0..3).all(|a| !periodic[a] || dims[a] == 1 || dims[a] % 2 == 0);
        Self {
            dims,
            periodic,
            link: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            extra: vec![0.0; n],
            bcd: vec![0.0; n],
            diag: vec![0.0; n],
            inv_diag: vec![0.0; n],
            rb_ok,
        }
    }

    /// Number of unknowns.
    pub fn len(&self) -> usize {
        self.extra.len()
    }

    /// Elements per plane of the first axis.
    #[inline]
    pub fn plane(&self) -> usize {
        self.dims[1] * self.dims[2]
    }

    /// Index of (i, j, k).
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (i * self.dims[1] + j) * self.dims[2] + k
    }

    /// The + neighbour of coordinate `c` along an axis of length `n` (None at a bounded
    /// end or when a periodic axis has one cell).
    #[inline]
    pub fn up(c: usize, n: usize, periodic: bool) -> Option<usize> {
        if c + 1 < n {
            Some(c + 1)
        } else if periodic && n > 1 {
            Some(0)
        } else {
            None
        }
    }

    /// The − neighbour of coordinate `c`.
    #[inline]
    pub fn down(c: usize, n: usize, periodic: bool) -> Option<usize> {
        if c > 0 {
            Some(c - 1)
        } else if periodic && n > 1 {
            Some(n - 1)
        } else {
            None
        }
    }

    /// Neighbour rows of row (i, j).
    #[inline]
    pub fn row(&self, i: usize, j: usize) -> Row {
        let [n0, n1, n2] = self.dims;
        let p = self.periodic;
        let base = (i * n1 + j) * n2;
        Row {
            base,
            xm: Self::down(i, n0, p[0]).map(|i2| (i2 * n1 + j) * n2),
            xp: Self::up(i, n0, p[0]).map(|i2| (i2 * n1 + j) * n2),
            ym: Self::down(j, n1, p[1]).map(|j2| (i * n1 + j2) * n2),
            yp: Self::up(j, n1, p[1]).map(|j2| (i * n1 + j2) * n2),
            zwrap: p[2] && n2 > 1,
        }
    }

    /// Σ link · x over the neighbours of cell `k` of row `r`, reading x through `rd`.
    #[inline(always)]
    fn nb_sum(&self, r: &Row, k: usize, rd: impl Fn(usize) -> f64) -> f64 {
        let c = r.base + k;
        let (l0, l1, l2) = (&self.link[0], &self.link[1], &self.link[2]);
        let n2 = self.dims[2];
        let mut s = 0.0;
        if let Some(b) = r.xp {
            s += l0[c] * rd(b + k);
        }
        if let Some(b) = r.xm {
            s += l0[b + k] * rd(b + k);
        }
        if let Some(b) = r.yp {
            s += l1[c] * rd(b + k);
        }
        if let Some(b) = r.ym {
            s += l1[b + k] * rd(b + k);
        }
        if k + 1 < n2 {
            s += l2[c] * rd(c + 1);
        } else if r.zwrap {
            s += l2[c] * rd(r.base);
        }
        if k > 0 {
            s += l2[c - 1] * rd(c - 1);
        } else if r.zwrap {
            let last = r.base + n2 - 1;
            s += l2[last] * rd(last);
        }
        s
    }

    /// Σ link · x of an interior cell c = base + k (all six neighbours present, no wrap
    /// along the last axis).
    ///
    /// # Safety
    /// `x` must point to at least `len()` elements; c ± 1, xm + k, xp + k, ym + k, yp + k
    /// must be valid indices (true for 0 < k < n2 − 1 of a row whose four neighbour rows
    /// exist).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn nb_interior(
        &self,
        r: &Row,
        xm: usize,
        xp: usize,
        ym: usize,
        yp: usize,
        k: usize,
        x: *const f64,
    ) -> f64 {
        let c = r.base + k;
        // SAFETY: guaranteed by the caller (see above); the link arrays have len() elements.
        unsafe {
            let l0 = self.link[0].as_ptr();
            let l1 = self.link[1].as_ptr();
            let l2 = self.link[2].as_ptr();
            *l0.add(c) * *x.add(xp + k)
                + *l0.add(xm + k) * *x.add(xm + k)
                + *l1.add(c) * *x.add(yp + k)
                + *l1.add(ym + k) * *x.add(ym + k)
                + *l2.add(c) * *x.add(c + 1)
                + *l2.add(c - 1) * *x.add(c - 1)
        }
    }

    /// Calls `emit(k, Σ link·x)` for every cell of row `r` with k ≡ `k0` (mod `step`).
    #[inline(always)]
    fn row_sums(
        &self,
        r: &Row,
        x: *const f64,
        k0: usize,
        step: usize,
        mut emit: impl FnMut(usize, f64),
    ) {
        let n2 = self.dims[2];
        // SAFETY: every index read is a neighbour index of the box, < len().
        let rd = |q: usize| unsafe { *x.add(q) };
        match (r.xm, r.xp, r.ym, r.yp) {
            (Some(xm), Some(xp), Some(ym), Some(yp)) if n2 >= 3 => {
                let mut k = k0;
                if k == 0 {
                    emit(0, self.nb_sum(r, 0, rd));
                    k += step;
                }
                while k + 1 < n2 {
                    // SAFETY: 0 < k < n2 − 1 and the four neighbour rows exist.
                    emit(k, unsafe { self.nb_interior(r, xm, xp, ym, yp, k, x) });
                    k += step;
                }
                if k == n2 - 1 {
                    emit(k, self.nb_sum(r, k, rd));
                }
            }
            _ => {
                let mut k = k0;
                while k < n2 {
                    emit(k, self.nb_sum(r, k, rd));
                    k += step;
                }
            }
        }
    }

    /// Planes per parallel task.
    #[inline]
    fn planes_per_task(&self) -> usize {
        (8192 / self.plane().max(1)).max(1)
    }

    /// Recomputes `diag` and `inv_diag` from `extra`, `bcd` and the links.
    pub fn finalize(&mut self) {
        let [n0, n1, n2] = self.dims;
        let plane = self.plane();
        let per = self.periodic;
        let (link, extra, bcd) = (&self.link, &self.extra, &self.bcd);
        super::par::for_box(self.dims, &mut self.diag, |q, c, dv| {
            let mut s = extra[c] + bcd[c];
            for (a, (n, stride)) in [(n0, plane), (n1, n2), (n2, 1)].into_iter().enumerate() {
                let pos = q[a];
                if Self::up(pos, n, per[a]).is_some() {
                    s += link[a][c];
                }
                if let Some(d) = Self::down(pos, n, per[a]) {
                    s += link[a][c - pos * stride + d * stride];
                }
            }
            *dv = s;
        });
        let diag = &self.diag;
        let ch = super::par::elem_chunk(diag.len());
        for_chunks(&mut self.inv_diag, ch, |start, d| {
            for (o, v) in d.iter_mut().enumerate() {
                let x = diag[start + o];
                *v = if x > 0.0 { 1.0 / x } else { 0.0 };
            }
        });
    }

    /// out_c ← f(c, Σ_neighbours a_cn x_n) for every cell c, row by row in parallel.
    fn map_rows(&self, x: &[f64], out: &mut [f64], f: impl Fn(usize, f64) -> f64 + Sync) {
        assert_eq!(x.len(), self.len());
        let plane = self.plane();
        let n1 = self.dims[1];
        let n2 = self.dims[2];
        let chunk = plane * self.planes_per_task();
        let xp = x.as_ptr() as usize;
        for_chunks(out, chunk, |start, os| {
            let i0 = start / plane;
            for (pi, op) in os.chunks_mut(plane).enumerate() {
                let i = i0 + pi;
                for j in 0..n1 {
                    let row = self.row(i, j);
                    let or = &mut op[j * n2..(j + 1) * n2];
                    self.row_sums(&row, xp as *const f64, 0, 1, |k, s| {
                        or[k] = f(row.base + k, s);
                    });
                }
            }
        });
    }

    /// y ← A x.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.map_rows(x, y, |c, s| self.diag[c] * x[c] - s);
    }

    /// r ← b − A x (0 on inactive rows); returns ‖r‖₂² (deterministic).
    pub fn residual(&self, b: &[f64], x: &[f64], r: &mut [f64]) -> f64 {
        self.map_rows(x, r, |c, s| {
            let d = self.diag[c];
            if d > 0.0 { b[c] - (d * x[c] - s) } else { 0.0 }
        });
        sum_blocks(r.len(), |s, e| r[s..e].iter().map(|v| v * v).sum())
    }

    /// One Gauss–Seidel half-sweep over the cells of `colour` ((i + j + k) mod 2); inactive
    /// cells are set to 0 (the sweep is used on corrections only). Requires `rb_ok`.
    pub fn rb_sweep(&self, b: &[f64], x: &mut [f64], colour: usize) {
        debug_assert!(self.rb_ok);
        assert_eq!(x.len(), self.len());
        let [n0, n1, _] = self.dims;
        let ptr = SharedMut(x.as_mut_ptr());
        let plane_task = |i: usize| {
            let p = ptr;
            for j in 0..n1 {
                let r = self.row(i, j);
                let k0 = (colour + i + j) % 2;
                self.row_sums(&r, p.0 as *const f64, k0, 2, |k, s| {
                    let c = r.base + k;
                    // SAFETY: this half-sweep writes only cells of one colour and reads only
                    // their neighbours, of the other colour (rb_ok), so no element is read and
                    // written concurrently; c < len().
                    unsafe { *p.0.add(c) = (b[c] + s) * self.inv_diag[c] };
                });
            }
        };
        if self.len() < PAR_MIN || n0 == 1 {
            (0..n0).for_each(plane_task);
        } else {
            (0..n0)
                .into_par_iter()
                .with_min_len(self.planes_per_task())
                .for_each(plane_task);
        }
    }

    /// One damped Jacobi sweep x ← x + ω D⁻¹ (b − A x), using `r` as scratch.
    pub fn jacobi_sweep(&self, b: &[f64], x: &mut [f64], r: &mut [f64], omega: f64) {
        self.residual(b, x, r);
        let inv = &self.inv_diag;
        let ch = super::par::elem_chunk(x.len());
        for_chunks(x, ch, |s, xs| {
            for (o, xv) in xs.iter_mut().enumerate() {
                *xv += omega * inv[s + o] * r[s + o];
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1-D Laplacian plus mass, periodic or not, checked against a dense evaluation.
    #[test]
    fn apply_matches_dense_rows() {
        for periodic in [[false; 3], [true, false, true], [true; 3]] {
            let dims = [4, 3, 5];
            let mut s = Stencil::zeros(dims, periodic);
            let n = s.len();
            for c in 0..n {
                s.extra[c] = 0.1 * (c % 3) as f64;
                for a in 0..3 {
                    s.link[a][c] = 1.0 + 0.01 * (c as f64) + a as f64;
                }
            }
            // zero the links that leave a bounded axis
            for i in 0..dims[0] {
                for j in 0..dims[1] {
                    for k in 0..dims[2] {
                        let c = s.index(i, j, k);
                        if !periodic[0] && i + 1 == dims[0] {
                            s.link[0][c] = 0.0;
                        }
                        if !periodic[1] && j + 1 == dims[1] {
                            s.link[1][c] = 0.0;
                        }
                        if !periodic[2] && k + 1 == dims[2] {
                            s.link[2][c] = 0.0;
                        }
                    }
                }
            }
            s.finalize();
            let x: Vec<f64> = (0..n).map(|c| (c as f64 * 0.37).sin()).collect();
            let mut y = vec![0.0; n];
            s.apply(&x, &mut y);
            // dense
            let mut yd = vec![0.0; n];
            for i in 0..dims[0] {
                for j in 0..dims[1] {
                    for k in 0..dims[2] {
                        let c = s.index(i, j, k);
                        yd[c] += s.extra[c] * x[c];
                        let nbs = [
                            Stencil::up(i, dims[0], periodic[0]).map(|q| s.index(q, j, k)),
                            Stencil::up(j, dims[1], periodic[1]).map(|q| s.index(i, q, k)),
                            Stencil::up(k, dims[2], periodic[2]).map(|q| s.index(i, j, q)),
                        ];
                        for (a, nb) in nbs.into_iter().enumerate() {
                            if let Some(d) = nb {
                                let l = s.link[a][c];
                                yd[c] += l * (x[c] - x[d]);
                                yd[d] += l * (x[d] - x[c]);
                            }
                        }
                    }
                }
            }
            for c in 0..n {
                assert!(
                    (y[c] - yd[c]).abs() < 1e-12,
                    "{periodic:?} {c}: {} {}",
                    y[c],
                    yd[c]
                );
            }
        }
    }
}
