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
//!
//! The kernels need no per-cell branch: a link that leaves a bounded axis is zero
//! ([`Stencil::finalize`] enforces it). y = A x and r = b − A x run over whole planes, one
//! flat pass per neighbour (a missing − neighbour plane is skipped, a missing + one
//! contributes its zero link; along a bounded last axis the flat passes cross row ends
//! through those zero links; periodic wraps are added row by row). The red–black sweep,
//! which updates every other cell in place, runs along rows with the same six terms for
//! every cell: a missing neighbour row is replaced by the row itself (with zero links
//! for a − row), and along the row the − neighbour of the first cell is the last one
//! through the last cell's link (zero unless the axis is periodic), the + neighbour of
//! the last cell the first one. A thin box (10 cells along z on the studies' chips) thus
//! pays a few slice set-ups per row; the multigrid also runs its V-cycles of such boxes
//! with the longest axis innermost ([`super::order`]).

use super::par::{PAR_MIN, SharedMut, for_chunks, sum_blocks};
use rayon::prelude::*;

/// Where the four neighbour rows (+x, −x, +y, −y) of one (i, j) row start; a missing
/// row is replaced by the row itself (module docs), `has_xm`/`has_ym` telling whether
/// the − rows exist.
#[derive(Clone, Copy)]
struct RowNb {
    base: usize,
    xp: usize,
    xm: usize,
    yp: usize,
    ym: usize,
    has_xm: bool,
    has_ym: bool,
}

/// The links of one row's cells (length n2 each): to the +x, −x, +y, −y neighbours (for
/// − the neighbour row's own links, zeros for a missing row) and along the row.
struct RowLinks<'a> {
    xp: &'a [f64],
    xm: &'a [f64],
    yp: &'a [f64],
    ym: &'a [f64],
    z: &'a [f64],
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
    /// One row of zeros: the links of a missing − neighbour row.
    zeros: Vec<f64>,
    /// One plane of ones (the operand of the diagonal's link sums).
    ones: Vec<f64>,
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
            zeros: vec![0.0; dims[2]],
            ones: vec![1.0; dims[1] * dims[2]],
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
    fn row_nb(&self, i: usize, j: usize) -> RowNb {
        let [n0, n1, n2] = self.dims;
        let p = self.periodic;
        let base = (i * n1 + j) * n2;
        let xm = Self::down(i, n0, p[0]);
        let ym = Self::down(j, n1, p[1]);
        RowNb {
            base,
            xp: Self::up(i, n0, p[0]).map_or(base, |i2| (i2 * n1 + j) * n2),
            xm: xm.map_or(base, |i2| (i2 * n1 + j) * n2),
            yp: Self::up(j, n1, p[1]).map_or(base, |j2| (i * n1 + j2) * n2),
            ym: ym.map_or(base, |j2| (i * n1 + j2) * n2),
            has_xm: xm.is_some(),
            has_ym: ym.is_some(),
        }
    }

    /// The links of the cells of row `r`.
    #[inline(always)]
    fn row_links(&self, r: &RowNb) -> RowLinks<'_> {
        let n2 = self.dims[2];
        let [l0, l1, l2] = &self.link;
        let zeros = &self.zeros[..n2];
        RowLinks {
            xp: &l0[r.base..r.base + n2],
            xm: if r.has_xm {
                &l0[r.xm..r.xm + n2]
            } else {
                zeros
            },
            yp: &l1[r.base..r.base + n2],
            ym: if r.has_ym {
                &l1[r.ym..r.ym + n2]
            } else {
                zeros
            },
            z: &l2[r.base..r.base + n2],
        }
    }

    /// out ← Σ link · x over the six neighbours of every cell of plane `i` (`out` is the
    /// plane), one pass per neighbour over the whole plane (module docs: a link beyond a
    /// bounded end is zero, so the passes run over flat ranges; a periodic wrap is added
    /// row by row), each cell summing its terms in the order +x, −x, +y, −y, +z, −z.
    /// With `ONES`, x is taken as 1 everywhere (`x` is then [`Stencil::ones`]): out is the
    /// sum of the links of each cell, the off-diagonal part of its diagonal.
    fn plane_sums<const ONES: bool>(&self, i: usize, x: &[f64], out: &mut [f64]) {
        let [n0, n1, n2] = self.dims;
        let p = self.periodic;
        let pl = n1 * n2;
        let base = i * pl;
        let out = &mut out[..pl];
        let [l0, l1, l2] = &self.link;
        // ±x: whole planes (a missing − plane has zero links, a missing + plane zero links
        // of its own)
        let xp = Self::up(i, n0, p[0]).map_or(base, |q| q * pl);
        let xm = Self::down(i, n0, p[0]);
        let lxp = &l0[base..base + pl];
        let xxp = seg::<ONES>(x, xp, pl);
        for ((o, l), v) in out.iter_mut().zip(lxp).zip(xxp) {
            *o = l * v;
        }
        if let Some(q) = xm {
            let (lxm, xxm) = (&l0[q * pl..q * pl + pl], seg::<ONES>(x, q * pl, pl));
            for ((o, l), v) in out.iter_mut().zip(lxm).zip(xxm) {
                *o += l * v;
            }
        }
        let xr = seg::<ONES>(x, base, pl);
        // ±y: rows 0..n1−1 see the next row, rows 1.. the previous one at ∓n2; the last
        // and first rows wrap on a periodic axis
        let ly = &l1[base..base + pl];
        let wrap_y = p[1] && n1 > 1;
        let inner = pl - n2;
        for ((o, l), v) in out[..inner].iter_mut().zip(&ly[..inner]).zip(&xr[n2..]) {
            *o += l * v;
        }
        if wrap_y {
            for ((o, l), v) in out[inner..].iter_mut().zip(&ly[inner..]).zip(&xr[..n2]) {
                *o += l * v;
            }
        }
        if wrap_y {
            for ((o, l), v) in out[..n2].iter_mut().zip(&ly[inner..]).zip(&xr[inner..]) {
                *o += l * v;
            }
        }
        for ((o, l), v) in out[n2..].iter_mut().zip(&ly[..inner]).zip(&xr[..inner]) {
            *o += l * v;
        }
        // ±z: flat when bounded (the last link of a row is zero), row by row when periodic
        let lz = &l2[base..base + pl];
        if p[2] && n2 > 1 {
            for ((o, l), v) in out.chunks_mut(n2).zip(lz.chunks(n2)).zip(xr.chunks(n2)) {
                let last = n2 - 1;
                for k in 0..last {
                    o[k] += l[k] * v[k + 1];
                }
                o[last] += l[last] * v[0];
                o[0] += l[last] * v[last];
                for k in 1..n2 {
                    o[k] += l[k - 1] * v[k - 1];
                }
            }
        } else if pl > 1 {
            let m = pl - 1;
            for ((o, l), v) in out[..m].iter_mut().zip(&lz[..m]).zip(&xr[1..]) {
                *o += l * v;
            }
            for ((o, l), v) in out[1..].iter_mut().zip(&lz[..m]).zip(&xr[..m]) {
                *o += l * v;
            }
        }
    }

    /// Planes per parallel task.
    #[inline]
    fn planes_per_task(&self) -> usize {
        (8192 / self.plane().max(1)).max(1)
    }

    /// Zeroes the links that leave a bounded axis (or a periodic axis of one layer), then
    /// recomputes `diag` and `inv_diag` from `extra`, `bcd` and the links.
    pub fn finalize(&mut self) {
        let [n0, n1, n2] = self.dims;
        let plane = self.plane();
        let per = self.periodic;
        let wraps = |a: usize, n: usize| per[a] && n > 1;
        if !wraps(0, n0) && n0 > 0 {
            self.link[0][(n0 - 1) * plane..].fill(0.0);
        }
        if !wraps(1, n1) && n1 > 0 {
            for p in self.link[1].chunks_mut(plane) {
                p[(n1 - 1) * n2..].fill(0.0);
            }
        }
        if !wraps(2, n2) && n2 > 0 {
            for r in self.link[2].chunks_mut(n2) {
                r[n2 - 1] = 0.0;
            }
        }
        // diag = extra + bcd + the links of each cell (the passes of the operator's
        // kernel with x = 1)
        let mut diag = std::mem::take(&mut self.diag);
        if plane > 0 {
            let chunk = plane * self.planes_per_task();
            let this = &*self;
            for_chunks(&mut diag, chunk, |start, ds| {
                let i0 = start / plane;
                for (pi, dp) in ds.chunks_mut(plane).enumerate() {
                    this.plane_sums::<true>(i0 + pi, &this.ones, dp);
                    let s = (i0 + pi) * plane;
                    let (e, b) = (&this.extra[s..s + plane], &this.bcd[s..s + plane]);
                    for ((d, e), b) in dp.iter_mut().zip(e).zip(b) {
                        *d += e + b;
                    }
                }
            });
        }
        self.diag = diag;
        let diag = &self.diag;
        let ch = super::par::elem_chunk(diag.len());
        for_chunks(&mut self.inv_diag, ch, |start, d| {
            for (o, v) in d.iter_mut().enumerate() {
                let x = diag[start + o];
                *v = if x > 0.0 { 1.0 / x } else { 0.0 };
            }
        });
    }

    /// For every plane of the box: out ← Σ_neighbours a_cn x_n on the plane, then
    /// `finish(start, plane of out)`; planes in parallel.
    fn map_planes(&self, x: &[f64], out: &mut [f64], finish: impl Fn(usize, &mut [f64]) + Sync) {
        assert_eq!(x.len(), self.len());
        let plane = self.plane();
        if plane == 0 {
            return;
        }
        let chunk = plane * self.planes_per_task();
        for_chunks(out, chunk, |start, os| {
            let i0 = start / plane;
            for (pi, op) in os.chunks_mut(plane).enumerate() {
                self.plane_sums::<false>(i0 + pi, x, op);
                finish((i0 + pi) * plane, op);
            }
        });
    }

    /// y ← A x.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        let pl = self.plane();
        self.map_planes(x, y, |base, out| {
            let (d, xr) = (&self.diag[base..base + pl], &x[base..base + pl]);
            for ((o, d), x) in out.iter_mut().zip(d).zip(xr) {
                *o = d * x - *o;
            }
        });
    }

    /// r ← b − A x (0 on inactive rows); returns ‖r‖₂² (deterministic).
    pub fn residual(&self, b: &[f64], x: &[f64], r: &mut [f64]) -> f64 {
        let pl = self.plane();
        self.map_planes(x, r, |base, out| {
            let (d, xr, br) = (
                &self.diag[base..base + pl],
                &x[base..base + pl],
                &b[base..base + pl],
            );
            for (((o, d), x), b) in out.iter_mut().zip(d).zip(xr).zip(br) {
                *o = if *d > 0.0 { b - (d * x - *o) } else { 0.0 };
            }
        });
        sum_blocks(r.len(), |s, e| r[s..e].iter().map(|v| v * v).sum())
    }

    /// One Gauss–Seidel half-sweep over the cells of `colour` ((i + j + k) mod 2); inactive
    /// cells are set to 0 (the sweep is used on corrections only). Requires `rb_ok`.
    pub fn rb_sweep(&self, b: &[f64], x: &mut [f64], colour: usize) {
        debug_assert!(self.rb_ok);
        let n = self.len();
        assert!(x.len() == n && b.len() == n);
        let [n0, n1, n2] = self.dims;
        let ptr = SharedMut(x.as_mut_ptr());
        let plane_task = |i: usize| {
            let p = ptr;
            // SAFETY: every index read is that of a cell of the box (< n = x.len()); this
            // half-sweep writes only cells of one colour and reads only the other colour
            // (rb_ok), so no element is read and written concurrently.
            let rd = |q: usize| unsafe { *p.0.add(q) };
            for j in 0..n1 {
                let r = self.row_nb(i, j);
                let l = self.row_links(&r);
                let (br, inv) = (&b[r.base..r.base + n2], &self.inv_diag[r.base..r.base + n2]);
                let xy = |k: usize| {
                    l.xp[k] * rd(r.xp + k)
                        + l.xm[k] * rd(r.xm + k)
                        + l.yp[k] * rd(r.yp + k)
                        + l.ym[k] * rd(r.ym + k)
                };
                // SAFETY: as above; base + k < n for k < n2.
                let set = |k: usize, s: f64| unsafe { *p.0.add(r.base + k) = (br[k] + s) * inv[k] };
                let mut k = (colour + i + j) % 2;
                if n2 == 1 {
                    if k == 0 {
                        set(0, xy(0));
                    }
                    continue;
                }
                let (lz, base, last) = (l.z, r.base, n2 - 1);
                if k == 0 {
                    set(0, xy(0) + lz[0] * rd(base + 1) + lz[last] * rd(base + last));
                    k = 2;
                }
                while k < last {
                    set(
                        k,
                        xy(k) + lz[k] * rd(base + k + 1) + lz[k - 1] * rd(base + k - 1),
                    );
                    k += 2;
                }
                if k == last {
                    set(
                        last,
                        xy(last) + lz[last] * rd(base) + lz[last - 1] * rd(base + last - 1),
                    );
                }
            }
        };
        if n < PAR_MIN || n0 == 1 {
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

/// Elements `start..start + len` of the operand `x` of a kernel, or the first `len` of
/// the ones of [`Stencil::ones`] with `ONES`.
#[inline(always)]
fn seg<const ONES: bool>(x: &[f64], start: usize, len: usize) -> &[f64] {
    if ONES {
        &x[..len]
    } else {
        &x[start..start + len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random-coefficient operator of shape `dims` (links that leave a bounded axis
    /// are set too: `finalize` must drop them) with some inactive rows.
    fn random_op(dims: [usize; 3], periodic: [bool; 3]) -> Stencil {
        let mut s = Stencil::zeros(dims, periodic);
        let n = s.len();
        for c in 0..n {
            s.extra[c] = 0.1 * (c % 3) as f64;
            for a in 0..3 {
                s.link[a][c] = 1.0 + 0.01 * ((c * 7 + a * 3) % 13) as f64;
            }
        }
        s.finalize();
        s
    }

    /// Σ link · x over the neighbours of (i, j, k), from the definition.
    fn dense_sum(s: &Stencil, x: &[f64], q: [usize; 3]) -> f64 {
        let (d, p) = (s.dims, s.periodic);
        let c = s.index(q[0], q[1], q[2]);
        let at = |a: usize, v: usize| {
            let mut r = q;
            r[a] = v;
            s.index(r[0], r[1], r[2])
        };
        let mut sum = 0.0;
        for a in 0..3 {
            if let Some(u) = Stencil::up(q[a], d[a], p[a]) {
                sum += s.link[a][c] * x[at(a, u)];
            }
            if let Some(dn) = Stencil::down(q[a], d[a], p[a]) {
                sum += s.link[a][at(a, dn)] * x[at(a, dn)];
            }
        }
        sum
    }

    /// Shapes with rows of 1, 2, 3 and 5 cells, bounded and periodic.
    const SHAPES: [([usize; 3], [bool; 3]); 6] = [
        ([4, 3, 5], [false; 3]),
        ([4, 6, 2], [true, true, true]),
        ([1, 4, 3], [true, false, false]),
        ([6, 2, 1], [false, true, true]),
        ([2, 1, 4], [true, true, false]),
        ([3, 4, 6], [false, true, false]),
    ];

    /// The row kernels against the definition, with zero links beyond bounded ends and
    /// periodic rows of one and two cells (exact up to the summation order: 1e-14).
    #[test]
    fn kernels_match_the_definition_on_short_rows() {
        for (dims, periodic) in SHAPES {
            let s = random_op(dims, periodic);
            let n = s.len();
            let x: Vec<f64> = (0..n).map(|c| (c as f64 * 0.37).sin()).collect();
            let b: Vec<f64> = (0..n).map(|c| (c as f64 * 0.11).cos()).collect();
            let mut y = vec![0.0; n];
            s.apply(&x, &mut y);
            let mut r = vec![0.0; n];
            s.residual(&b, &x, &mut r);
            // red–black half-sweep: the reference updates the red cells from the old x
            let mut xs = x.clone();
            s.rb_sweep(&b, &mut xs, 0);
            for i in 0..dims[0] {
                for j in 0..dims[1] {
                    for k in 0..dims[2] {
                        let c = s.index(i, j, k);
                        let nb = dense_sum(&s, &x, [i, j, k]);
                        let want_y = s.diag[c] * x[c] - nb;
                        assert!(
                            (y[c] - want_y).abs() < 1e-14 * (1.0 + want_y.abs()),
                            "{dims:?} {c}"
                        );
                        let want_r = b[c] - want_y;
                        assert!(
                            (r[c] - want_r).abs() < 1e-14 * (1.0 + want_r.abs()),
                            "{dims:?} {c}"
                        );
                        let want_x = if (i + j + k) % 2 == 0 {
                            (b[c] + nb) * s.inv_diag[c]
                        } else {
                            x[c]
                        };
                        assert!(
                            (xs[c] - want_x).abs() < 1e-14 * (1.0 + want_x.abs()),
                            "{dims:?} {c}"
                        );
                    }
                }
            }
        }
    }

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
