//! Conservative smoothing of cell fields (SPEC §5): one implicit step of the diffusion
//! ∂ξ/∂t = ∇·(λ²/Δt ∇ξ) over a pseudo time Δt, i.e. the solve
//!
//! (I − λ² ∇²_h) ξ_new = ξ_old
//!
//! with the 7-point Laplacian, zero flux through bounded faces and through the faces of
//! blocked (wall) cells, which keep their value. The operator's column sums are one, so
//! Σ ξ V_cell is unchanged; the solve is conjugate gradients started from ξ_old, which
//! keeps Σ ξ exactly in exact arithmetic at every iteration (Σ r_k = 0), in floating point
//! to round-off (≈ 1e-15 relative). ξ stays non-negative where it was (the operator is an
//! M-matrix) and constants are kept. λ ≈ d_p spreads a particle over about its own size.
//!
//! The coupling smooths up to eight fields per exchange (solid volume, exchange
//! coefficient, the three components of the exchange momentum and of the velocity the
//! particles see) with one fixed operator, so [`Smoother`] precomputes the operator (one
//! byte per cell: which of its six faces are open), keeps its scratch (no allocation per
//! solve) and solves the three components of a vector field in lockstep, sharing the
//! stencil work. [`smooth`] and [`smooth_vec`] are the one-off forms.

use colloidem_core::Vec3;
use colloidem_core::error::{Check, Error, Result};
use rayon::prelude::*;

use crate::grid::Grid;

/// Cells per block of the parallel loops and reductions (rounded up to whole k-rows);
/// fixed, so the sums are the same for any thread count.
const CELL_CHUNK: usize = 4096;

/// Cells from which the smoothing runs in parallel.
const PARALLEL_CELLS: usize = 8 * CELL_CHUNK;

/// Relative residual ‖r‖/‖b‖ at which the solve stops, per component (the integral is
/// kept whatever the residual).
const SMOOTH_TOLERANCE: f64 = 1e-10;

/// Conservative smoothing of the cell field `field` over `length` λ (m, ≥ 0; 0 is a
/// no-op), `blocked` cells (length `grid.len()`, or empty for none) excluded.
pub fn smooth(grid: &Grid, field: &mut [f64], length: f64, blocked: &[bool]) -> Result<()> {
    Smoother::new(grid, length, blocked)?.smooth(field)
}

/// [`smooth`] for a vector field, each component conserved.
pub fn smooth_vec(grid: &Grid, field: &mut [Vec3], length: f64, blocked: &[bool]) -> Result<()> {
    Smoother::new(grid, length, blocked)?.smooth_vec(field)
}

/// The operator A = I − λ² ∇²_h of one grid, length and set of blocked cells, with the
/// scratch of its conjugate-gradient solves.
pub struct Smoother {
    cells: [usize; 3],
    /// Zero length: smoothing is the identity.
    identity: bool,
    /// Per cell, bit f set when face f (x+, x−, y+, y−, z+, z−) is open: the neighbour
    /// exists, is not the cell itself and neither cell is blocked.
    open: Vec<u8>,
    /// Per face mask: the six face weights λ²/h_a² of the open faces and the diagonal.
    weights: [[f64; 7]; 64],
    /// Cells per block of the reductions (whole k-rows).
    block: usize,
    scalar: Scratch<1>,
    vector: Scratch<3>,
}

/// Conjugate-gradient vectors for `M` fields solved in lockstep.
struct Scratch<const M: usize> {
    x: Vec<[f64; M]>,
    r: Vec<[f64; M]>,
    p: Vec<[f64; M]>,
    ap: Vec<[f64; M]>,
    partial: Vec<[f64; M]>,
}

impl<const M: usize> Scratch<M> {
    fn new() -> Self {
        Self {
            x: Vec::new(),
            r: Vec::new(),
            p: Vec::new(),
            ap: Vec::new(),
            partial: Vec::new(),
        }
    }

    fn resize(&mut self, cells: usize, blocks: usize) {
        for v in [&mut self.x, &mut self.r, &mut self.p, &mut self.ap] {
            v.resize(cells, [0.0; M]);
        }
        self.partial.resize(blocks, [0.0; M]);
    }
}

impl Smoother {
    /// The smoothing over `length` (m, ≥ 0) on `grid` with `blocked` cells (empty: none).
    pub fn new(grid: &Grid, length: f64, blocked: &[bool]) -> Result<Self> {
        let length = Check::new("smoothing length", "m", length).non_negative()?;
        if !blocked.is_empty() {
            check_cells(grid, blocked.len(), "blocked cells")?;
        }
        let h = grid.spacing();
        let coefficient = [0, 1, 2].map(|a| length * length / (h[a] * h[a]));
        let mut weights = [[0.0; 7]; 64];
        for (mask, w) in weights.iter_mut().enumerate() {
            let mut diagonal = 1.0;
            for f in 0..6 {
                if mask & (1 << f) != 0 {
                    w[f] = coefficient[f / 2];
                    diagonal += coefficient[f / 2];
                }
            }
            w[6] = diagonal;
        }
        let is_blocked = |c: usize| !blocked.is_empty() && blocked[c];
        let open = (0..grid.len())
            .map(|c| {
                if is_blocked(c) {
                    return 0;
                }
                let ijk = grid.ijk(c);
                let mut mask = 0u8;
                for (f, d) in neighbours(grid.cells, grid.periodic, ijk, c)
                    .into_iter()
                    .enumerate()
                {
                    if let Some(d) = d
                        && d != c
                        && !is_blocked(d)
                    {
                        mask |= 1 << f;
                    }
                }
                mask
            })
            .collect();
        let nz = grid.cells[2];
        Ok(Self {
            cells: grid.cells,
            identity: length == 0.0,
            open,
            weights,
            block: CELL_CHUNK.div_ceil(nz) * nz,
            scalar: Scratch::new(),
            vector: Scratch::new(),
        })
    }

    /// Smooths the cell field `field` in place.
    pub fn smooth(&mut self, field: &mut [f64]) -> Result<()> {
        self.check(field.len())?;
        if self.identity {
            return Ok(());
        }
        let mut scratch = std::mem::replace(&mut self.scalar, Scratch::new());
        scratch.resize(field.len(), self.open.len().div_ceil(self.block));
        for (x, f) in scratch.x.iter_mut().zip(field.iter()) {
            *x = [*f];
        }
        let result = self.solve(&mut scratch);
        for (f, x) in field.iter_mut().zip(&scratch.x) {
            *f = x[0];
        }
        self.scalar = scratch;
        result
    }

    /// Smooths the vector cell field `field` in place, the components in lockstep.
    pub fn smooth_vec(&mut self, field: &mut [Vec3]) -> Result<()> {
        self.check(field.len())?;
        if self.identity {
            return Ok(());
        }
        let mut scratch = std::mem::replace(&mut self.vector, Scratch::new());
        scratch.resize(field.len(), self.open.len().div_ceil(self.block));
        for (x, f) in scratch.x.iter_mut().zip(field.iter()) {
            *x = [f.x, f.y, f.z];
        }
        let result = self.solve(&mut scratch);
        for (f, x) in field.iter_mut().zip(&scratch.x) {
            *f = Vec3::new(x[0], x[1], x[2]);
        }
        self.vector = scratch;
        result
    }

    fn check(&self, len: usize) -> Result<()> {
        if len == self.open.len() {
            Ok(())
        } else {
            Err(Error::Invalid {
                parameter: "smoothed field".into(),
                reason: format!("{len} values for a grid of {} cells", self.open.len()),
            })
        }
    }

    /// Solves A x = b for the `M` columns of `s.x` (b in, x out) by conjugate gradients
    /// from x₀ = b, each column with its own step lengths; stops when every column's
    /// relative residual is below [`SMOOTH_TOLERANCE`].
    fn solve<const M: usize>(&self, s: &mut Scratch<M>) -> Result<()> {
        let b_norm2 = self.reduce(&mut s.partial, |range, _| {
            let mut acc = [0.0; M];
            for v in &s.x[range] {
                for m in 0..M {
                    acc[m] += v[m] * v[m];
                }
            }
            acc
        });
        let target = b_norm2.map(|b| SMOOTH_TOLERANCE * SMOOTH_TOLERANCE * b);
        let done = |rr: &[f64; M]| (0..M).all(|m| rr[m] <= target[m]);
        self.apply(&s.x, &mut s.ap, &mut s.partial);
        for ((r, b), a) in s.r.iter_mut().zip(&s.x).zip(&s.ap) {
            *r = std::array::from_fn(|m| b[m] - a[m]);
        }
        s.p.copy_from_slice(&s.r);
        let mut rr = self.norms(&s.r, &mut s.partial);
        let max_iterations = 10 * self.open.len() + 100;
        let mut iterations = 0;
        while !done(&rr) {
            if iterations == max_iterations {
                let worst = (0..M)
                    .map(|m| (rr[m] / b_norm2[m]).sqrt())
                    .fold(0.0, f64::max);
                return Err(Error::Invalid {
                    parameter: "smoothing length".into(),
                    reason: format!(
                        "the smoothing solve did not converge in {max_iterations} iterations \
                         (residual {worst:e}); use a smoothing length of a few cells at most"
                    ),
                });
            }
            let pap = self.apply(&s.p, &mut s.ap, &mut s.partial);
            // a converged column (r = 0) takes no further step
            let alpha: [f64; M] =
                std::array::from_fn(|m| if pap[m] > 0.0 { rr[m] / pap[m] } else { 0.0 });
            let (x, r, p, ap) = (&mut s.x, &mut s.r, &s.p, &s.ap);
            let rr_new = self.reduce_mut2(&mut s.partial, x, r, |xs, rs, o| {
                let mut acc = [0.0; M];
                for (q, (xv, rv)) in xs.iter_mut().zip(rs.iter_mut()).enumerate() {
                    let (pv, av) = (&p[o + q], &ap[o + q]);
                    for m in 0..M {
                        xv[m] += alpha[m] * pv[m];
                        rv[m] -= alpha[m] * av[m];
                        acc[m] += rv[m] * rv[m];
                    }
                }
                acc
            });
            let beta: [f64; M] =
                std::array::from_fn(|m| if rr[m] > 0.0 { rr_new[m] / rr[m] } else { 0.0 });
            rr = rr_new;
            let r = &s.r;
            self.for_blocks(&mut s.p, |ps, o| {
                for (q, pv) in ps.iter_mut().enumerate() {
                    for m in 0..M {
                        pv[m] = r[o + q][m] + beta[m] * pv[m];
                    }
                }
            });
            iterations += 1;
        }
        Ok(())
    }

    fn norms<const M: usize>(&self, v: &[[f64; M]], partial: &mut [[f64; M]]) -> [f64; M] {
        self.reduce(partial, |range, _| {
            let mut acc = [0.0; M];
            for x in &v[range] {
                for m in 0..M {
                    acc[m] += x[m] * x[m];
                }
            }
            acc
        })
    }

    /// y = A x and the per-column x·A x. Closed faces have weight zero and an in-range
    /// stand-in neighbour (the periodic image), so the loop has no branch per face.
    fn apply<const M: usize>(
        &self,
        x: &[[f64; M]],
        y: &mut [[f64; M]],
        partial: &mut [[f64; M]],
    ) -> [f64; M] {
        let [nx, ny, nz] = self.cells;
        let sx = ny * nz;
        let blocks = |ys: &mut [[f64; M]], o: usize| {
            let mut acc = [0.0; M];
            for (q, y_row) in ys.chunks_mut(nz).enumerate() {
                let row = o / nz + q;
                let (i, j, base) = (row / ny, row % ny, row * nz);
                let xp = if i + 1 < nx {
                    base + sx
                } else {
                    base + sx - nx * sx
                };
                let xm = if i > 0 {
                    base - sx
                } else {
                    base + (nx - 1) * sx
                };
                let yp = if j + 1 < ny {
                    base + nz
                } else {
                    base + nz - ny * nz
                };
                let ym = if j > 0 {
                    base - nz
                } else {
                    base + (ny - 1) * nz
                };
                for (k, yv) in y_row.iter_mut().enumerate() {
                    let c = base + k;
                    let zp = if k + 1 < nz { c + 1 } else { base };
                    let zm = if k > 0 { c - 1 } else { base + nz - 1 };
                    let nb = [xp + k, xm + k, yp + k, ym + k, zp, zm];
                    let w = &self.weights[usize::from(self.open[c])];
                    let [a, b, e, f, g, h] = nb.map(|d| &x[d]);
                    // summed as a tree: a serial chain of six dependent subtractions
                    // would bound the loop by the add latency
                    let v: [f64; M] = std::array::from_fn(|m| {
                        let xs = (w[0] * a[m] + w[1] * b[m]) + (w[2] * e[m] + w[3] * f[m]);
                        w[6] * x[c][m] - (xs + (w[4] * g[m] + w[5] * h[m]))
                    });
                    for m in 0..M {
                        acc[m] += x[c][m] * v[m];
                    }
                    *yv = v;
                }
            }
            acc
        };
        self.reduce_mut(partial, y, blocks)
    }

    /// Σ over the blocks of `f(range, block)`, per block then over blocks in order.
    fn reduce<const M: usize>(
        &self,
        partial: &mut [[f64; M]],
        f: impl Fn(std::ops::Range<usize>, usize) -> [f64; M] + Sync,
    ) -> [f64; M] {
        let n = self.open.len();
        let b = self.block;
        let job = |(k, s): (usize, &mut [f64; M])| *s = f(k * b..((k + 1) * b).min(n), k);
        if n >= PARALLEL_CELLS {
            partial.par_iter_mut().enumerate().for_each(job);
        } else {
            partial.iter_mut().enumerate().for_each(job);
        }
        sum_in_order(partial)
    }

    /// [`Self::reduce`] over the blocks of `y`, which `f(block of y, offset)` writes.
    fn reduce_mut<const M: usize>(
        &self,
        partial: &mut [[f64; M]],
        y: &mut [[f64; M]],
        f: impl Fn(&mut [[f64; M]], usize) -> [f64; M] + Sync,
    ) -> [f64; M] {
        let b = self.block;
        let job = |(k, (ys, s)): (usize, (&mut [[f64; M]], &mut [f64; M]))| *s = f(ys, k * b);
        if y.len() >= PARALLEL_CELLS {
            y.par_chunks_mut(b)
                .zip(partial.par_iter_mut())
                .enumerate()
                .for_each(job);
        } else {
            y.chunks_mut(b)
                .zip(partial.iter_mut())
                .enumerate()
                .for_each(job);
        }
        sum_in_order(partial)
    }

    /// [`Self::reduce_mut`] over two fields written together.
    fn reduce_mut2<const M: usize>(
        &self,
        partial: &mut [[f64; M]],
        x: &mut [[f64; M]],
        y: &mut [[f64; M]],
        f: impl Fn(&mut [[f64; M]], &mut [[f64; M]], usize) -> [f64; M] + Sync,
    ) -> [f64; M] {
        let b = self.block;
        type Blocks<'a, const M: usize> =
            ((&'a mut [[f64; M]], &'a mut [[f64; M]]), &'a mut [f64; M]);
        let job = |(k, ((xs, ys), s)): (usize, Blocks<'_, M>)| *s = f(xs, ys, k * b);
        if x.len() >= PARALLEL_CELLS {
            x.par_chunks_mut(b)
                .zip(y.par_chunks_mut(b))
                .zip(partial.par_iter_mut())
                .enumerate()
                .for_each(job);
        } else {
            x.chunks_mut(b)
                .zip(y.chunks_mut(b))
                .zip(partial.iter_mut())
                .enumerate()
                .for_each(job);
        }
        sum_in_order(partial)
    }

    /// `f(block of y, offset)` on every block.
    fn for_blocks<const M: usize>(
        &self,
        y: &mut [[f64; M]],
        f: impl Fn(&mut [[f64; M]], usize) + Sync,
    ) {
        let b = self.block;
        if y.len() >= PARALLEL_CELLS {
            y.par_chunks_mut(b)
                .enumerate()
                .for_each(|(k, ys)| f(ys, k * b));
        } else {
            y.chunks_mut(b).enumerate().for_each(|(k, ys)| f(ys, k * b));
        }
    }
}

/// Σ of the block sums in block order.
fn sum_in_order<const M: usize>(partial: &[[f64; M]]) -> [f64; M] {
    partial.iter().fold([0.0; M], |mut acc, s| {
        for m in 0..M {
            acc[m] += s[m];
        }
        acc
    })
}

/// The neighbours of cell c = (i, j, k) through faces x+, x−, y+, y−, z+, z− (periodic
/// images across periodic faces; None through a bounded face).
fn neighbours(
    cells: [usize; 3],
    periodic: [bool; 3],
    ijk: [usize; 3],
    c: usize,
) -> [Option<usize>; 6] {
    let stride = [cells[1] * cells[2], cells[2], 1];
    let mut out = [None; 6];
    for a in 0..3 {
        let (n, s) = (cells[a], stride[a]);
        out[2 * a] = if ijk[a] + 1 < n {
            Some(c + s)
        } else {
            periodic[a].then(|| c + s - n * s)
        };
        out[2 * a + 1] = if ijk[a] > 0 {
            Some(c - s)
        } else {
            periodic[a].then(|| c + (n - 1) * s)
        };
    }
    out
}

fn check_cells(grid: &Grid, len: usize, what: &str) -> Result<()> {
    if len == grid.len() {
        Ok(())
    } else {
        Err(Error::Invalid {
            parameter: what.into(),
            reason: format!("{len} values for a grid of {} cells", grid.len()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::voidage::tests::Rng;

    fn mixed_grid() -> Grid {
        Grid::new(
            Vec3::zeros(),
            Vec3::new(1.0, 0.8, 0.6),
            [10, 8, 5],
            [true, false, true],
        )
        .unwrap()
    }

    fn some_blocked(g: &Grid) -> Vec<bool> {
        (0..g.len())
            .map(|c| g.ijk(c)[1] == 0 || c % 17 == 3)
            .collect()
    }

    fn unit_grid(cells: usize, periodic: [bool; 3]) -> Grid {
        Grid::new(
            Vec3::zeros(),
            Vec3::new(1.0, 1.0, 1.0),
            [cells; 3],
            periodic,
        )
        .unwrap()
    }

    /// (I − λ²∇²_h) x written out face by face, independently of [`Smoother`]'s masks.
    fn reference_apply(g: &Grid, length: f64, blocked: &[bool], x: &[f64]) -> Vec<f64> {
        let h = g.spacing();
        let is_blocked = |c: usize| !blocked.is_empty() && blocked[c];
        (0..g.len())
            .map(|c| {
                if is_blocked(c) {
                    return x[c];
                }
                let faces = neighbours(g.cells, g.periodic, g.ijk(c), c);
                let mut y = x[c];
                for (f, d) in faces.into_iter().enumerate() {
                    if let Some(d) = d
                        && d != c
                        && !is_blocked(d)
                    {
                        y += length * length / (h[f / 2] * h[f / 2]) * (x[c] - x[d]);
                    }
                }
                y
            })
            .collect()
    }

    #[test]
    fn smoothing_conserves_the_integral_and_keeps_constants_and_blocked_cells() {
        let g = mixed_grid();
        let blocked = some_blocked(&g);
        let mut rng = Rng(3);
        let before: Vec<f64> = (0..g.len()).map(|_| rng.next()).collect();
        for mask in [&[][..], &blocked[..]] {
            let mut f = before.clone();
            smooth(&g, &mut f, 0.25, mask).unwrap();
            let sum = |f: &[f64]| f.iter().sum::<f64>();
            let error = (sum(&f) / sum(&before) - 1.0).abs();
            eprintln!(
                "smoothing conservation error {error:.1e} (blocked cells: {})",
                !mask.is_empty()
            );
            assert!(error < 1e-14);
            assert!(f.iter().all(|&v| v >= 0.0));
            // it smooths: the variance drops
            let var = |f: &[f64]| {
                let m = sum(f) / f.len() as f64;
                f.iter().map(|v| (v - m) * (v - m)).sum::<f64>()
            };
            assert!(var(&f) < 0.3 * var(&before));
            for (c, &b) in mask.iter().enumerate() {
                if b {
                    assert_eq!(f[c], before[c]);
                }
            }
            // and it solves (I − λ²∇²) ξ_new = ξ_old
            let back = reference_apply(&g, 0.25, mask, &f);
            let residual = back
                .iter()
                .zip(&before)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(residual < 1e-9, "{residual}");
        }
        let mut constant = vec![0.3; g.len()];
        smooth(&g, &mut constant, 0.25, &blocked).unwrap();
        assert!(constant.iter().all(|&v| (v - 0.3).abs() < 1e-13));
        let mut f = before.clone();
        smooth(&g, &mut f, 0.0, &[]).unwrap();
        assert_eq!(f, before);
    }

    #[test]
    fn smoothing_spreads_a_particle_symmetrically_over_about_its_size() {
        let g = unit_grid(21, [true; 3]);
        let mut f = vec![0.0; g.len()];
        let centre = g.index(10, 10, 10);
        f[centre] = 1.0;
        smooth(&g, &mut f, 1.0 / 21.0, &[]).unwrap(); // λ = one cell
        let at = |i: usize, j: usize, k: usize| f[g.index(i, j, k)];
        assert!((at(11, 10, 10) - at(9, 10, 10)).abs() < 1e-15);
        assert!((at(11, 10, 10) - at(10, 11, 10)).abs() < 1e-15);
        assert!((at(10, 10, 11) - at(10, 9, 10)).abs() < 1e-15);
        assert!(at(10, 10, 10) > at(11, 10, 10) && at(11, 10, 10) > at(12, 10, 10));
        assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-13);
    }

    #[test]
    fn smoothing_a_vector_field_conserves_each_component() {
        let g = mixed_grid();
        let mut rng = Rng(5);
        let before: Vec<Vec3> = (0..g.len())
            .map(|_| Vec3::new(rng.next(), -rng.next(), rng.next() - 0.5))
            .collect();
        let mut f = before.clone();
        smooth_vec(&g, &mut f, 0.2, &some_blocked(&g)).unwrap();
        let (a, b) = (f.iter().sum::<Vec3>(), before.iter().sum::<Vec3>());
        assert!((a - b).norm() < 1e-13 * b.norm());
        assert!(smooth(&g, &mut [0.0; 3], 0.2, &[]).is_err());
        assert!(smooth(&g, &mut vec![0.0; g.len()], -1.0, &[]).is_err());
    }

    #[test]
    fn vector_smoothing_matches_the_scalar_one_and_any_thread_count() {
        // 40³ cells: above PARALLEL_CELLS, so the blocks run in parallel
        let g = Grid::new(
            Vec3::zeros(),
            Vec3::new(1.0, 1.0, 1.0),
            [40, 40, 40],
            [true, false, true],
        )
        .unwrap();
        let blocked = some_blocked(&g);
        let mut rng = Rng(11);
        let before: Vec<Vec3> = (0..g.len())
            .map(|_| Vec3::new(rng.next(), rng.next() - 0.5, 2.0 * rng.next()))
            .collect();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut f = before.clone();
                smooth_vec(&g, &mut f, 0.03, &blocked).unwrap();
                f
            })
        };
        let serial = run(1);
        assert_eq!(serial, run(3));
        // lockstep columns iterate until the slowest converges: the same solution to
        // the solve's tolerance (1e-10 relative residual; κ ≈ 18 here)
        for a in 0..3 {
            let mut f: Vec<f64> = before.iter().map(|v| v[a]).collect();
            smooth(&g, &mut f, 0.03, &blocked).unwrap();
            let scale = f.iter().map(|v| v.abs()).fold(0.0, f64::max);
            let diff = f
                .iter()
                .zip(&serial)
                .map(|(s, v)| (s - v[a]).abs())
                .fold(0.0, f64::max);
            assert!(diff < 1e-9 * scale, "component {a}: {diff:e}");
        }
    }
}
