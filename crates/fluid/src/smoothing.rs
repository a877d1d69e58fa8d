//! Conservative smoothing of cell fields (SPEC §5): one implicit step of the diffusion
//! ∂ξ/∂t = ∇·(λ²/Δt ∇ξ) over a pseudo time Δt, i.e. the solve
//!
//! A ξ_new = ξ_old,  A = I − λ² ∇²_h,
//!
//! with the 7-point Laplacian, zero flux through bounded faces and through the faces of
//! blocked (wall) cells, which keep their value. λ ≈ d_p spreads a particle over about
//! its own size.
//!
//! The solve is Chebyshev iteration (Saad, *Iterative Methods for Sparse Linear
//! Systems*, 2nd ed., Alg. 12.1) on the spectrum of A, which lies in [1, β] with β ≤ 1 +
//! 2 max_c Σ_faces λ²/h² (Gershgorin), started from ξ₀ = ξ_old and run for a fixed number
//! of steps N chosen so that the relative residual is below [`SMOOTH_TOLERANCE`] for any
//! field. Because N and the step coefficients do not depend on the field, the result is
//! P_N(A) ξ_old with one fixed polynomial P_N, so the discrete smoothing operator
//! S = P_N(A) is
//! - **symmetric** (A is): Σ_c (S a)_c b_c = Σ_c a_c (S b)_c, which the coupling's
//!   momentum balance needs (deposition smoothed by S, the velocity the particles see
//!   smoothed by S), to round-off whatever the residual;
//! - **conservative**: A's column sums are one, r₀ = (I − A) ξ_old sums to zero and so
//!   does every step, so Σ ξ V_cell is kept to round-off (≈ 1e-15 relative);
//! - constant-preserving, and the same for any thread count (no reductions at all).
//!
//! Each step is one pass over the cells (residual, step and update fused, the iterate
//! double-buffered). [`Smoother`] precomputes the operator (one byte per cell: which of
//! its six faces are open), keeps its buffers (no allocation per solve) and smooths the
//! three components of a vector field in lockstep; [`smooth`] and [`smooth_vec`] are
//! the one-off forms.

use colloidem_core::Vec3;
use colloidem_core::error::{Check, Error, Result};
use rayon::prelude::*;

use crate::grid::{Grid, check_cells};

/// Cells per block of the parallel passes (rounded up to whole k-rows).
const CELL_CHUNK: usize = 4096;

/// Cells from which the smoothing runs in parallel.
const PARALLEL_CELLS: usize = 2 * CELL_CHUNK;

/// Most Chebyshev steps of one smoothing (a smoothing length of about 40 cells).
const MAX_STEPS: usize = 2000;

/// Bound on the relative residual ‖A ξ_new − ξ_old‖/‖ξ_old‖ of every smoothing. The
/// integral and the symmetry are exact whatever the residual, so this only sets how
/// closely the filter follows the exact implicit diffusion: to 1e-6, far below any
/// modelling difference (30 steps at λ = h instead of 46 for 1e-10; a particle's
/// smoothed volume then has no negative lobes, measured on the study grid).
const SMOOTH_TOLERANCE: f64 = 1e-6;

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
/// buffers of its Chebyshev solves.
pub struct Smoother {
    op: Operator,
    scalar: Scratch<1>,
    vector: Scratch<3>,
}

/// The precomputed operator and its Chebyshev schedule.
struct Operator {
    cells: [usize; 3],
    /// Per cell, bit f set when face f (x+, x−, y+, y−, z+, z−) is open: the neighbour
    /// exists, is not the cell itself and neither cell is blocked.
    open: Vec<u8>,
    /// Per face mask: the six face weights λ²/h_a² of the open faces and the diagonal.
    weights: [[f64; 7]; 64],
    /// Cells per block of the parallel passes (whole k-rows).
    block: usize,
    /// Centre θ = (β + 1)/2 and half-width δ = (β − 1)/2 of the spectrum bound [1, β].
    centre: f64,
    half_width: f64,
    /// Chebyshev steps per solve.
    steps: usize,
}

/// A block of the next iterate and of the step.
type BlockPair<'a, const M: usize> = (&'a mut [[f64; M]], &'a mut [[f64; M]]);

/// Chebyshev vectors for `M` fields solved in lockstep: the right-hand side, the
/// iterate and its next value, and the step.
struct Scratch<const M: usize> {
    b: Vec<[f64; M]>,
    x: Vec<[f64; M]>,
    next: Vec<[f64; M]>,
    d: Vec<[f64; M]>,
}

impl<const M: usize> Scratch<M> {
    fn new() -> Self {
        Self {
            b: Vec::new(),
            x: Vec::new(),
            next: Vec::new(),
            d: Vec::new(),
        }
    }

    fn resize(&mut self, cells: usize) {
        for v in [&mut self.b, &mut self.x, &mut self.next, &mut self.d] {
            v.resize(cells, [0.0; M]);
        }
    }
}

impl Smoother {
    /// The smoothing over `length` (m, ≥ 0) on `grid` with `blocked` cells (empty: none).
    pub fn new(grid: &Grid, length: f64, blocked: &[bool]) -> Result<Self> {
        let length = Check::new("smoothing length", "m", length).non_negative()?;
        if !blocked.is_empty() {
            check_cells(grid.len(), blocked.len(), "blocked cells")?;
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
            .collect::<Vec<u8>>();
        // spectrum of A within [1, β], β by Gershgorin: 1 + twice the open-face weights
        let beta = open
            .iter()
            .map(|&m| 2.0 * weights[usize::from(m)][6] - 1.0)
            .fold(1.0, f64::max);
        let (centre, half_width) = (0.5 * (beta + 1.0), 0.5 * (beta - 1.0));
        // ‖r_N‖ ≤ 2 ρ^N ‖r₀‖, ρ = (√κ − 1)/(√κ + 1), κ = β, and ‖r₀‖ = ‖(I − A) b‖ ≤
        // (β − 1) ‖b‖
        let root = beta.sqrt();
        let rho = (root - 1.0) / (root + 1.0);
        let steps = if rho > 0.0 {
            ((2.0 * (beta - 1.0) / SMOOTH_TOLERANCE).ln() / -rho.ln()).ceil() as usize
        } else {
            0
        };
        if steps > MAX_STEPS {
            return Err(Error::Invalid {
                parameter: "smoothing length".into(),
                reason: format!(
                    "{length:e} m is {:.1} cells: its smoothing would take {steps} Chebyshev \
                     steps (at most {MAX_STEPS}); use a smoothing length of a few cells at most",
                    length / h.min()
                ),
            });
        }
        let nz = grid.cells[2];
        Ok(Self {
            op: Operator {
                cells: grid.cells,
                open,
                weights,
                block: CELL_CHUNK.div_ceil(nz) * nz,
                centre,
                half_width,
                steps,
            },
            scalar: Scratch::new(),
            vector: Scratch::new(),
        })
    }

    /// Smooths the cell field `field` in place.
    pub fn smooth(&mut self, field: &mut [f64]) -> Result<()> {
        self.op
            .smooth_field(&mut self.scalar, field, |f| [*f], |x| x[0])
    }

    /// Smooths the vector cell field `field` in place, the components in lockstep.
    pub fn smooth_vec(&mut self, field: &mut [Vec3]) -> Result<()> {
        self.op.smooth_field(
            &mut self.vector,
            field,
            |f| [f.x, f.y, f.z],
            |x| Vec3::new(x[0], x[1], x[2]),
        )
    }
}

impl Operator {
    /// Smooths `field` in place through the `M` columns of `s` (`load` and `store`
    /// convert a cell's value).
    fn smooth_field<T, const M: usize>(
        &self,
        s: &mut Scratch<M>,
        field: &mut [T],
        load: impl Fn(&T) -> [f64; M],
        store: impl Fn(&[f64; M]) -> T,
    ) -> Result<()> {
        check_cells(self.open.len(), field.len(), "smoothed field")?;
        // no step: A = I (zero length, or no open face), the smoothing is the identity
        if self.steps == 0 {
            return Ok(());
        }
        s.resize(field.len());
        for (b, f) in s.b.iter_mut().zip(field.iter()) {
            *b = load(f);
        }
        self.solve(s);
        for (f, x) in field.iter_mut().zip(&s.x) {
            *f = store(x);
        }
        Ok(())
    }

    /// ξ = P_N(A) b for the `M` columns of `s.b` into `s.x`: N Chebyshev steps from
    /// x₀ = b, each one fused pass: r_k = b − A x_k, d_k = ρ_k ρ_{k−1} d_{k−1} + (2ρ_k/δ)
    /// r_k (d₀ = r₀/θ), x_{k+1} = x_k + d_k, with ρ₀ = δ/θ and ρ_k = 1/(2θ/δ − ρ_{k−1}).
    fn solve<const M: usize>(&self, s: &mut Scratch<M>) {
        s.x.copy_from_slice(&s.b);
        let (theta, delta) = (self.centre, self.half_width);
        let mut rho_old = delta / theta;
        for k in 0..self.steps {
            let (keep, push) = if k == 0 {
                (0.0, 1.0 / theta)
            } else {
                let rho = 1.0 / (2.0 * theta / delta - rho_old);
                let coefficients = (rho * rho_old, 2.0 * rho / delta);
                rho_old = rho;
                coefficients
            };
            self.step(&s.b, &s.x, &mut s.next, &mut s.d, keep, push);
            std::mem::swap(&mut s.x, &mut s.next);
        }
    }

    /// One Chebyshev step: d ← keep d + push (b − A x), next = x + d. Closed faces have
    /// weight zero and an in-range stand-in neighbour (the periodic image), so the loop
    /// has no branch per face.
    fn step<const M: usize>(
        &self,
        b: &[[f64; M]],
        x: &[[f64; M]],
        next: &mut [[f64; M]],
        d: &mut [[f64; M]],
        keep: f64,
        push: f64,
    ) {
        let [nx, ny, nz] = self.cells;
        let sx = ny * nz;
        let block = |(q0, (next, d)): (usize, BlockPair<'_, M>)| {
            let o = q0 * self.block;
            for (q, (n_row, d_row)) in next.chunks_mut(nz).zip(d.chunks_mut(nz)).enumerate() {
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
                for (k, (nv, dv)) in n_row.iter_mut().zip(d_row.iter_mut()).enumerate() {
                    let c = base + k;
                    let zp = if k + 1 < nz { c + 1 } else { base };
                    let zm = if k > 0 { c - 1 } else { base + nz - 1 };
                    let [e, f, g, h, u, v] =
                        [xp + k, xm + k, yp + k, ym + k, zp, zm].map(|n| &x[n]);
                    let w = &self.weights[usize::from(self.open[c])];
                    for m in 0..M {
                        // summed as a tree: a chain of six dependent subtractions would
                        // bound the loop by the add latency
                        let faces = (w[0] * e[m] + w[1] * f[m]) + (w[2] * g[m] + w[3] * h[m]);
                        let ax = w[6] * x[c][m] - (faces + (w[4] * u[m] + w[5] * v[m]));
                        dv[m] = keep * dv[m] + push * (b[c][m] - ax);
                        nv[m] = x[c][m] + dv[m];
                    }
                }
            }
        };
        if next.len() >= PARALLEL_CELLS {
            next.par_chunks_mut(self.block)
                .zip(d.par_chunks_mut(self.block))
                .enumerate()
                .for_each(block);
        } else {
            next.chunks_mut(self.block)
                .zip(d.chunks_mut(self.block))
                .enumerate()
                .for_each(block);
        }
    }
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
            // and it solves (I − λ²∇²) ξ_new = ξ_old to the bound on ‖r‖/‖ξ_old‖
            let back = reference_apply(&g, 0.25, mask, &f);
            let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
            let residual = norm(&mut back.iter().zip(&before).map(|(a, b)| a - b))
                / norm(&mut before.iter().copied());
            assert!(residual <= SMOOTH_TOLERANCE, "{residual:e}");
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
    fn vector_smoothing_is_the_scalar_one_for_any_thread_count() {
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
        // the same polynomial on each column: exactly the scalar smoothing
        for a in 0..3 {
            let mut f: Vec<f64> = before.iter().map(|v| v[a]).collect();
            smooth(&g, &mut f, 0.03, &blocked).unwrap();
            assert!(
                f.iter().zip(&serial).all(|(s, v)| *s == v[a]),
                "component {a}"
            );
        }
    }

    #[test]
    fn smoothing_is_symmetric_and_meets_its_residual_bound_on_a_point_source() {
        let g = mixed_grid();
        let blocked = some_blocked(&g);
        let mut rng = Rng(7);
        let a: Vec<f64> = (0..g.len()).map(|_| rng.next()).collect();
        let b: Vec<f64> = (0..g.len()).map(|_| rng.next() - 0.5).collect();
        let (mut sa, mut sb) = (a.clone(), b.clone());
        let mut s = Smoother::new(&g, 0.25, &blocked).unwrap();
        s.smooth(&mut sa).unwrap();
        s.smooth(&mut sb).unwrap();
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
        let (ab, ba) = (dot(&sa, &b), dot(&a, &sb));
        // round-off of sums over 400 cells
        assert!(
            (ab - ba).abs() < 1e-13 * ab.abs().max(ba.abs()),
            "{ab} vs {ba}"
        );
        // a point source (a particle in one cell): the residual bound of the solve
        let mut f = vec![0.0; g.len()];
        let c = g.index(4, 4, 2);
        assert!(!blocked[c]);
        f[c] = 1.0;
        let source = f.clone();
        s.smooth(&mut f).unwrap();
        let back = reference_apply(&g, 0.25, &blocked, &f);
        let residual = back
            .iter()
            .zip(&source)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        assert!(residual <= SMOOTH_TOLERANCE, "{residual:e}");
        assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        // a smoothing over far more cells than the grid is refused, naming the length
        let msg = Smoother::new(&g, 10.0, &[]).err().unwrap().to_string();
        assert!(msg.contains("smoothing length"), "{msg}");
    }
}
