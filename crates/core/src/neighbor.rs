//! Verlet neighbour lists built from a cell grid, and the Morton (Z-order) ordering of
//! particles that the engine applies to its SoA arrays at every rebuild.
//!
//! # Lists
//! [`NeighborList`] holds *full* lists (j in list(i) ⇔ i in list(j)) in CSR form, each
//! particle's list sorted ascending, so that pair forces can be gathered per particle
//! without races and in a deterministic order. A pair (i, j) is listed when its centre
//! distance (minimum image) is below `r_i + r_j + range + skin`; the list stays valid
//! (covers every pair within `r_i + r_j + range`) until some particle has moved more than
//! `skin / 2` since the build, which [`NeighborList::needs_rebuild`] checks cheaply.
//!
//! Each build also numbers the unordered pairs (a *half list*: the pairs (i, j > i) in CSR
//! order get consecutive slots) and records for every entry of the full list the slot of
//! its pair, so that a force loop can evaluate each pair once into its slot and every
//! particle can then sum its pairs in ascending partner order (see `crate::forces`).
//!
//! # Cell grid
//! The grid has cells of edge ≥ `2·r_max + range + skin` on every axis, so every listed
//! pair lies in the same or adjacent cells (a 27-cell stencil). Along a periodic axis with
//! fewer than 3 cells the ±1 neighbours would alias the same cell (or the cell itself); such
//! an axis gets one cell and the minimum image is taken explicitly along it (brute force along
//! that axis), so every pair is still found exactly once. On non-periodic axes particles
//! outside the box are clamped into the edge cells. The cell count is capped at about
//! 2·N + 27 (larger cells, still exact) so dilute or huge boxes do not blow up memory.
//!
//! # Parallelism and allocation
//! Above [`PARALLEL_THRESHOLD`] particles (and when the current rayon pool has more than
//! one thread) the build gathers lists in fixed chunks of [`CHUNK`] particles in parallel;
//! the output is bit-identical to the serial build (each list is computed independently
//! and sorted). All buffers are kept between builds: once capacities have grown, neither
//! `build` nor `needs_rebuild` allocates.
//!
//! # Cost
//! Build, φ = 0.3, range = 0.25·a, skin = 0.1·a (3.9 neighbours per particle, ≈ 25
//! candidates), Morton-ordered, 2-core Xeon VM (test `neighbor_build_timing`, ignored):
//! 10⁴ particles 160 ns/particle on 1 thread, 93 ns on 2; 10⁵ particles 180 ns on 1
//! thread, 107 ns on 2. In random particle order the 10⁵ build costs ≈ 320 ns/particle on
//! 1 thread: sort the particles with [`morton_order`]. `needs_rebuild` costs 1–2 ns/particle.

use rayon::prelude::*;

use crate::Vec3;
use crate::domain::Domain;
use crate::error::{Check, Error, Result};

/// Particle count from which [`NeighborList::build`] runs in parallel (if the current rayon
/// pool has more than one thread).
///
/// Measured on the 2-core development VM (Xeon, shared), fully periodic box, φ = 0.3,
/// monodisperse a, range = 0.25·a, skin = 0.1·a (3.9 neighbours per particle),
/// Morton-ordered particles, fastest of many builds
/// (`cargo test --release -p colloidem-core --lib -- --ignored neighbor_parallel_threshold`):
///
/// | N      | serial  | 2 threads | speed-up |
/// |--------|---------|-----------|----------|
/// | 500    | 52 µs   | 53 µs     | 0.98     |
/// | 750    | 102 µs  | 78–82 µs  | 1.25–1.33|
/// | 1000   | 145 µs  | 80–133 µs | 1.1–1.8  |
/// | 2000   | 310 µs  | 200 µs    | 1.6      |
/// | 8000   | 1.30 ms | 0.76 ms   | 1.7      |
///
/// Break-even lies between 500 and 750 particles (2–3 chunks); the threshold is set a little above it, where
/// the gain is clear, so that smaller systems never pay the dispatch overhead.
pub const PARALLEL_THRESHOLD: usize = 1024;

/// Particle count from which [`NeighborList::needs_rebuild`] checks displacements in
/// parallel. The serial check costs 1–2 ns per particle and is memory-bound: on 2 threads
/// it broke even at ≈ 6.5·10⁴ particles and gained ≈ 10 % at 2.6·10⁵ (same measurement).
pub const REBUILD_CHECK_PARALLEL_THRESHOLD: usize = 131_072;

/// Particles per parallel task of the build (fixed: results never depend on the thread count).
pub const CHUNK: usize = 256;

/// Relative margin keeping cell edges strictly above the cut-off despite rounding.
const CELL_MARGIN: f64 = 1e-9;

/// One axis of the cell grid.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Axis {
    /// Cells along the axis (≥ 1; ≥ 3 when periodic unless `brute`).
    n: usize,
    /// 1 / cell edge, 1/m.
    inv_h: f64,
    /// Box edge, m.
    len: f64,
    /// Half box edge, m.
    half: f64,
    periodic: bool,
    /// Periodic with a single cell: minimum image by comparison along this axis.
    brute: bool,
}

impl Axis {
    /// Relative coordinate (m, from `lo`; wrapped into [0, len) if periodic) and cell index.
    #[inline]
    fn locate(&self, x: f64, lo: f64) -> (f64, usize) {
        let mut u = x - lo;
        if self.periodic && !(0.0..self.len).contains(&u) {
            u -= self.len * (u / self.len).floor();
            if u >= self.len || u < 0.0 {
                u = 0.0;
            }
        }
        // `as usize` saturates: negative coordinates (outside a non-periodic box) go to 0.
        let c = ((u * self.inv_h) as usize).min(self.n - 1);
        (u, c)
    }

    /// Cells of the stencil around `c`, with the shift (m) to add to their coordinates.
    #[inline]
    fn stencil(&self, c: usize, out: &mut [(usize, f64); 3]) -> usize {
        if self.n == 1 {
            out[0] = (0, 0.0);
            return 1;
        }
        let mut k = 0;
        if c > 0 {
            out[k] = (c - 1, 0.0);
            k += 1;
        } else if self.periodic {
            out[k] = (self.n - 1, -self.len);
            k += 1;
        }
        out[k] = (c, 0.0);
        k += 1;
        if c + 1 < self.n {
            out[k] = (c + 1, 0.0);
            k += 1;
        } else if self.periodic {
            out[k] = (0, self.len);
            k += 1;
        }
        k
    }

    /// Like `stencil`, but as runs of contiguous cells `(first, last, shift)`.
    #[inline]
    fn runs(&self, c: usize, out: &mut [(usize, usize, f64); 2]) -> usize {
        let first = c.saturating_sub(1);
        let last = (c + 1).min(self.n - 1);
        out[0] = (first, last, 0.0);
        if self.periodic && self.n > 1 {
            if c == 0 {
                out[1] = (self.n - 1, self.n - 1, -self.len);
                return 2;
            }
            if c == self.n - 1 {
                out[1] = (0, 0, self.len);
                return 2;
            }
        }
        1
    }

    /// Separation along a brute-force axis reduced to its minimum image (|d| < len on entry).
    #[inline(always)]
    fn image(&self, d: f64) -> f64 {
        if !self.brute {
            d
        } else if d > self.half {
            d - self.len
        } else if d < -self.half {
            d + self.len
        } else {
            d
        }
    }
}

/// The cell grid of the last build; read-only while lists are gathered.
#[derive(Clone, Debug, Default)]
struct Grid {
    axes: [Axis; 3],
    /// `range + skin`, m.
    extra: f64,
    /// Per particle: relative (wrapped) coordinates and radius.
    wpos: Vec<[f64; 4]>,
    /// Per particle: linear cell index (x fastest).
    pcell: Vec<u32>,
    /// Per particle: its slot in cell order.
    slot: Vec<u32>,
    /// Per cell: first slot; `cell_start[ncell]` = N.
    cell_start: Vec<u32>,
    /// Per slot: coordinates and radius (cell order, contiguous per cell).
    cpos: Vec<[f64; 4]>,
    /// Per slot: particle index.
    cidx: Vec<u32>,
}

impl Grid {
    /// Appends the sorted neighbours of particle `i` to `out`.
    #[inline]
    fn gather(&self, i: usize, out: &mut Vec<u32>) {
        if self.axes.iter().any(|a| a.brute) {
            self.gather_impl::<true>(i, out);
        } else {
            self.gather_impl::<false>(i, out);
        }
    }

    /// `BRUTE`: some axis needs the explicit minimum image.
    #[inline(always)]
    fn gather_impl<const BRUTE: bool>(&self, i: usize, out: &mut Vec<u32>) {
        let start = out.len();
        let s = self.slot[i] as usize;
        let [xi, yi, zi, ri] = self.cpos[s];
        let [ax, ay, az] = &self.axes;
        let (nx, ny) = (ax.n, ay.n);
        let c = self.pcell[i] as usize;
        let (cx, cy, cz) = (c % nx, (c / nx) % ny, c / (nx * ny));
        let mut xs = [(0, 0, 0.0); 2];
        let mut ys = [(0, 0.0); 3];
        let mut zs = [(0, 0.0); 3];
        let nxr = ax.runs(cx, &mut xs);
        let nys = ay.stencil(cy, &mut ys);
        let nzs = az.stencil(cz, &mut zs);
        let extra = self.extra + ri;
        // Candidate runs (at most 2 × 3 × 3): slot range and the shifted centre of `i`.
        let mut runs = [(0usize, 0usize, [0.0f64; 3]); 18];
        let mut nruns = 0;
        let mut total = 0;
        for &(kz, shz) in &zs[..nzs] {
            for &(ky, shy) in &ys[..nys] {
                let row = (kz * ny + ky) * nx;
                for &(k0, k1, shx) in &xs[..nxr] {
                    let a = self.cell_start[row + k0] as usize;
                    let b = self.cell_start[row + k1 + 1] as usize;
                    runs[nruns] = (a, b, [xi - shx, yi - shy, zi - shz]);
                    nruns += 1;
                    total += b - a;
                }
            }
        }
        // Branch-free acceptance: every candidate is written at `k`, which advances only
        // for accepted ones (the accept test is unpredictable; this avoids mispredictions).
        out.resize(start + total, 0);
        let dst = &mut out[start..];
        let mut k = 0;
        for &(a, b, [xi, yi, zi]) in &runs[..nruns] {
            for (t, (p, &j)) in self.cpos[a..b].iter().zip(&self.cidx[a..b]).enumerate() {
                let (dx, dy, dz) = if BRUTE {
                    (
                        ax.image(p[0] - xi),
                        ay.image(p[1] - yi),
                        az.image(p[2] - zi),
                    )
                } else {
                    (p[0] - xi, p[1] - yi, p[2] - zi)
                };
                let cut = extra + p[3];
                let keep = (dx * dx + dy * dy + dz * dz < cut * cut) & (a + t != s);
                dst[k] = j;
                k += keep as usize;
            }
        }
        let k = start + k;
        out.truncate(k);
        out[start..].sort_unstable();
    }
}

/// Full (i lists j and j lists i) Verlet neighbour lists in CSR form, built from a cell grid.
#[derive(Clone, Debug)]
pub struct NeighborList {
    skin: f64,
    parallel_threshold: usize,
    builds: u64,
    /// CSR offsets, `len() + 1` entries once built.
    offsets: Vec<u32>,
    /// CSR neighbour indices.
    indices: Vec<u32>,
    /// Positions at the last build.
    reference: Vec<Vec3>,
    grid: Grid,
    /// Parallel build: neighbour count per particle.
    counts: Vec<u32>,
    /// Parallel build: neighbour indices per chunk of `CHUNK` particles.
    chunks: Vec<Vec<u32>>,
    /// Per particle: CSR position of its first neighbour with a larger index.
    upper_start: Vec<u32>,
    /// Half list: the pairs (i, j > i) numbered in CSR order; pair slots of particle i are
    /// `half_offsets[i]..half_offsets[i + 1]`.
    half_offsets: Vec<u32>,
    /// Per CSR entry (i, j): the pair slot of {i, j}.
    pair_slot: Vec<u32>,
    /// Scratch of the half-list build: per particle, the next lower entry to fill.
    fill: Vec<u32>,
    /// Set by [`Self::invalidate`]: the lists no longer match the particles.
    stale: bool,
    /// Changes at every build and invalidation (identifies the pair-slot layout).
    generation: u64,
    /// Per particle: whether it and every partner of its upper list were farther than
    /// [`Self::image_margin`] from each periodic face at the build ([`Self::plain_row`]).
    plain: Vec<bool>,
}

impl NeighborList {
    /// `skin` (m, > 0): extra distance beyond the interaction range.
    pub fn new(skin: f64) -> Result<Self> {
        let skin = Check::new("skin", "m", skin).positive()?;
        Ok(Self {
            skin,
            parallel_threshold: PARALLEL_THRESHOLD,
            builds: 0,
            offsets: vec![0],
            indices: Vec::new(),
            reference: Vec::new(),
            grid: Grid::default(),
            counts: Vec::new(),
            chunks: Vec::new(),
            upper_start: Vec::new(),
            half_offsets: vec![0],
            pair_slot: Vec::new(),
            fill: Vec::new(),
            stale: false,
            generation: 0,
            plain: Vec::new(),
        })
    }

    /// Forces the next [`Self::needs_rebuild`] to answer true (particles were inserted,
    /// deleted or reordered: the indices of the lists no longer match).
    pub fn invalidate(&mut self) {
        self.stale = true;
        self.generation += 1;
        self.reference.clear();
        self.offsets.clear();
        self.offsets.push(0);
        self.indices.clear();
        self.half_offsets.clear();
        self.half_offsets.push(0);
        self.upper_start.clear();
        self.pair_slot.clear();
        self.plain.clear();
    }

    /// Sets the particle count from which the build runs in parallel (default
    /// [`PARALLEL_THRESHOLD`]; 0 = always when the pool has > 1 thread, `usize::MAX` = never).
    pub fn set_parallel_threshold(&mut self, n: usize) {
        self.parallel_threshold = n;
    }

    /// The particle count from which the build runs in parallel.
    pub fn parallel_threshold(&self) -> usize {
        self.parallel_threshold
    }

    fn parallel(&self, n: usize) -> bool {
        n >= self.parallel_threshold && rayon::current_num_threads() > 1
    }

    /// Lists every pair with centre distance (minimum image) < r_i + r_j + range + skin.
    ///
    /// `range` (m, ≥ 0) is the largest interaction distance beyond contact (colloid
    /// cut-off, lubrication range). Radii (m) must be finite and ≥ 0, one per position.
    /// Errors: non-finite position (names the particle), a periodic box edge smaller than
    /// 2·(2·r_max + range) (the minimum image would be ambiguous; names the axis and sizes).
    /// Call it again whenever radii, `range` or the domain change.
    pub fn build(
        &mut self,
        domain: &Domain,
        positions: &[Vec3],
        radii: &[f64],
        range: f64,
    ) -> Result<()> {
        let range = Check::new("range", "m", range).non_negative()?;
        let n = positions.len();
        if radii.len() != n {
            return Err(Error::Invalid {
                parameter: "radii".into(),
                reason: format!("{} radii for {n} positions", radii.len()),
            });
        }
        if n >= u32::MAX as usize {
            return Err(Error::Invalid {
                parameter: "positions".into(),
                reason: format!("{n} particles: at most {} supported", u32::MAX - 1),
            });
        }
        let mut r_max = 0.0f64;
        for (i, (x, &r)) in positions.iter().zip(radii).enumerate() {
            if !(x[0].is_finite() && x[1].is_finite() && x[2].is_finite()) {
                return Err(Error::Invalid {
                    parameter: format!("position of particle {i}"),
                    reason: format!("not finite: ({:e}, {:e}, {:e}) m", x[0], x[1], x[2]),
                });
            }
            if !(r.is_finite() && r >= 0.0) {
                let name = format!("radius of particle {i}");
                return Err(Check::new(&name, "m", r).non_negative().unwrap_err());
            }
            r_max = r_max.max(r);
        }
        self.set_up_grid(domain, n, r_max, range)?;
        self.bin(domain, positions, radii);
        if self.parallel(n) {
            self.gather_parallel(n)?;
        } else {
            self.gather_serial(n)?;
        }
        self.build_half(n);
        self.mark_plain_rows(domain, positions, 2.0 * r_max + range);
        self.reference.clear();
        self.reference.extend_from_slice(positions);
        self.builds += 1;
        self.generation += 1;
        self.stale = false;
        Ok(())
    }

    /// Distance from the periodic faces (m) beyond which a particle can neither wrap nor
    /// have a partner across a face before the next build, for pairs interacting within
    /// `reach` (m): the list's cut-off reach + skin, plus the skin/2 each of the two may
    /// move before a rebuild.
    fn image_margin(&self, reach: f64) -> f64 {
        reach + 2.0 * self.skin
    }

    /// Marks the rows of the upper lists whose pairs are all between particles farther
    /// than [`Self::image_margin`] from every periodic face ([`Self::plain_row`]).
    fn mark_plain_rows(&mut self, domain: &Domain, positions: &[Vec3], reach: f64) {
        let margin = self.image_margin(reach);
        let interior = |x: &Vec3| {
            (0..3).all(|k| {
                !domain.periodic[k]
                    || (x[k] - domain.lo[k] > margin && domain.hi[k] - x[k] > margin)
            })
        };
        let mut plain = std::mem::take(&mut self.plain);
        plain.clear();
        plain.extend(positions.iter().map(interior));
        for i in 0..positions.len() {
            let row = plain[i] && self.upper_neighbors(i).iter().all(|&j| plain[j as usize]);
            // the partners' own flags (j > i) are still their positions' when read
            plain[i] = row;
        }
        self.plain = plain;
    }

    /// Whether the separations x_j − x_i of particle `i`'s upper list are their own
    /// minimum images until the next build: `i` and its partners were farther than the
    /// list's cut-off plus a skin from every periodic face at the build, so that none of
    /// them wraps and no pair reaches across a face (each moves less than skin/2 before
    /// [`Self::needs_rebuild`]), and a separation's components stay below the half box
    /// (the box is then wider than twice that margin). The pair loop skips the image of
    /// such a row; the image of any other separation is computed as usual.
    #[inline]
    pub fn plain_row(&self, i: usize) -> bool {
        self.plain.get(i).copied().unwrap_or(false)
    }

    /// Numbers the unordered pairs: the pairs (i, j > i) of each particle's (ascending)
    /// list, in CSR order, get consecutive slots, and every entry of the full list records
    /// the slot of its pair. Particle j's entries below j are the pairs (i < j, j) in
    /// ascending i, met in that order by the sweep over i: one pass, O(pairs).
    fn build_half(&mut self, n: usize) {
        self.upper_start.clear();
        self.half_offsets.clear();
        self.half_offsets.push(0);
        self.fill.clear();
        let mut slots = 0u32;
        for i in 0..n {
            let (a, b) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
            let lower = self.indices[a..b].partition_point(|&j| (j as usize) < i);
            self.upper_start.push((a + lower) as u32);
            self.fill.push(a as u32);
            slots += (b - a - lower) as u32;
            self.half_offsets.push(slots);
        }
        self.pair_slot.resize(self.indices.len(), 0);
        for i in 0..n {
            let (u, b) = (self.upper_start[i] as usize, self.offsets[i + 1] as usize);
            let first = self.half_offsets[i] as usize;
            for k in u..b {
                let s = (first + k - u) as u32;
                let j = self.indices[k] as usize;
                self.pair_slot[k] = s;
                self.pair_slot[self.fill[j] as usize] = s;
                self.fill[j] += 1;
            }
        }
        debug_assert!((0..n).all(|j| self.fill[j] == self.upper_start[j]));
    }

    /// Validates the box and chooses the cells.
    fn set_up_grid(&mut self, domain: &Domain, n: usize, r_max: f64, range: f64) -> Result<()> {
        const NAMES: [&str; 3] = ["x", "y", "z"];
        let lengths = domain.lengths();
        let reach = 2.0 * r_max + range;
        for k in 0..3 {
            let l = lengths[k];
            if !(l.is_finite() && l > 0.0) {
                return Err(Error::Invalid {
                    parameter: "domain".into(),
                    reason: format!("axis {}: edge {l:e} m, need finite and > 0", NAMES[k]),
                });
            }
            if domain.periodic[k] && l < 2.0 * reach {
                return Err(Error::Invalid {
                    parameter: "domain".into(),
                    reason: format!(
                        "periodic axis {} has edge {l:e} m, smaller than 2 × the largest \
                         interaction distance 2·r_max + range = 2 × {reach:e} m = {:e} m \
                         (r_max = {r_max:e} m, range = {range:e} m): the minimum image \
                         would be ambiguous",
                        NAMES[k],
                        2.0 * reach
                    ),
                });
            }
        }
        let cutoff = reach + self.skin;
        let max_cells = (2 * n + 27) as f64;
        let mut h = cutoff * (1.0 + CELL_MARGIN);
        let axes = loop {
            let mut axes = [Axis::default(); 3];
            for (k, a) in axes.iter_mut().enumerate() {
                let l = lengths[k];
                let periodic = domain.periodic[k];
                let mut cells = (l / h).floor().clamp(1.0, (1u32 << 20) as f64) as usize;
                let brute = periodic && cells < 3;
                if brute {
                    cells = 1;
                }
                *a = Axis {
                    n: cells,
                    inv_h: cells as f64 / l,
                    len: l,
                    half: 0.5 * l,
                    periodic,
                    brute,
                };
            }
            let total = axes.iter().map(|a| a.n as f64).product::<f64>();
            if total <= max_cells {
                break axes;
            }
            h *= 1.25;
        };
        let grid = &mut self.grid;
        grid.axes = axes;
        grid.extra = range + self.skin;
        Ok(())
    }

    /// Bins the particles into cells (counting sort, stable by particle index).
    fn bin(&mut self, domain: &Domain, positions: &[Vec3], radii: &[f64]) {
        let n = positions.len();
        let parallel = self.parallel(n);
        let g = &mut self.grid;
        let axes = g.axes;
        let (nx, ny, nz) = (axes[0].n, axes[1].n, axes[2].n);
        let lo = domain.lo;
        let locate = |(x, &r): (&Vec3, &f64), (w, c): (&mut [f64; 4], &mut u32)| {
            let (u0, c0) = axes[0].locate(x[0], lo[0]);
            let (u1, c1) = axes[1].locate(x[1], lo[1]);
            let (u2, c2) = axes[2].locate(x[2], lo[2]);
            *w = [u0, u1, u2, r];
            *c = ((c2 * ny + c1) * nx + c0) as u32;
        };
        g.wpos.resize(n, [0.0; 4]);
        g.pcell.resize(n, 0);
        if parallel {
            positions
                .par_iter()
                .zip(radii)
                .zip(g.wpos.par_iter_mut().zip(g.pcell.par_iter_mut()))
                .with_min_len(CHUNK)
                .for_each(|(a, b)| locate(a, b));
        } else {
            positions
                .iter()
                .zip(radii)
                .zip(g.wpos.iter_mut().zip(g.pcell.iter_mut()))
                .for_each(|(a, b)| locate(a, b));
        }
        let ncell = nx * ny * nz;
        g.cell_start.clear();
        g.cell_start.resize(ncell + 1, 0);
        for &c in &g.pcell {
            g.cell_start[c as usize] += 1;
        }
        let mut sum = 0u32;
        for s in &mut g.cell_start[..ncell] {
            sum += *s;
            *s = sum;
        }
        g.cell_start[ncell] = n as u32;
        g.slot.resize(n, 0);
        g.cpos.resize(n, [0.0; 4]);
        g.cidx.resize(n, 0);
        for i in (0..n).rev() {
            let c = g.pcell[i] as usize;
            g.cell_start[c] -= 1;
            let s = g.cell_start[c] as usize;
            g.slot[i] = s as u32;
            g.cidx[s] = i as u32;
            g.cpos[s] = g.wpos[i];
        }
    }

    fn too_many_pairs(total: usize) -> Error {
        Error::Invalid {
            parameter: "neighbour list".into(),
            reason: format!(
                "{total} entries exceed the u32 index range; use a smaller range or skin"
            ),
        }
    }

    fn gather_serial(&mut self, n: usize) -> Result<()> {
        self.offsets.clear();
        self.offsets.push(0);
        self.indices.clear();
        for i in 0..n {
            self.grid.gather(i, &mut self.indices);
            let total = self.indices.len();
            if total > u32::MAX as usize {
                return Err(Self::too_many_pairs(total));
            }
            self.offsets.push(total as u32);
        }
        Ok(())
    }

    fn gather_parallel(&mut self, n: usize) -> Result<()> {
        let nchunks = n.div_ceil(CHUNK);
        if self.chunks.len() < nchunks {
            self.chunks.resize_with(nchunks, Vec::new);
        }
        self.counts.resize(n, 0);
        let grid = &self.grid;
        self.chunks[..nchunks]
            .par_iter_mut()
            .zip(self.counts.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(k, (buf, counts))| {
                buf.clear();
                for (m, count) in counts.iter_mut().enumerate() {
                    let before = buf.len();
                    grid.gather(k * CHUNK + m, buf);
                    *count = (buf.len() - before) as u32;
                }
            });
        let total: usize = self.chunks[..nchunks].iter().map(Vec::len).sum();
        if total > u32::MAX as usize {
            return Err(Self::too_many_pairs(total));
        }
        self.offsets.clear();
        self.offsets.push(0);
        let mut sum = 0u32;
        for &c in &self.counts[..n] {
            sum += c;
            self.offsets.push(sum);
        }
        self.indices.clear();
        for buf in &self.chunks[..nchunks] {
            self.indices.extend_from_slice(buf);
        }
        Ok(())
    }

    /// True once any particle moved more than skin/2 (minimum image) since the last build,
    /// or the particle count changed, or [`Self::invalidate`] was called (or nothing was built
    /// yet, or a position is not finite).
    pub fn needs_rebuild(&self, domain: &Domain, positions: &[Vec3]) -> bool {
        if self.builds == 0 || self.stale || positions.len() != self.reference.len() {
            return true;
        }
        let lim2 = 0.25 * self.skin * self.skin;
        let moved = |(x, x0): (&Vec3, &Vec3)| {
            let d = x - x0;
            // The raw difference is one image: when it is short the minimum image is too.
            // (NaN fails `<=` and falls through to `true`.)
            !(d.norm_squared() <= lim2 || domain.minimum_image(d).norm_squared() <= lim2)
        };
        if positions.len() >= REBUILD_CHECK_PARALLEL_THRESHOLD && rayon::current_num_threads() > 1 {
            positions
                .par_iter()
                .zip(&self.reference)
                .with_min_len(4096)
                .any(moved)
        } else {
            positions.iter().zip(&self.reference).any(moved)
        }
    }

    /// Neighbours of particle `i`, ascending.
    #[inline]
    pub fn neighbors(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Neighbours of particle `i` with a larger index (ascending): its pairs of the half
    /// list, in pair slots `half_offsets()[i]..half_offsets()[i + 1]`.
    #[inline]
    pub fn upper_neighbors(&self, i: usize) -> &[u32] {
        &self.indices[self.upper_start[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Neighbours of particle `i` with a smaller index (ascending) and the pair slot of
    /// each, as (index, slot) slices of equal length.
    #[inline]
    pub fn lower_neighbors(&self, i: usize) -> (&[u32], &[u32]) {
        let (a, u) = (self.offsets[i] as usize, self.upper_start[i] as usize);
        (&self.indices[a..u], &self.pair_slot[a..u])
    }

    /// Half-list offsets: pair slots of particle i (its pairs with larger indices) are
    /// `half_offsets()[i]..half_offsets()[i + 1]`; the last entry is the number of pairs.
    pub fn half_offsets(&self) -> &[u32] {
        &self.half_offsets
    }

    /// CSR offsets: the neighbours of `i` are `indices()[offsets()[i]..offsets()[i + 1]]`.
    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// CSR neighbour indices (see [`Self::offsets`]).
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Number of particles of the last build.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// No particles in the last build (or never built).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Unordered pairs listed.
    pub fn pair_count(&self) -> usize {
        self.indices.len() / 2
    }

    /// The skin, m.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Identifies the current lists (and so the pair-slot layout of the half list): it
    /// changes at every build and [`Self::invalidate`].
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Number of builds so far.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Cells per axis of the last build (1 on a periodic axis searched by brute force).
    pub fn cells(&self) -> [usize; 3] {
        self.grid.axes.map(|a| a.n)
    }

    /// Cell edges (m) of the last build; a natural `cell` for [`morton_order`].
    /// Zero before the first build.
    pub fn cell_size(&self) -> Vec3 {
        Vec3::from(
            self.grid
                .axes
                .map(|a| if a.n == 0 { 0.0 } else { a.len / a.n as f64 }),
        )
    }
}

/// Spreads the low 21 bits of `v` to every third bit.
#[inline]
fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// A permutation ordering particles along a Morton (Z-order) curve of their cells (edge
/// `cell`, m; ties by index), for memory locality. `order[k]` is the old index of the
/// particle that goes to place k (apply it with [`apply_permutation`]); rebuild the
/// neighbour list afterwards. Periodic coordinates are wrapped, others clamped to the box.
/// At most 2²¹ cells per axis; a non-positive or non-finite `cell` means the finest grid.
pub fn morton_order(domain: &Domain, positions: &[Vec3], cell: f64) -> Vec<u32> {
    let mut keys = Vec::new();
    let mut order = Vec::new();
    morton_order_into(domain, positions, cell, &mut keys, &mut order);
    order
}

/// [`morton_order`] into caller buffers (`keys` is scratch): no allocation once grown.
pub fn morton_order_into(
    domain: &Domain,
    positions: &[Vec3],
    cell: f64,
    keys: &mut Vec<(u64, u32)>,
    order: &mut Vec<u32>,
) {
    const MAX: usize = 1 << 21;
    let lengths = domain.lengths();
    let axes: [Axis; 3] = std::array::from_fn(|k| {
        let l = lengths[k];
        let n = if cell.is_finite() && cell > 0.0 && l.is_finite() && l > 0.0 {
            ((l / cell).floor() as usize).clamp(1, MAX)
        } else {
            MAX
        };
        Axis {
            n,
            inv_h: n as f64 / l,
            len: l,
            half: 0.5 * l,
            periodic: domain.periodic[k] && l.is_finite() && l > 0.0,
            brute: false,
        }
    });
    let lo = domain.lo;
    let key = |(i, x): (usize, &Vec3)| {
        let c: [usize; 3] = std::array::from_fn(|k| axes[k].locate(x[k], lo[k]).1);
        let code = spread3(c[0] as u64) | (spread3(c[1] as u64) << 1) | (spread3(c[2] as u64) << 2);
        (code, i as u32)
    };
    keys.clear();
    order.clear();
    if positions.len() >= PARALLEL_THRESHOLD && rayon::current_num_threads() > 1 {
        keys.par_extend(positions.par_iter().enumerate().map(key));
        keys.par_sort_unstable();
    } else {
        keys.extend(positions.iter().enumerate().map(key));
        keys.sort_unstable();
    }
    order.extend(keys.iter().map(|&(_, i)| i));
}

/// Reorders `data` so that `data_new[k] = data_old[order[k]]`; `scratch` is swapped in
/// (no allocation once grown). Panics if `order` has an index out of range.
pub fn apply_permutation<T: Copy>(order: &[u32], data: &mut Vec<T>, scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&k| data[k as usize]));
    std::mem::swap(data, scratch);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    /// xorshift64* in [0, 1).
    struct Rng(u64);
    impl Rng {
        fn new(seed: u64) -> Self {
            Self(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
        }
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.next()
        }
        fn below(&mut self, n: usize) -> usize {
            ((self.next() * n as f64) as usize).min(n - 1)
        }
    }

    fn combos() -> impl Iterator<Item = [bool; 3]> {
        (0..8).map(|m| [m & 1 != 0, m & 2 != 0, m & 4 != 0])
    }

    /// Random polydisperse configuration; some particles sit on or just inside the faces,
    /// some are given as periodic images (shifted by whole box lengths), some lie slightly
    /// outside the box on non-periodic axes.
    fn config(rng: &mut Rng, d: &Domain, n: usize, r0: f64) -> (Vec<Vec3>, Vec<f64>) {
        let l = d.lengths();
        let mut x = Vec::with_capacity(n);
        let mut r = Vec::with_capacity(n);
        for _ in 0..n {
            let mut p = Vec3::zeros();
            for k in 0..3 {
                let u = match rng.below(10) {
                    0 => rng.range(0.0, 1e-3 * r0),
                    1 => l[k] - rng.range(0.0, 1e-3 * r0),
                    2 => 0.0,
                    _ => rng.range(0.0, l[k]),
                };
                p[k] = d.lo[k] + u;
                if d.periodic[k] && rng.below(5) == 0 {
                    p[k] += l[k] * (rng.below(5) as f64 - 2.0);
                } else if !d.periodic[k] && rng.below(20) == 0 {
                    p[k] += if u < 0.5 * l[k] { -0.3 * r0 } else { 0.3 * r0 };
                }
            }
            x.push(p);
            r.push(r0 * rng.range(0.5, 1.5));
        }
        (x, r)
    }

    fn brute(d: &Domain, x: &[Vec3], r: &[f64], extra: f64) -> Vec<Vec<u32>> {
        (0..x.len())
            .map(|i| {
                (0..x.len())
                    .filter(|&j| {
                        let cut = r[i] + r[j] + extra;
                        j != i && d.minimum_image(x[j] - x[i]).norm_squared() < cut * cut
                    })
                    .map(|j| j as u32)
                    .collect()
            })
            .collect()
    }

    fn check_invariants(nl: &NeighborList, n: usize) {
        assert_eq!(nl.len(), n);
        assert_eq!(nl.offsets.len(), n + 1);
        assert_eq!(*nl.offsets.last().unwrap() as usize, nl.indices.len());
        for i in 0..n {
            let l = nl.neighbors(i);
            assert!(
                l.windows(2).all(|w| w[0] < w[1]),
                "list {i} not strictly ascending: {l:?}"
            );
            for &j in l {
                assert_ne!(j as usize, i);
                assert!(
                    nl.neighbors(j as usize).binary_search(&(i as u32)).is_ok(),
                    "{j} in list({i}) but not {i} in list({j})"
                );
            }
        }
        assert_eq!(nl.indices.len() % 2, 0);
        // the half list: every unordered pair once, in the slots of its lower index, and
        // every lower entry pointing at the slot of its pair
        let half = nl.half_offsets();
        assert_eq!(half.len(), n + 1);
        assert_eq!(half[n] as usize, nl.pair_count());
        for i in 0..n {
            let upper: Vec<u32> = nl
                .neighbors(i)
                .iter()
                .copied()
                .filter(|&j| j as usize > i)
                .collect();
            assert_eq!(nl.upper_neighbors(i), &upper[..], "upper list of {i}");
            assert_eq!((half[i + 1] - half[i]) as usize, upper.len());
            let (lower, slots) = nl.lower_neighbors(i);
            assert_eq!(lower.len() + upper.len(), nl.neighbors(i).len());
            for (&j, &s) in lower.iter().zip(slots) {
                let j = j as usize;
                assert!(j < i);
                assert!(half[j] <= s && s < half[j + 1], "slot {s} of ({j}, {i})");
                assert_eq!(nl.upper_neighbors(j)[(s - half[j]) as usize] as usize, i);
            }
        }
    }

    fn assert_matches_brute(nl: &NeighborList, d: &Domain, x: &[Vec3], r: &[f64], extra: f64) {
        let b = brute(d, x, r, extra);
        for (i, bi) in b.iter().enumerate() {
            assert_eq!(
                nl.neighbors(i),
                &bi[..],
                "particle {i}, periodic {:?}",
                d.periodic
            );
        }
        assert_eq!(nl.pair_count(), b.iter().map(Vec::len).sum::<usize>() / 2);
        check_invariants(nl, x.len());
    }

    #[test]
    fn matches_brute_force_all_periodicities() {
        let (range, skin, r0) = (0.3, 0.2, 0.5);
        let mut rng = Rng::new(1);
        for per in combos() {
            let d =
                Domain::new(Vec3::new(-3.0, 1.0, 0.5), Vec3::new(17.0, 16.0, 25.5), per).unwrap();
            for n in [1, 2, 500, 5000] {
                let (x, r) = config(&mut rng, &d, n, r0);
                let mut nl = NeighborList::new(skin).unwrap();
                nl.build(&d, &x, &r, range).unwrap();
                if n >= 500 {
                    assert!(nl.cells().iter().all(|&c| c >= 3), "{:?}", nl.cells());
                }
                assert_matches_brute(&nl, &d, &x, &r, range + skin);
                if n == 500 {
                    // Monodisperse: every pair's cut-off equals the cell-size bound, the
                    // configuration most sensitive to too-small cells.
                    let r = vec![r0; n];
                    nl.build(&d, &x, &r, range).unwrap();
                    assert_matches_brute(&nl, &d, &x, &r, range + skin);
                }
                if n == 5000 {
                    assert!(
                        nl.pair_count() > 5000,
                        "too few pairs to be a test: {}",
                        nl.pair_count()
                    );
                }
            }
        }
    }

    #[test]
    fn two_particles_through_periodic_faces() {
        let d = Domain::new(
            Vec3::zeros(),
            Vec3::new(10.0, 10.0, 10.0),
            [true, false, true],
        )
        .unwrap();
        let mut nl = NeighborList::new(0.1).unwrap();
        // Across the x face (and given as an image 2 boxes away), distance 0.9 < 1 + 0.1.
        let x = [Vec3::new(0.2, 5.0, 5.0), Vec3::new(9.3 + 20.0, 5.0, 5.0)];
        nl.build(&d, &x, &[0.5, 0.5], 0.0).unwrap();
        assert_eq!(nl.neighbors(0), &[1]);
        assert_eq!(nl.neighbors(1), &[0]);
        // Across y (not periodic): no pair.
        let x = [Vec3::new(5.0, 0.2, 5.0), Vec3::new(5.0, 9.7, 5.0)];
        nl.build(&d, &x, &[0.5, 0.5], 0.0).unwrap();
        assert_eq!(nl.pair_count(), 0);
        // Just beyond the cut-off: no pair; just inside: pair.
        for (gap, expect) in [(1.1 + 1e-9, 0), (1.1 - 1e-9, 1)] {
            let x = [
                Vec3::new(0.05, 5.0, 5.0),
                Vec3::new(0.05 - gap + 10.0, 5.0, 5.0),
            ];
            nl.build(&d, &x, &[0.5, 0.5], 0.0).unwrap();
            assert_eq!(nl.pair_count(), expect, "gap {gap}");
        }
    }

    #[test]
    fn pairs_just_inside_the_cutoff_found_at_every_offset() {
        // Pairs aligned with an axis at 0.99999 × cut-off, slid across the whole box: any
        // cell edge below the cut-off puts some of them two cells apart. Edges just below
        // whole multiples of the cut-off (13.97, 9.93, 16.93) make rounding errors count.
        let (range, skin, a) = (0.3, 0.2, 0.5);
        let cut = 2.0 * a + range + skin;
        for per in combos() {
            let d = Domain::new(Vec3::zeros(), Vec3::new(20.95, 14.9, 25.4), per).unwrap();
            for k in 0..3 {
                let steps = 1000;
                let mut x = Vec::new();
                for s in 0..steps {
                    let mut p =
                        Vec3::new(0.37, 0.41, 0.43) + Vec3::new(1.0, 1.3, 0.7) * (s % 7) as f64;
                    p[k] = d.lengths()[k] * s as f64 / steps as f64;
                    let mut q = p;
                    q[k] += 0.99999 * cut;
                    x.push(p);
                    x.push(q);
                }
                let r = vec![a; x.len()];
                let mut nl = NeighborList::new(skin).unwrap();
                nl.build(&d, &x, &r, range).unwrap();
                for s in 0..steps {
                    let q_inside = per[k] || x[2 * s + 1][k] <= d.hi[k] + 0.3;
                    if q_inside {
                        assert!(
                            nl.neighbors(2 * s).contains(&(2 * s as u32 + 1)),
                            "axis {k}, offset {s}, periodic {per:?}, cells {:?}",
                            nl.cells()
                        );
                    }
                }
                assert_matches_brute(&nl, &d, &x, &r, range + skin);
            }
        }
    }

    #[test]
    fn small_periodic_boxes_with_one_to_three_cells() {
        // reach = 2·r_max + range = 1.5 + 0.3 = 1.8 (box ≥ 3.6); cut-off 2.0.
        let (range, skin, r0) = (0.3, 0.2, 0.5);
        let mut rng = Rng::new(7);
        let mut seen = [false; 4];
        for per in combos() {
            for &(lx, ly, lz) in &[
                (3.61, 3.7, 3.65),
                (4.5, 6.3, 3.9),
                (6.1, 4.1, 9.0),
                (3.7, 8.5, 6.05),
                (20.0, 3.8, 4.9),
            ] {
                let d = Domain::new(
                    Vec3::new(1.0, -2.0, 0.0),
                    Vec3::new(1.0 + lx, -2.0 + ly, lz),
                    per,
                )
                .unwrap();
                for n in [1, 2, 3, 40, 150] {
                    let (x, mut r) = config(&mut rng, &d, n, r0);
                    r[0] = 1.5 * r0; // r_max pinned so the box stays admissible
                    let mut nl = NeighborList::new(skin).unwrap();
                    nl.build(&d, &x, &r, range).unwrap();
                    for c in nl.cells() {
                        seen[c.min(3)] = true;
                    }
                    assert_matches_brute(&nl, &d, &x, &r, range + skin);
                }
            }
        }
        assert!(
            seen[1] && seen[2] && seen[3],
            "cell counts covered: {seen:?}"
        );
    }

    #[test]
    fn dense_tiny_box_every_image_once() {
        // Fully periodic box of edge exactly 2·reach: every particle near every other.
        let d = Domain::new(Vec3::zeros(), Vec3::new(2.0, 2.0, 2.0), [true; 3]).unwrap();
        let mut rng = Rng::new(3);
        let (x, _) = config(&mut rng, &d, 60, 0.5);
        let r = vec![0.5; 60];
        let mut nl = NeighborList::new(0.5).unwrap();
        nl.build(&d, &x, &r, 0.0).unwrap();
        assert_eq!(nl.cells(), [1, 1, 1]);
        assert_matches_brute(&nl, &d, &x, &r, 0.5);
    }

    #[test]
    fn invalidate_forces_a_rebuild_and_a_new_generation() {
        let d = Domain::new(Vec3::zeros(), Vec3::new(10.0, 10.0, 10.0), [true; 3]).unwrap();
        let x = vec![Vec3::new(1.0, 1.0, 1.0), Vec3::new(2.0, 1.0, 1.0)];
        let r = vec![0.5, 0.5];
        let mut nl = NeighborList::new(0.1).unwrap();
        nl.build(&d, &x, &r, 0.0).unwrap();
        let g = nl.generation();
        assert!(!nl.needs_rebuild(&d, &x));
        nl.invalidate();
        assert!(nl.needs_rebuild(&d, &x));
        assert_ne!(nl.generation(), g);
        nl.build(&d, &x, &r, 0.0).unwrap();
        assert!(!nl.needs_rebuild(&d, &x));
        assert_eq!(nl.upper_neighbors(0), &[1]);
        assert_eq!(nl.lower_neighbors(1), (&[0u32][..], &[0u32][..]));
    }

    #[test]
    fn errors_name_particle_and_axis() {
        let d = Domain::new(
            Vec3::zeros(),
            Vec3::new(10.0, 3.0, 10.0),
            [true, true, false],
        )
        .unwrap();
        let mut nl = NeighborList::new(0.1).unwrap();
        let mut x = vec![Vec3::new(1.0, 1.0, 1.0); 10];
        let r = vec![0.5; 10];
        x[7][2] = f64::NAN;
        let msg = nl.build(&d, &x, &r, 0.0).unwrap_err().to_string();
        assert!(msg.contains("particle 7"), "{msg}");
        x[7][2] = 1.0;
        nl.build(&d, &x, &r, 0.0).unwrap();
        // reach = 1 + 0.6 = 1.6: y edge 3 < 3.2.
        let msg = nl.build(&d, &x, &r, 0.6).unwrap_err().to_string();
        assert!(msg.contains("axis y"), "{msg}");
        assert!(msg.contains("3e0") && msg.contains("3.2e0"), "{msg}");
        // The same on a non-periodic axis is fine.
        let d2 = Domain {
            periodic: [true, false, false],
            ..d
        };
        nl.build(&d2, &x, &r, 0.6).unwrap();
        assert!(NeighborList::new(0.0).is_err());
        assert!(NeighborList::new(f64::NAN).is_err());
        assert!(nl.build(&d, &x, &r, -1.0).is_err());
        assert!(nl.build(&d, &x, &r[..9], 0.0).is_err());
        let mut r2 = r.clone();
        r2[4] = -0.1;
        let msg = nl.build(&d2, &x, &r2, 0.0).unwrap_err().to_string();
        assert!(msg.contains("particle 4"), "{msg}");
    }

    #[test]
    fn needs_rebuild_tracks_skin_half_with_minimum_image() {
        let d = Domain::new(
            Vec3::zeros(),
            Vec3::new(10.0, 10.0, 10.0),
            [true, true, false],
        )
        .unwrap();
        let skin = 0.2;
        let mut nl = NeighborList::new(skin).unwrap();
        let mut x = vec![
            Vec3::new(5.0, 5.0, 5.0),
            Vec3::new(9.99, 3.0, 3.0),
            Vec3::new(1.0, 0.01, 3.0),
        ];
        let r = vec![0.5; 3];
        assert!(nl.needs_rebuild(&d, &x), "never built");
        nl.build(&d, &x, &r, 0.1).unwrap();
        assert_eq!(nl.builds(), 1);
        assert!(!nl.needs_rebuild(&d, &x));
        // Small moves, one across the x face with wrapping (raw difference ≈ L).
        x[0] += Vec3::new(0.04, -0.05, 0.03);
        x[1][0] += 0.4 * skin;
        d.wrap(&mut x[1]);
        assert!(x[1][0] < 1.0);
        assert!(!nl.needs_rebuild(&d, &x));
        // Beyond skin/2 across the y face.
        x[2][1] -= 0.51 * skin;
        d.wrap(&mut x[2]);
        assert!(x[2][1] > 9.0);
        assert!(nl.needs_rebuild(&d, &x));
        // Particle count changed.
        nl.build(&d, &x, &r, 0.1).unwrap();
        assert!(!nl.needs_rebuild(&d, &x));
        assert!(nl.needs_rebuild(&d, &x[..2]));
        // Along the non-periodic z a move of L is a move of L.
        let mut y = x.clone();
        y[0][2] += 10.0;
        assert!(nl.needs_rebuild(&d, &y));
        y[0][2] = f64::NAN;
        assert!(nl.needs_rebuild(&d, &y));
        assert_eq!(nl.builds(), 2);
    }

    fn random_box(
        n: usize,
        phi: f64,
        a: f64,
        per: [bool; 3],
        seed: u64,
    ) -> (Domain, Vec<Vec3>, Vec<f64>) {
        let l = (n as f64 * 4.0 / 3.0 * std::f64::consts::PI * a.powi(3) / phi).cbrt();
        let d = Domain::new(Vec3::zeros(), Vec3::new(l, l, l), per).unwrap();
        let mut rng = Rng::new(seed);
        let x = (0..n)
            .map(|_| Vec3::new(rng.range(0.0, l), rng.range(0.0, l), rng.range(0.0, l)))
            .collect();
        (d, x, vec![a; n])
    }

    #[test]
    fn serial_and_parallel_builds_identical() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| {
            for (k, per) in combos().enumerate() {
                let mut rng = Rng::new(11 + k as u64);
                let d = Domain::new(Vec3::zeros(), Vec3::new(20.0, 14.0, 30.0), per).unwrap();
                let (x, r) = config(&mut rng, &d, 3000, 0.5);
                let mut a = NeighborList::new(0.2).unwrap();
                let mut b = NeighborList::new(0.2).unwrap();
                a.set_parallel_threshold(usize::MAX);
                b.set_parallel_threshold(0);
                a.build(&d, &x, &r, 0.3).unwrap();
                b.build(&d, &x, &r, 0.3).unwrap();
                assert!(
                    b.chunks.iter().filter(|c| !c.is_empty()).count() > 1,
                    "parallel path not taken"
                );
                assert_eq!(a.offsets, b.offsets);
                assert_eq!(a.indices, b.indices);
                assert!(a.pair_count() > 0);
            }
        });
    }

    #[test]
    fn buffers_are_reused() {
        let (d, mut x, r) = random_box(4000, 0.3, 1.0, [true; 3], 5);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        for threshold in [usize::MAX, 0] {
            let mut nl = NeighborList::new(0.2).unwrap();
            nl.set_parallel_threshold(threshold);
            pool.install(|| nl.build(&d, &x, &r, 0.2)).unwrap();
            let mut rng = Rng::new(9);
            for p in &mut x {
                *p += Vec3::new(
                    rng.range(-0.05, 0.05),
                    rng.range(-0.05, 0.05),
                    rng.range(-0.05, 0.05),
                );
            }
            pool.install(|| nl.build(&d, &x, &r, 0.2)).unwrap(); // capacities settle
            let ptrs = |nl: &NeighborList| {
                (
                    nl.indices.as_ptr(),
                    nl.offsets.as_ptr(),
                    nl.grid.cpos.as_ptr(),
                    nl.grid.cell_start.as_ptr(),
                    nl.reference.as_ptr(),
                    nl.chunks.as_ptr(),
                    nl.chunks.iter().map(|c| c.as_ptr()).collect::<Vec<_>>(),
                )
            };
            let before = ptrs(&nl);
            let cap = nl.indices.capacity();
            assert_eq!(nl.chunks.is_empty(), threshold == usize::MAX);
            for _ in 0..3 {
                pool.install(|| nl.build(&d, &x, &r, 0.2)).unwrap();
                assert_eq!(ptrs(&nl), before);
                assert_eq!(nl.indices.capacity(), cap);
            }
        }
    }

    /// Mean and median of |i - j| over all listed neighbours.
    fn index_distance(nl: &NeighborList) -> (f64, f64) {
        let mut d: Vec<f64> = (0..nl.len())
            .flat_map(|i| {
                nl.neighbors(i)
                    .iter()
                    .map(move |&j| (i as f64 - j as f64).abs())
            })
            .collect();
        d.sort_by(f64::total_cmp);
        (d.iter().sum::<f64>() / d.len() as f64, d[d.len() / 2])
    }

    #[test]
    fn morton_order_is_a_permutation_and_improves_locality() {
        let n = 5000;
        let (d, x, _) = random_box(n, 0.3, 1.0, [true, false, true], 21);
        let mut rng = Rng::new(4);
        let r: Vec<f64> = (0..n).map(|_| rng.range(0.7, 1.3)).collect();
        let mut nl = NeighborList::new(0.2).unwrap();
        nl.build(&d, &x, &r, 0.2).unwrap();
        let (random, random_median) = index_distance(&nl);
        let order = morton_order(&d, &x, nl.cell_size().min());
        let mut seen = vec![false; n];
        for &k in &order {
            assert!(!seen[k as usize]);
            seen[k as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
        let (mut xs, mut rs) = (x.clone(), r.clone());
        apply_permutation(&order, &mut xs, &mut Vec::new());
        apply_permutation(&order, &mut rs, &mut Vec::new());
        let pairs = nl.pair_count();
        nl.build(&d, &xs, &rs, 0.2).unwrap();
        assert_eq!(nl.pair_count(), pairs);
        let (sorted, sorted_median) = index_distance(&nl);
        println!(
            "|i - j|: random order mean {random:.0} median {random_median:.0}; Morton mean {sorted:.0} median {sorted_median:.0}"
        );
        assert!(
            sorted < 0.2 * random,
            "mean |i - j|: random order {random}, Morton {sorted}"
        );
        assert!(
            sorted_median < 0.02 * random_median,
            "median |i - j|: random order {random_median}, Morton {sorted_median}"
        );
        // The buffered variant agrees, and ordering an ordered set is the identity.
        let (mut keys, mut o2) = (Vec::new(), Vec::new());
        morton_order_into(&d, &x, nl.cell_size().min(), &mut keys, &mut o2);
        assert_eq!(o2, order);
        let again = morton_order(&d, &xs, nl.cell_size().min());
        assert!(again.iter().enumerate().all(|(k, &o)| o as usize == k));
        // Degenerate inputs do not panic.
        assert_eq!(morton_order(&d, &x[..1], 0.0), vec![0]);
        assert!(morton_order(&d, &[], 1.0).is_empty());
    }

    #[test]
    fn spread3_interleaves() {
        assert_eq!(spread3(0b111), 0b1001001);
        assert_eq!(spread3(0x1f_ffff), 0x1249_2492_4924_9249);
        let code = |x: u64, y: u64, z: u64| spread3(x) | (spread3(y) << 1) | (spread3(z) << 2);
        assert_eq!(code(1, 0, 0), 1);
        assert_eq!(code(0, 1, 0), 2);
        assert_eq!(code(0, 0, 1), 4);
        assert_eq!(code(2, 0, 0), 8);
    }

    /// Fastest of many single builds (the machine may be shared: the minimum filters out
    /// preemption), s.
    fn time_build(nl: &mut NeighborList, d: &Domain, x: &[Vec3], r: &[f64], range: f64) -> f64 {
        nl.build(d, x, r, range).unwrap();
        let reps = (20_000_000 / x.len()).clamp(20, 20_000);
        let mut best = f64::INFINITY;
        for _ in 0..reps {
            let t = Instant::now();
            nl.build(d, x, r, range).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
        }
        best
    }

    fn sorted_box(n: usize, seed: u64) -> (Domain, Vec<Vec3>, Vec<f64>, f64, f64) {
        let a = 1e-6;
        let (range, skin) = (0.25 * a, 0.1 * a);
        let (d, mut x, mut r) = random_box(n, 0.3, a, [true; 3], seed);
        let order = morton_order(&d, &x, 2.0 * a + range + skin);
        apply_permutation(&order, &mut x, &mut Vec::new());
        apply_permutation(&order, &mut r, &mut Vec::new());
        (d, x, r, range, skin)
    }

    /// Build time per particle, 10k and 100k particles, φ = 0.3, 1 and 2 threads.
    #[test]
    #[ignore = "timing report"]
    fn neighbor_build_timing() {
        for n in [10_000, 100_000] {
            let (d, x, r, range, skin) = sorted_box(n, 1);
            let (_, xr, rr) = random_box(n, 0.3, 1e-6, [true; 3], 1);
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                pool.install(|| {
                    let mut nl = NeighborList::new(skin).unwrap();
                    let t = time_build(&mut nl, &d, &x, &r, range);
                    let tr = time_build(&mut nl, &d, &xr, &rr, range);
                    let t0 = Instant::now();
                    let reps = 200;
                    for _ in 0..reps {
                        assert!(!nl.needs_rebuild(&d, &xr));
                    }
                    let tc = t0.elapsed().as_secs_f64() / reps as f64;
                    println!(
                        "N = {n:6}, {threads} thread(s): build {:6.1} ns/particle (Morton order), \
                         {:6.1} ns/particle (random order); {:.1} neighbours/particle, cells {:?}; \
                         needs_rebuild {:.2} ns/particle",
                        t / n as f64 * 1e9,
                        tr / n as f64 * 1e9,
                        2.0 * nl.pair_count() as f64 / n as f64,
                        nl.cells(),
                        tc / n as f64 * 1e9
                    );
                });
            }
        }
    }

    /// Serial vs 2-thread build times around the threshold.
    #[test]
    #[ignore = "timing report"]
    fn neighbor_parallel_threshold() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        pool.install(|| {
            for n in [250, 500, 750, 1000, 1500, 2000, 3000, 4000, 8000] {
                let (d, x, r, range, skin) = sorted_box(n, 2);
                let mut nl = NeighborList::new(skin).unwrap();
                nl.set_parallel_threshold(usize::MAX);
                let ts = time_build(&mut nl, &d, &x, &r, range);
                nl.set_parallel_threshold(0);
                let tp = time_build(&mut nl, &d, &x, &r, range);
                println!(
                    "N = {n:5}: serial {:8.1} µs, 2 threads {:8.1} µs, speed-up {:.2}",
                    ts * 1e6,
                    tp * 1e6,
                    ts / tp
                );
            }
            for n in [4096, 16384, 32768, 65536, 262144] {
                let (d, x, r, _, skin) = sorted_box(n, 3);
                let mut nl = NeighborList::new(skin).unwrap();
                nl.build(&d, &x, &r, 0.0).unwrap();
                let reps = (20_000_000 / n).max(10);
                let t = Instant::now();
                for _ in 0..reps {
                    assert!(
                        !x.iter()
                            .zip(&nl.reference)
                            .any(|(a, b)| (a - b).norm_squared() > 0.25 * skin * skin)
                    );
                }
                let ts = t.elapsed().as_secs_f64() / reps as f64;
                let t = Instant::now();
                for _ in 0..reps {
                    assert!(
                        !x.par_iter()
                            .zip(&nl.reference)
                            .with_min_len(4096)
                            .any(|(a, b)| (a - b).norm_squared() > 0.25 * skin * skin)
                    );
                }
                let tp = t.elapsed().as_secs_f64() / reps as f64;
                println!(
                    "needs_rebuild N = {n:6}: serial {:8.2} µs, 2 threads {:8.2} µs",
                    ts * 1e6,
                    tp * 1e6
                );
            }
        });
    }

    #[test]
    fn plain_rows_need_no_image_until_the_next_build() {
        // periodic x and y, a wall-bounded z; spheres of unit diameter in a box of 24 × 30 ×
        // 12 at skin 0.4: a margin of 1 + 0.8 = 1.8 from the periodic faces
        let d = Domain::new(
            Vec3::zeros(),
            Vec3::new(24.0, 30.0, 12.0),
            [true, true, false],
        )
        .unwrap();
        let mut rng = Rng::new(7);
        let skin = 0.4;
        let (mut plain_pairs, mut other_pairs) = (0, 0);
        for round in 0..20 {
            let n = 600;
            let x: Vec<Vec3> = (0..n)
                .map(|_| {
                    Vec3::new(
                        rng.range(0.0, 24.0),
                        rng.range(0.0, 30.0),
                        rng.range(0.0, 12.0),
                    )
                })
                .collect();
            let r = vec![0.5; n];
            let mut nl = NeighborList::new(skin).unwrap();
            nl.build(&d, &x, &r, 0.0).unwrap();
            // every particle moves just under skin/2 and is wrapped as the integrator does
            let moved: Vec<Vec3> = x
                .iter()
                .map(|x0| {
                    let u = Vec3::new(
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                    );
                    let mut y = x0 + u * (0.499 * skin / u.norm().max(1e-12));
                    d.wrap(&mut y);
                    y
                })
                .collect();
            assert!(!nl.needs_rebuild(&d, &moved), "round {round}");
            for i in 0..n {
                for &j in nl.upper_neighbors(i) {
                    let raw = moved[j as usize] - moved[i];
                    let image = d.minimum_image(raw);
                    if nl.plain_row(i) {
                        assert_eq!(raw, image, "round {round}, pair ({i}, {j})");
                        plain_pairs += 1;
                    } else {
                        other_pairs += 1;
                    }
                }
            }
        }
        // both kinds occur, and the rows near the faces are never plain
        assert!(
            plain_pairs > 0 && other_pairs > 0,
            "{plain_pairs} {other_pairs}"
        );
        // 0 is within the margin, 1 (its partner) and 2 are not: only row 0 is not plain
        let x = vec![
            Vec3::new(1.7, 15.0, 6.0),
            Vec3::new(2.5, 15.0, 6.0),
            Vec3::new(12.0, 15.0, 6.0),
        ];
        let mut nl = NeighborList::new(skin).unwrap();
        nl.build(&d, &x, &[0.5; 3], 0.0).unwrap();
        assert_eq!(nl.upper_neighbors(0), &[1]);
        assert_eq!(
            (nl.plain_row(0), nl.plain_row(1), nl.plain_row(2)),
            (false, true, true)
        );
    }
}
