//! Grid ↔ particle transfer (SPEC §5 "Coupling"): trilinear interpolation of
//! cell-centred fields to particle centres, and deposition of per-particle quantities
//! onto the cells with the same weights.
//!
//! Deposition uses the trilinear weights rather than the containing cell: the weights
//! of a point sum to one, so Σ deposited = Σ particle values (momentum is exchanged
//! exactly), and deposition is the adjoint of interpolation,
//! Σ_cells f·deposit(v) = Σ_particles v·interp(f): the power the deposited reaction
//! takes from the grid velocity is exactly Σ F·u_f at the particles (the rest,
//! Σ F·(u_f − u_p), is the drag's dissipation), and the exchange field varies
//! continuously as a particle crosses a face.
//!
//! Treatment of the grid's edges: periodic axes wrap. Along a bounded axis a point
//! between the boundary face and the first (or last) cell centre takes that cell's value
//! (clamped to the nearest centre; no extrapolation). Solid cells: the plain functions
//! use whatever the field holds there (a solver's solid cells hold u = 0, so velocity
//! falls off towards a wall); [`Stencil::masked`] instead drops blocked cells and
//! renormalises the remaining weights, which keeps deposits out of walls while staying
//! conservative, and adjoint when both directions use the masked stencil.

use colloidem_core::Vec3;

use crate::grid::Grid;

/// The eight cells around a point and their trilinear weights (Σ weights = 1). Cells
/// repeat where an axis is clamped or has fewer than two cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stencil {
    /// Flat cell indices.
    pub cells: [usize; 8],
    /// Weights, summing to one.
    pub weights: [f64; 8],
    /// Fractional position t ∈ [0, 1) between the two cell centres per axis (0 where a
    /// bounded axis is clamped).
    pub fractions: [f64; 3],
}

impl Stencil {
    /// The trilinear stencil of `x` (m): along each axis, the two cell centres around
    /// it with weights 1 − t and t, t the fractional position between them.
    pub fn new(grid: &Grid, x: &Vec3) -> Self {
        let mut pair = [[0usize; 2]; 3];
        let mut t = [0.0; 3];
        for a in 0..3 {
            (pair[a], t[a]) = axis_pair(grid, a, x[a]);
        }
        let mut cells = [0usize; 8];
        let mut weights = [0.0; 8];
        for corner in 0..8 {
            let bit = [(corner >> 2) & 1, (corner >> 1) & 1, corner & 1];
            let mut w = 1.0;
            for a in 0..3 {
                w *= if bit[a] == 1 { t[a] } else { 1.0 - t[a] };
            }
            cells[corner] = grid.index(pair[0][bit[0]], pair[1][bit[1]], pair[2][bit[2]]);
            weights[corner] = w;
        }
        Self {
            cells,
            weights,
            fractions: t,
        }
    }

    /// The stencil of `x` without the cells marked in `blocked` (length `grid.len()`):
    /// their weights are set to zero and the rest renormalised to sum to one. A point
    /// whose eight cells are all blocked (a particle inside a wall) keeps the plain
    /// stencil.
    ///
    /// # Panics
    /// If `blocked` is not `grid.len()` long.
    pub fn masked(grid: &Grid, x: &Vec3, blocked: &[bool]) -> Self {
        assert_eq!(blocked.len(), grid.len(), "one blocked flag per cell");
        let mut s = Self::new(grid, x);
        let mut open = 0.0;
        for (w, &c) in s.weights.iter_mut().zip(&s.cells) {
            if blocked[c] {
                *w = 0.0;
            }
            open += *w;
        }
        if open > 0.0 {
            s.weights.iter_mut().for_each(|w| *w /= open);
            s
        } else {
            Self::new(grid, x)
        }
    }

    /// Σ w f at the stencil's cells.
    pub fn interpolate(&self, field: &[f64]) -> f64 {
        self.cells
            .iter()
            .zip(&self.weights)
            .map(|(&c, &w)| w * field[c])
            .sum()
    }

    /// Σ w f at the stencil's cells, for a vector field.
    pub fn interpolate_vec(&self, field: &[Vec3]) -> Vec3 {
        self.cells
            .iter()
            .zip(&self.weights)
            .fold(Vec3::zeros(), |acc, (&c, &w)| acc + w * field[c])
    }

    /// Adds w·value to each of the stencil's cells of `out`.
    pub fn deposit(&self, value: f64, out: &mut [f64]) {
        for (&c, &w) in self.cells.iter().zip(&self.weights) {
            out[c] += w * value;
        }
    }

    /// Adds w·value to each of the stencil's cells of `out`, for a vector.
    pub fn deposit_vec(&self, value: &Vec3, out: &mut [Vec3]) {
        for (&c, &w) in self.cells.iter().zip(&self.weights) {
            out[c] += w * value;
        }
    }
}

/// The two cell indices along axis `a` around coordinate `x` (m) and the fraction t of
/// the way from the first centre to the second: periodic axes wrap; on a bounded axis a
/// point beyond the first (last) centre takes that cell alone (both indices equal,
/// t = 0).
fn axis_pair(grid: &Grid, a: usize, x: f64) -> ([usize; 2], f64) {
    let n = grid.cells[a];
    let s = (x - grid.lo[a]) / grid.spacing()[a] - 0.5;
    let f = s.floor();
    if grid.periodic[a] {
        let i0 = (f as i64).rem_euclid(n as i64) as usize;
        ([i0, (i0 + 1) % n], s - f)
    } else if s <= 0.0 {
        ([0, 0], 0.0)
    } else if s >= (n - 1) as f64 {
        ([n - 1, n - 1], 0.0)
    } else {
        let i0 = f as usize;
        ([i0, i0 + 1], s - f)
    }
}

/// Trilinear interpolation of a cell-centred vector field (length `grid.len()`) to `x`
/// (m); periodic axes wrap, bounded axes clamp to the nearest cell centre (module docs).
pub fn trilinear_vec(grid: &Grid, field: &[Vec3], x: &Vec3) -> Vec3 {
    Stencil::new(grid, x).interpolate_vec(field)
}

/// Trilinear interpolation of a cell-centred scalar field (length `grid.len()`) to `x`
/// (m); periodic axes wrap, bounded axes clamp to the nearest cell centre (module docs).
pub fn trilinear(grid: &Grid, field: &[f64], x: &Vec3) -> f64 {
    Stencil::new(grid, x).interpolate(field)
}

/// Deposits per-particle vectors (e.g. the drag reaction −F, N) at `x` onto the cells
/// of `out` (length `grid.len()`, zeroed first) with the trilinear weights: the adjoint
/// of [`trilinear_vec`], and Σ out = Σ values to round-off. Serial in particle order, so
/// deterministic (8 additions per particle).
///
/// # Panics
/// If `x` and `values` differ in length or `out` is not `grid.len()` long.
pub fn deposit_vec(grid: &Grid, x: &[Vec3], values: &[Vec3], out: &mut [Vec3]) {
    assert_eq!(x.len(), values.len(), "one value per particle");
    assert_eq!(out.len(), grid.len(), "one output value per cell");
    out.fill(Vec3::zeros());
    for (xi, v) in x.iter().zip(values) {
        Stencil::new(grid, xi).deposit_vec(v, out);
    }
}

/// Deposits per-particle scalars (e.g. the exchange coefficient β_i, N s/m) at `x` onto
/// the cells of `out` (length `grid.len()`, zeroed first) with the trilinear weights:
/// the adjoint of [`trilinear`], and Σ out = Σ values to round-off. Serial in particle
/// order, so deterministic.
///
/// # Panics
/// If `x` and `values` differ in length or `out` is not `grid.len()` long.
pub fn deposit(grid: &Grid, x: &[Vec3], values: &[f64], out: &mut [f64]) {
    assert_eq!(x.len(), values.len(), "one value per particle");
    assert_eq!(out.len(), grid.len(), "one output value per cell");
    out.fill(0.0);
    for (xi, &v) in x.iter().zip(values) {
        Stencil::new(grid, xi).deposit(v, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::voidage::tests::Rng;

    fn grid(periodic: [bool; 3]) -> Grid {
        Grid::new(
            Vec3::new(-1.0, 0.5, 2.0),
            Vec3::new(1.0, 2.0, 2.9),
            [8, 5, 6],
            periodic,
        )
        .unwrap()
    }

    fn sample(g: &Grid, f: impl Fn(&Vec3) -> f64) -> Vec<f64> {
        (0..g.len())
            .map(|c| {
                let [i, j, k] = g.ijk(c);
                f(&g.centre(i, j, k))
            })
            .collect()
    }

    fn linear(x: &Vec3) -> f64 {
        1.5 - 2.0 * x.x + 0.7 * x.y + 3.1 * x.z
    }

    /// The region between the first and last cell centres.
    fn inner(g: &Grid) -> (Vec3, Vec3) {
        (
            g.centre(0, 0, 0),
            g.centre(g.cells[0] - 1, g.cells[1] - 1, g.cells[2] - 1),
        )
    }

    #[test]
    fn linear_fields_are_interpolated_exactly_inside_the_grid() {
        let g = grid([false; 3]);
        let f = sample(&g, linear);
        let fv: Vec<Vec3> = f.iter().map(|&v| Vec3::new(v, -v, 2.0 * v)).collect();
        let (lo, hi) = inner(&g);
        let mut rng = Rng(1);
        for _ in 0..200 {
            let x = rng.point(&lo, &hi);
            assert!((trilinear(&g, &f, &x) - linear(&x)).abs() < 1e-12);
            let v = trilinear_vec(&g, &fv, &x);
            assert!((v - Vec3::new(1.0, -1.0, 2.0) * linear(&x)).norm() < 1e-12);
        }
        // at a cell centre the cell's own value
        let c = g.index(3, 2, 4);
        assert!((trilinear(&g, &f, &g.centre(3, 2, 4)) - f[c]).abs() < 1e-13);
    }

    #[test]
    fn bounded_faces_clamp_to_the_nearest_centre() {
        let g = grid([false; 3]);
        let f = sample(&g, linear);
        let h = g.spacing();
        let (lo, hi) = inner(&g);
        let mut rng = Rng(2);
        for _ in 0..100 {
            let x = rng.point(&lo, &hi);
            // beyond the last centre along x (inside the last half cell, or outside the grid)
            for dx in [0.25 * h.x, 0.5 * h.x, 3.0 * h.x] {
                let mut past = x;
                past.x = hi.x + dx;
                let mut at_centre = x;
                at_centre.x = hi.x;
                assert!((trilinear(&g, &f, &past) - linear(&at_centre)).abs() < 1e-12);
                past.x = lo.x - dx;
                at_centre.x = lo.x;
                assert!((trilinear(&g, &f, &past) - linear(&at_centre)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn periodic_axes_wrap() {
        let g = grid([true, false, true]);
        let l = g.hi - g.lo;
        let f = sample(&g, linear);
        let (lo, hi) = inner(&g);
        let mut rng = Rng(3);
        for _ in 0..100 {
            let x = rng.point(&lo, &hi);
            // linear inside, on the periodic axes too
            assert!((trilinear(&g, &f, &x) - linear(&x)).abs() < 1e-12);
            // any number of periods away: the same value
            for shift in [
                Vec3::new(l.x, 0.0, 0.0),
                Vec3::new(-3.0 * l.x, 0.0, 2.0 * l.z),
            ] {
                assert!((trilinear(&g, &f, &(x + shift)) - trilinear(&g, &f, &x)).abs() < 1e-11);
            }
            // in the wrap gap between the last and the first centre along x: a linear blend
            // of the two, a quarter of the way
            let h = g.spacing();
            let mut gap = x;
            gap.x = hi.x + 0.25 * h.x;
            let (mut last, mut first) = (x, x);
            last.x = hi.x;
            first.x = lo.x;
            let want = 0.75 * trilinear(&g, &f, &last) + 0.25 * trilinear(&g, &f, &first);
            assert!((trilinear(&g, &f, &gap) - want).abs() < 1e-12);
        }
    }

    fn particles(g: &Grid, n: usize, seed: u64) -> (Vec<Vec3>, Vec<f64>, Vec<Vec3>) {
        let mut rng = Rng(seed);
        let margin = Vec3::new(0.3, 0.3, 0.3); // some outside, to exercise wrap and clamp
        let x = (0..n)
            .map(|_| rng.point(&(g.lo - margin), &(g.hi + margin)))
            .collect();
        let s = (0..n).map(|_| rng.next() - 0.3).collect();
        let v = (0..n)
            .map(|_| Vec3::new(rng.next(), rng.next() - 0.5, -rng.next()))
            .collect();
        (x, s, v)
    }

    #[test]
    fn deposits_conserve_the_total_and_are_the_adjoint_of_interpolation() {
        for periodic in [[false; 3], [true, false, true], [true; 3]] {
            let g = grid(periodic);
            let (x, s, v) = particles(&g, 1000, 4);
            let mut out = vec![0.0; g.len()];
            deposit(&g, &x, &s, &mut out);
            let (got, want) = (out.iter().sum::<f64>(), s.iter().sum::<f64>());
            let err = (got - want).abs() / s.iter().map(|v| v.abs()).sum::<f64>();
            eprintln!("{periodic:?}: deposit conservation error {err:.1e}");
            assert!(err < 1e-14);
            let mut out_v = vec![Vec3::zeros(); g.len()];
            deposit_vec(&g, &x, &v, &mut out_v);
            assert!((out_v.iter().sum::<Vec3>() - v.iter().sum::<Vec3>()).norm() < 1e-12);
            // adjointness: Σ_cells f·deposit(s) = Σ_particles s·interp(f)
            let mut rng = Rng(5);
            let f: Vec<f64> = (0..g.len()).map(|_| rng.next()).collect();
            let fv: Vec<Vec3> = (0..g.len())
                .map(|_| Vec3::new(rng.next(), rng.next(), rng.next()))
                .collect();
            let cells: f64 = f.iter().zip(&out).map(|(a, b)| a * b).sum();
            let parts: f64 = x
                .iter()
                .zip(&s)
                .map(|(xi, si)| si * trilinear(&g, &f, xi))
                .sum();
            assert!((cells - parts).abs() < 1e-12 * parts.abs());
            let cells: f64 = fv.iter().zip(&out_v).map(|(a, b)| a.dot(b)).sum();
            let parts: f64 = x
                .iter()
                .zip(&v)
                .map(|(xi, vi)| vi.dot(&trilinear_vec(&g, &fv, xi)))
                .sum();
            assert!((cells - parts).abs() < 1e-12 * parts.abs());
        }
    }

    #[test]
    fn masked_stencils_avoid_blocked_cells_and_stay_conservative() {
        let g = grid([true, false, false]);
        // a wall: the cells of the first j-layer, and one more cell in the middle
        let blocked: Vec<bool> = (0..g.len())
            .map(|c| g.ijk(c)[1] == 0 || c == g.index(4, 2, 3))
            .collect();
        let (x, s, _) = particles(&g, 500, 6);
        let constant = vec![2.5; g.len()];
        let mut out = vec![0.0; g.len()];
        let mut total = 0.0;
        for (xi, &si) in x.iter().zip(&s) {
            let st = Stencil::masked(&g, xi, &blocked);
            let plain = Stencil::new(&g, xi);
            if plain.cells.iter().all(|&c| blocked[c]) {
                // deep in the wall: the plain stencil is kept
                assert_eq!(st, plain);
                continue;
            }
            total += si;
            assert!((st.weights.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            assert!(
                st.cells
                    .iter()
                    .zip(&st.weights)
                    .all(|(&c, &w)| !blocked[c] || w == 0.0)
            );
            assert!((st.interpolate(&constant) - 2.5).abs() < 1e-14);
            st.deposit(si, &mut out);
        }
        assert!(out.iter().zip(&blocked).all(|(&o, &b)| !b || o == 0.0));
        assert!((out.iter().sum::<f64>() - total).abs() < 1e-12);
    }
}
