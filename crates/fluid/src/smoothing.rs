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
//! [`SmoothingScheme::Explicit`] integrates the same diffusion over the same pseudo time
//! in N explicit steps instead, ξ ← ξ + (λ²/N) ∇²_h ξ with N = ⌈(8/3) λ² Σ_a 1/h_a²⌉
//! (8 at λ = h), so that every cell's own weight is at least 1/4: each step, and so S =
//! (I + (λ²/N)∇²_h)^N, is symmetric, conservative, constant-preserving and **positive**
//! (no field value below the smallest before). Its kernel is the discrete heat kernel
//! of the diffusion, near-Gaussian, where the implicit step's is e^{−r/λ}/r; both spread
//! a point by exactly 2λ² per axis (second moment, unbounded grid). It costs a quarter
//! of the implicit solve's passes at λ = h (8 against 30), each lighter (no residual).
//!
//! Each step is one pass over the cells (residual, step and update fused, the iterate
//! double-buffered). [`Smoother`] precomputes the operator (one weight per axis, the
//! diagonal of each cell, and the runs of unblocked cells along each row), keeps its
//! buffers (no allocation per solve) and smooths the components of a vector field, or
//! of a scalar and a vector field, in lockstep; [`smooth`] and [`smooth_vec`] are the
//! one-off forms. A pass skips the blocked cells and reads zero for the neighbour
//! through a closed face (the blocked cells hold zero in the iterates, a bounded face
//! has a row of zeros beyond it), so the face weights are the same for every cell and
//! each run is one loop without branches or weight lookups, which LLVM vectorises:
//! on study 1's chip grid with pillars (30 % of the cells blocked), an implicit step
//! costs about 22 instructions per cell for a scalar field and 19 per cell and
//! component for a vector field or the lockstep four, an explicit one 26 and 15–17
//! (with a face mask per cell looking up its weights: 81, 40–47, 72 and 36–39).

use std::ops::Range;

use colloidem_core::Vec3;
use colloidem_core::error::{Check, Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::grid::{Grid, check_cells};
use crate::solver::order::AxisOrder;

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

/// How the smoothing's diffusion is integrated over its pseudo time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SmoothingScheme {
    /// One implicit step, (I − λ²∇²_h) ξ_new = ξ_old (SPEC §5; CFDEM's
    /// `constDiffSmoothing`).
    #[default]
    Implicit,
    /// Explicit steps of the same diffusion, each with positive weights (module docs).
    Explicit,
}

impl SmoothingScheme {
    /// Explicit steps N of a smoothing over `length` (m) on cells `h` (m): the fewest
    /// with Σ_a 2 λ²/(N h_a²) ≤ 3/4 (module docs).
    pub fn explicit_steps(length: f64, h: [f64; 3]) -> usize {
        (8.0 / 3.0 * h.iter().map(|ha| length * length / (ha * ha)).sum::<f64>()).ceil() as usize
    }

    /// The smoothing's Fourier symbol (its factor on a grid mode) over `length` (m) on
    /// cells `h` (m), at the mode's 7-point Laplacian symbol `lam` = Σ_a (2 sin(k_a
    /// h_a/2)/h_a)² (1/m²): 1/(1 + λ² lam) implicit (to the solve's tolerance),
    /// (1 − λ² lam/N)^N explicit.
    pub fn symbol(self, length: f64, h: [f64; 3], lam: f64) -> f64 {
        let ell2 = length * length;
        match self {
            Self::Implicit => 1.0 / (1.0 + ell2 * lam),
            Self::Explicit => {
                let n = Self::explicit_steps(length, h);
                (1.0 - ell2 * lam / n as f64).powi(n as i32)
            }
        }
    }
}

/// Conservative implicit smoothing of the cell field `field` over `length` λ (m, ≥ 0; 0
/// is a no-op), `blocked` cells (length `grid.len()`, or empty for none) excluded.
pub fn smooth(grid: &Grid, field: &mut [f64], length: f64, blocked: &[bool]) -> Result<()> {
    Smoother::new(grid, length, blocked, SmoothingScheme::Implicit)?.smooth(field)
}

/// [`smooth`] for a vector field, each component conserved.
pub fn smooth_vec(grid: &Grid, field: &mut [Vec3], length: f64, blocked: &[bool]) -> Result<()> {
    Smoother::new(grid, length, blocked, SmoothingScheme::Implicit)?.smooth_vec(field)
}

/// The operator A = I − λ² ∇²_h of one grid, length and set of blocked cells, with the
/// buffers of its Chebyshev solves.
pub struct Smoother {
    op: Operator,
    scalar: Scratch<1>,
    vector: Scratch<3>,
    four: Scratch<4>,
}

/// The precomputed operator and its Chebyshev schedule.
///
/// A face is open when the neighbour exists, is not the cell itself and neither cell is
/// blocked. A cell's row (implicit: of A; explicit: of one step) has the weight w_a of
/// its axis on each open face (implicit: λ²/h_a²; explicit: λ²/(N h_a²)) and zero on the
/// closed ones, which the passes realise by reading zero for the neighbour instead: the
/// blocked cells hold zero in the iterates (they are outside the spans, keep their value
/// and are never written back), the neighbour row across a bounded face, or of a cell
/// that is its own periodic image, is a row of zeros, and so is the z neighbour of a
/// row end there. So every face term is w_a x_f, exactly the term of the per-face
/// weights, and the weights and the neighbour loads are the same for every cell.
struct Operator {
    cells: [usize; 3],
    /// Per axis, whether its periodic faces have a neighbour (periodic, and more than
    /// one cell).
    wraps: [bool; 3],
    /// Per axis, the weight w_a of its open faces.
    face_weight: [f64; 3],
    /// Per cell, the diagonal of its row (implicit: 1 + the weights of its open faces;
    /// explicit: 1 − their sum).
    diagonal: Vec<f64>,
    /// The runs of cells of each k-row that are not blocked (blocked cells keep their
    /// value: their row of A is the identity, so from x₀ = b their residual and steps
    /// are zero), row after row, a row's first and last cells each a span of their own
    /// (their z neighbours are across the row).
    spans: Vec<Span>,
    /// The spans of row r are `spans[row_spans[r]..row_spans[r + 1]]`.
    row_spans: Vec<usize>,
    scheme: SmoothingScheme,
    /// Cells per block of the parallel passes (whole k-rows).
    block: usize,
    /// Centre θ = (β + 1)/2 and half-width δ = (β − 1)/2 of the spectrum bound [1, β].
    centre: f64,
    half_width: f64,
    /// Chebyshev steps per solve.
    steps: usize,
    /// The C-order index of each stored cell (None: stored in C order).
    c_index: Option<Vec<usize>>,
}

/// A block of the next iterate and of the step.
type BlockPair<'a, const M: usize> = (&'a mut [[f64; M]], &'a mut [[f64; M]]);

/// Cells `start..end` of a k-row (row-local indices).
#[derive(Clone, Copy)]
struct Span {
    start: u32,
    end: u32,
}

/// Chebyshev vectors for `M` fields solved in lockstep: the right-hand side, the
/// iterate and its next value, and the step; and a k-row of zeros, the neighbour row
/// across closed faces.
struct Scratch<const M: usize> {
    b: Vec<[f64; M]>,
    x: Vec<[f64; M]>,
    next: Vec<[f64; M]>,
    d: Vec<[f64; M]>,
    zero: Vec<[f64; M]>,
}

impl<const M: usize> Scratch<M> {
    fn new() -> Self {
        Self {
            b: Vec::new(),
            x: Vec::new(),
            next: Vec::new(),
            d: Vec::new(),
            zero: Vec::new(),
        }
    }

    fn resize(&mut self, cells: usize, row: usize) {
        for v in [&mut self.b, &mut self.x, &mut self.next, &mut self.d] {
            v.resize(cells, [0.0; M]);
        }
        self.zero.resize(row, [0.0; M]);
    }
}

impl Smoother {
    /// The smoothing over `length` (m, ≥ 0) on `grid` with `blocked` cells (empty: none).
    pub fn new(
        grid: &Grid,
        length: f64,
        blocked: &[bool],
        scheme: SmoothingScheme,
    ) -> Result<Self> {
        let length = Check::new("smoothing length", "m", length).non_negative()?;
        if !blocked.is_empty() {
            check_cells(grid.len(), blocked.len(), "blocked cells")?;
        }
        // thin boxes are stored with their longest axis innermost (the passes run along
        // it); the operator is the same, on the box with its axes relabelled
        let order = AxisOrder::for_box(grid.cells);
        if order.is_identity() {
            return Self::stored(grid, length, blocked, scheme, None);
        }
        let stored = Grid::new(
            Vec3::from(order.storage([grid.lo.x, grid.lo.y, grid.lo.z])),
            Vec3::from(order.storage([grid.hi.x, grid.hi.y, grid.hi.z])),
            order.storage_dims(),
            order.storage(grid.periodic),
        )?;
        let c = order.c_indices();
        let blocked: Vec<bool> = if blocked.is_empty() {
            Vec::new()
        } else {
            c.iter().map(|&c| blocked[c]).collect()
        };
        Self::stored(&stored, length, &blocked, scheme, Some(c))
    }

    /// The smoothing on `grid` as stored (`c_index`: the C-order index of each stored
    /// cell of the caller's fields; None: the same order).
    fn stored(
        grid: &Grid,
        length: f64,
        blocked: &[bool],
        scheme: SmoothingScheme,
        c_index: Option<Vec<usize>>,
    ) -> Result<Self> {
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
        let steps = match scheme {
            _ if rho <= 0.0 => 0,
            SmoothingScheme::Implicit => {
                ((2.0 * (beta - 1.0) / SMOOTH_TOLERANCE).ln() / -rho.ln()).ceil() as usize
            }
            // every cell keeps at least 1/4 of itself per step: Σ_a 2 λ²/(N h_a²) ≤ 3/4
            SmoothingScheme::Explicit => SmoothingScheme::explicit_steps(length, [h.x, h.y, h.z]),
        };
        if scheme == SmoothingScheme::Explicit && steps > 0 {
            for w in weights.iter_mut() {
                let mut own = 1.0;
                for f in w.iter_mut().take(6) {
                    *f /= steps as f64;
                    own -= *f;
                }
                w[6] = own;
            }
        }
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
        let (mut spans, mut row_spans) = (Vec::new(), vec![0]);
        for row in 0..grid.len() / nz {
            let mut start = None;
            for k in 0..=nz {
                // a run ends at a blocked cell, at the row's end and after its first and
                // before its last cell
                let split = k == nz || k == 1 || k == nz - 1 || is_blocked(row * nz + k);
                if let Some(s) = start.filter(|_| split) {
                    spans.push(Span {
                        start: s as u32,
                        end: k as u32,
                    });
                    start = None;
                }
                if k < nz && start.is_none() && !is_blocked(row * nz + k) {
                    start = Some(k);
                }
            }
            row_spans.push(spans.len());
        }
        Ok(Self {
            op: Operator {
                cells: grid.cells,
                wraps: [0, 1, 2].map(|a| grid.periodic[a] && grid.cells[a] > 1),
                face_weight: [0, 2, 4].map(|f| weights[63][f]),
                diagonal: open.iter().map(|&m| weights[usize::from(m)][6]).collect(),
                spans,
                row_spans,
                block: CELL_CHUNK.div_ceil(nz) * nz,
                scheme,
                centre,
                half_width,
                steps,
                c_index,
            },
            scalar: Scratch::new(),
            vector: Scratch::new(),
            four: Scratch::new(),
        })
    }

    /// Steps per smoothing: Chebyshev steps (implicit) or explicit steps, each one pass
    /// over the cells.
    pub fn steps(&self) -> usize {
        self.op.steps
    }

    /// Smooths the cell field `field` in place.
    pub fn smooth(&mut self, field: &mut [f64]) -> Result<()> {
        self.op.smooth_cells(&mut self.scalar, field)
    }

    /// Smooths the vector cell field `field` in place, the components in lockstep.
    pub fn smooth_vec(&mut self, field: &mut [Vec3]) -> Result<()> {
        self.op.smooth_cells(&mut self.vector, field)
    }

    /// Smooths a scalar and a vector cell field in place, the four components in
    /// lockstep (one pass over the cells per step for both).
    pub fn smooth_with_vec(&mut self, scalar: &mut [f64], field: &mut [Vec3]) -> Result<()> {
        self.op.smooth_cells(&mut self.four, &mut (scalar, field))
    }
}

/// `M` cell fields smoothed in lockstep, read and written per cell.
trait CellFields<const M: usize> {
    /// Cells of each field (all the same length).
    fn cells(&self) -> Result<usize>;
    fn load(&self, c: usize) -> [f64; M];
    fn store(&mut self, c: usize, x: &[f64; M]);
}

impl CellFields<1> for [f64] {
    fn cells(&self) -> Result<usize> {
        Ok(self.len())
    }
    fn load(&self, c: usize) -> [f64; 1] {
        [self[c]]
    }
    fn store(&mut self, c: usize, x: &[f64; 1]) {
        self[c] = x[0];
    }
}

impl CellFields<3> for [Vec3] {
    fn cells(&self) -> Result<usize> {
        Ok(self.len())
    }
    fn load(&self, c: usize) -> [f64; 3] {
        self[c].into()
    }
    fn store(&mut self, c: usize, x: &[f64; 3]) {
        self[c] = Vec3::from(*x);
    }
}

impl CellFields<4> for (&mut [f64], &mut [Vec3]) {
    fn cells(&self) -> Result<usize> {
        check_cells(self.0.len(), self.1.len(), "smoothed vector field")?;
        Ok(self.0.len())
    }
    fn load(&self, c: usize) -> [f64; 4] {
        let v = &self.1[c];
        [self.0[c], v.x, v.y, v.z]
    }
    fn store(&mut self, c: usize, x: &[f64; 4]) {
        self.0[c] = x[0];
        self.1[c] = Vec3::new(x[1], x[2], x[3]);
    }
}

impl Operator {
    /// Smooths the `M` cell fields of `fields` in place through the columns of `s`.
    fn smooth_cells<const M: usize, F: CellFields<M> + ?Sized>(
        &self,
        s: &mut Scratch<M>,
        fields: &mut F,
    ) -> Result<()> {
        check_cells(self.diagonal.len(), fields.cells()?, "smoothed field")?;
        // no step: A = I (zero length, or no open face), the smoothing is the identity
        if self.steps == 0 {
            return Ok(());
        }
        s.resize(self.diagonal.len(), self.cells[2]);
        // the caller's index of stored cell t
        let at = |t: usize| self.c_index.as_ref().map_or(t, |c| c[t]);
        for (t, b) in s.b.iter_mut().enumerate() {
            *b = fields.load(at(t));
        }
        self.solve(s);
        // the blocked cells keep their value
        self.each_span(|cells| {
            for t in cells {
                fields.store(at(t), &s.x[t]);
            }
        });
        Ok(())
    }

    /// Runs `f` over the stored cells of each span.
    fn each_span(&self, mut f: impl FnMut(Range<usize>)) {
        let nz = self.cells[2];
        for (row, r) in self.row_spans.windows(2).enumerate() {
            for span in &self.spans[r[0]..r[1]] {
                f(row * nz + span.start as usize..row * nz + span.end as usize);
            }
        }
    }

    /// ξ = P_N(A) b for the `M` columns of `s.b` into `s.x`: N Chebyshev steps from
    /// x₀ = b, each one fused pass: r_k = b − A x_k, d_k = ρ_k ρ_{k−1} d_{k−1} + (2ρ_k/δ)
    /// r_k (d₀ = r₀/θ), x_{k+1} = x_k + d_k, with ρ₀ = δ/θ and ρ_k = 1/(2θ/δ − ρ_{k−1}),
    /// over the spans' cells; the blocked cells hold zero in both iterates throughout.
    fn solve<const M: usize>(&self, s: &mut Scratch<M>) {
        s.x.fill([0.0; M]);
        s.next.fill([0.0; M]);
        self.each_span(|cells| s.x[cells.clone()].copy_from_slice(&s.b[cells]));
        if self.scheme == SmoothingScheme::Explicit {
            for _ in 0..self.steps {
                self.step(s, None);
            }
            return;
        }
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
            self.step(s, Some((keep, push)));
        }
    }

    /// One Chebyshev step with `chebyshev` = (keep, push): d ← keep d + push (b − A x),
    /// next = x + d; or (None) one explicit step, next = w_c x + Σ_f w_f x_f; over the
    /// spans' cells. Each row takes its neighbour rows as slices (the zero row across a
    /// closed face), each span its cells and their neighbours as slices of equal length:
    /// the z neighbours are the cells next to them, around the row (or zero) for the
    /// row's end cells, so the loop over the span has no branch. The next iterate then
    /// becomes the iterate.
    fn step<const M: usize>(&self, s: &mut Scratch<M>, chebyshev: Option<(f64, f64)>) {
        let Scratch {
            b,
            x,
            next,
            d,
            zero,
        } = s;
        let [nx, ny, nz] = self.cells;
        let sx = ny * nz;
        let block = |(q0, (next, d)): (usize, BlockPair<'_, M>)| {
            let o = q0 * self.block;
            for (q, (n_row, d_row)) in next.chunks_mut(nz).zip(d.chunks_mut(nz)).enumerate() {
                let row = o / nz + q;
                let spans = &self.spans[self.row_spans[row]..self.row_spans[row + 1]];
                if spans.is_empty() {
                    continue;
                }
                let (i, j, base) = (row / ny, row % ny, row * nz);
                let xp = if i + 1 < nx {
                    Some(base + sx)
                } else {
                    self.wraps[0].then(|| base + sx - nx * sx)
                };
                let xm = if i > 0 {
                    Some(base - sx)
                } else {
                    self.wraps[0].then(|| base + (nx - 1) * sx)
                };
                let yp = if j + 1 < ny {
                    Some(base + nz)
                } else {
                    self.wraps[1].then(|| base + nz - ny * nz)
                };
                let ym = if j > 0 {
                    Some(base - nz)
                } else {
                    self.wraps[1].then(|| base + (ny - 1) * nz)
                };
                let faces = [xp, xm, yp, ym].map(|r| r.map_or(&zero[..], |r| &x[r..r + nz]));
                let row_x = &x[base..base + nz];
                // the z neighbours of the row's end cells, around the row
                let (first, last) = if self.wraps[2] {
                    (&row_x[..1], &row_x[nz - 1..])
                } else {
                    (&zero[..1], &zero[..1])
                };
                let pass = Row {
                    spans,
                    diagonal: &self.diagonal[base..base + nz],
                    x: row_x,
                    b: &b[base..base + nz],
                    faces,
                    ends: [first, last],
                };
                self.row(&pass, n_row, d_row, chebyshev);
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
        std::mem::swap(x, next);
    }

    /// The pass of [`Operator::step`] over the spans of one row into its cells of `next`
    /// and `d` (a function of its own: its outputs are then known not to overlap its
    /// inputs, which the loops over the spans need to vectorise without checks).
    #[inline(never)]
    fn row<const M: usize>(
        &self,
        row: &Row<'_, M>,
        next: &mut [[f64; M]],
        d: &mut [[f64; M]],
        chebyshev: Option<(f64, f64)>,
    ) {
        // every slice cut to the row's length once: the spans' bounds are then checked
        // once per span, not once per slice
        let nz = row.x.len();
        let (x, diagonal, b) = (row.x, &row.diagonal[..nz], &row.b[..nz]);
        let [xp, xm, yp, ym] = row.faces;
        let (xp, xm, yp, ym) = (&xp[..nz], &xm[..nz], &yp[..nz], &ym[..nz]);
        let (next, d) = (&mut next[..nz], &mut d[..nz]);
        for span in row.spans {
            let cells = span.start as usize..span.end as usize;
            let (start, end) = (cells.start, cells.end);
            let span_cells = Cells {
                weight: self.face_weight,
                diagonal: &diagonal[cells.clone()],
                x: &x[cells.clone()],
                faces: [
                    &xp[cells.clone()],
                    &xm[cells.clone()],
                    &yp[cells.clone()],
                    &ym[cells.clone()],
                    if end == nz {
                        row.ends[0]
                    } else {
                        &x[start + 1..end + 1]
                    },
                    if start == 0 {
                        row.ends[1]
                    } else {
                        &x[start - 1..end - 1]
                    },
                ],
            };
            let next = &mut next[cells.clone()];
            match chebyshev {
                Some((keep, push)) => {
                    span_cells.chebyshev(&b[cells.clone()], &mut d[cells], next, keep, push)
                }
                None => span_cells.explicit(next),
            }
        }
    }
}

/// One k-row of a pass: its spans, its cells' diagonals, iterate and right-hand side,
/// its x+, x−, y+, y− neighbour rows (the zero row across closed faces), and the z
/// neighbours of its last and first cells (its first and last cells around the row,
/// else zero).
struct Row<'a, const M: usize> {
    spans: &'a [Span],
    diagonal: &'a [f64],
    x: &'a [[f64; M]],
    b: &'a [[f64; M]],
    faces: [&'a [[f64; M]]; 4],
    ends: [&'a [[f64; M]]; 2],
}

/// The cells of one span: the face weight of each axis, the cells' diagonals and
/// iterate, and their neighbours through faces x+, x−, y+, y−, z+, z− (zero through
/// closed faces), all of the span's length.
struct Cells<'a, const M: usize> {
    weight: [f64; 3],
    diagonal: &'a [f64],
    x: &'a [[f64; M]],
    faces: [&'a [[f64; M]]; 6],
}

impl<const M: usize> Cells<'_, M> {
    /// The span cut to its first `n` cells (all of them: the loops over the cut span
    /// index it without bounds checks).
    #[inline(always)]
    fn cut(&self, n: usize) -> Self {
        let [e, f, g, h, u, v] = self.faces;
        Self {
            weight: self.weight,
            diagonal: &self.diagonal[..n],
            x: &self.x[..n],
            faces: [&e[..n], &f[..n], &g[..n], &h[..n], &u[..n], &v[..n]],
        }
    }

    /// The own and face terms w_c x and Σ_f w_f x_f of cell k's component m.
    #[inline(always)]
    fn terms(&self, k: usize, m: usize) -> (f64, f64) {
        let [wx, wy, wz] = self.weight;
        let [e, f, g, h, u, v] = self.faces;
        // summed as a tree: a chain of six dependent additions would bound the loop by
        // the add latency
        let faces = (wx * e[k][m] + wx * f[k][m])
            + (wy * g[k][m] + wy * h[k][m])
            + (wz * u[k][m] + wz * v[k][m]);
        (self.diagonal[k] * self.x[k][m], faces)
    }

    /// One Chebyshev step of the span: d ← keep d + push (b − A x), next = x + d.
    #[inline(always)]
    fn chebyshev(
        &self,
        b: &[[f64; M]],
        d: &mut [[f64; M]],
        next: &mut [[f64; M]],
        keep: f64,
        push: f64,
    ) {
        let n = next.len();
        let (cells, b, d) = (self.cut(n), &b[..n], &mut d[..n]);
        for k in 0..n {
            for m in 0..M {
                let (own, faces) = cells.terms(k, m);
                d[k][m] = keep * d[k][m] + push * (b[k][m] - (own - faces));
                next[k][m] = cells.x[k][m] + d[k][m];
            }
        }
    }

    /// One explicit step of the span: next = w_c x + Σ_f w_f x_f.
    #[inline(always)]
    fn explicit(&self, next: &mut [[f64; M]]) {
        let cells = self.cut(next.len());
        for (k, next) in next.iter_mut().enumerate() {
            for (m, next) in next.iter_mut().enumerate() {
                let (own, faces) = cells.terms(k, m);
                *next = own + faces;
            }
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
mod tests;
