//! The cell grid of a neighbour-list build: per-axis cell geometry (wrapping, the
//! ±1-cell stencil, minimum images along brute-force axes) and the particles binned in
//! cell order, from which each particle's sorted list is gathered.
//!
//! Cells have an edge ≥ the list's cut-off on every axis, so every listed pair lies in
//! the same or adjacent cells; a periodic axis with fewer than 3 cells is one cell with
//! explicit minimum images ("brute"). The grid is read-only while lists are gathered.

/// One axis of the cell grid.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Axis {
    /// Cells along the axis (≥ 1; ≥ 3 when periodic unless `brute`).
    pub(super) n: usize,
    /// 1 / cell edge, 1/m.
    pub(super) inv_h: f64,
    /// Box edge, m.
    pub(super) len: f64,
    /// Half box edge, m.
    pub(super) half: f64,
    pub(super) periodic: bool,
    /// Periodic with a single cell: minimum image by comparison along this axis.
    pub(super) brute: bool,
}

impl Axis {
    /// Relative coordinate (m, from `lo`; wrapped into [0, len) if periodic) and cell index.
    #[inline]
    pub(super) fn locate(&self, x: f64, lo: f64) -> (f64, usize) {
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
pub(super) struct Grid {
    pub(super) axes: [Axis; 3],
    /// `range + skin`, m.
    pub(super) extra: f64,
    /// Per particle: relative (wrapped) coordinates and radius.
    pub(super) wpos: Vec<[f64; 4]>,
    /// Per particle: linear cell index (x fastest).
    pub(super) pcell: Vec<u32>,
    /// Per particle: its slot in cell order.
    pub(super) slot: Vec<u32>,
    /// Per cell: first slot; `cell_start[ncell]` = N.
    pub(super) cell_start: Vec<u32>,
    /// Per slot: coordinates and radius (cell order, contiguous per cell).
    pub(super) cpos: Vec<[f64; 4]>,
    /// Per slot: particle index.
    pub(super) cidx: Vec<u32>,
}

impl Grid {
    /// Appends the sorted neighbours of particle `i` to `out`.
    #[inline]
    pub(super) fn gather(&self, i: usize, out: &mut Vec<u32>) {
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
