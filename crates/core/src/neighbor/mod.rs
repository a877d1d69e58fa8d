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

mod grid;
mod morton;
#[cfg(test)]
mod tests;

use grid::{Axis, Grid};
pub use morton::{apply_permutation, morton_order, morton_order_into};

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
