//! The storage order of a multigrid V-cycle: its levels may hold the box with the axes
//! permuted, so that the rows the kernels run along ([`super::stencil`]: the last,
//! contiguous axis) are the box's longest. The studies' chips and pores are 10 cells deep
//! along z, the fastest axis of the solver's C order, and 60–112 cells long along x:
//! swept along z, every row of 10 cells (5 per colour of a red–black half-sweep, and 5,
//! 3, 2 on the coarse levels) pays the row's set-up. The permutation is internal to the
//! V-cycle: the system operator and every vector the solvers see stay in C order
//! (i, j, k); a V-cycle gathers its right-hand side into the permuted order and scatters
//! its correction back. Red–black Gauss–Seidel does not depend on the order in which the
//! cells of one colour are visited, and the 2 × 2 × 2 aggregation is the same in either
//! order, so the preconditioner is the same operator up to round-off.

use super::par::{PAR_MIN, for_chunks};
use super::stencil::Stencil;

/// A C-ordered box whose innermost axis is shorter than this is permuted when another
/// axis is at least twice as long.
const SHORT_ROW: usize = 16;

/// An axis order of a box of `dims` (C order): storage axis t holds axis `axes[t]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct AxisOrder {
    /// The box's dimensions in C order.
    dims: [usize; 3],
    /// Storage axis t holds C-order axis `axes[t]`.
    axes: [usize; 3],
}

impl AxisOrder {
    /// The order for a box of `dims`: the longest axis innermost (the other two in C
    /// order) when the innermost axis is shorter than [`SHORT_ROW`] and the longest is
    /// at least twice as long; C order otherwise (large boxes, whose rows are long
    /// enough, keep their contiguous layout and need no gather).
    pub fn for_box(dims: [usize; 3]) -> Self {
        let longest = (0..3).max_by_key(|&a| dims[a]).unwrap_or(2);
        let axes = if dims[2] < SHORT_ROW && dims[longest] >= 2 * dims[2] && longest != 2 {
            let others: Vec<usize> = (0..3).filter(|&a| a != longest).collect();
            [others[0], others[1], longest]
        } else {
            [0, 1, 2]
        };
        Self { dims, axes }
    }

    /// Whether this is the C order itself.
    pub fn is_identity(&self) -> bool {
        self.axes == [0, 1, 2]
    }

    /// Dimensions of the box in storage order.
    pub fn storage_dims(&self) -> [usize; 3] {
        self.axes.map(|a| self.dims[a])
    }

    /// `v` (one flag or length per C-order axis) in storage order.
    pub fn storage<T: Copy>(&self, v: [T; 3]) -> [T; 3] {
        self.axes.map(|a| v[a])
    }

    /// The C-order index of every storage cell, in storage order.
    pub fn c_indices(&self) -> Vec<usize> {
        let s = self.storage_dims();
        let st = self.strides();
        let mut out = Vec::with_capacity(s.iter().product());
        for t0 in 0..s[0] {
            for t1 in 0..s[1] {
                out.extend((0..s[2]).map(|t2| t0 * st[0] + t1 * st[1] + t2 * st[2]));
            }
        }
        out
    }

    /// C-order strides of the storage axes.
    fn strides(&self) -> [usize; 3] {
        let d = self.dims;
        let c = [d[1] * d[2], d[2], 1];
        self.axes.map(|a| c[a])
    }

    /// Runs `f(storage index, C-order index)` over every storage row; rows of storage
    /// planes in parallel for large boxes (each call writes its own storage elements).
    fn for_rows(&self, out: &mut [f64], f: impl Fn(&mut [f64], usize, usize) + Sync) {
        let s = self.storage_dims();
        let st = self.strides();
        let plane = s[1] * s[2];
        if plane == 0 {
            return;
        }
        let chunk = if out.len() < PAR_MIN {
            out.len().max(1)
        } else {
            plane * (8192 / plane).max(1)
        };
        for_chunks(out, chunk, |start, o| {
            let t0 = start / plane;
            for (pi, p) in o.chunks_mut(plane).enumerate() {
                for (t1, row) in p.chunks_mut(s[2]).enumerate() {
                    f(row, (t0 + pi) * st[0] + t1 * st[1], st[2]);
                }
            }
        });
    }

    /// dst (storage order) ← src (C order).
    pub fn gather(&self, src: &[f64], dst: &mut [f64]) {
        self.for_rows(dst, |row, base, stride| {
            for (t2, v) in row.iter_mut().enumerate() {
                *v = src[base + t2 * stride];
            }
        });
    }

    /// dst (C order) ← src (storage order). Serial: the C-order elements of one storage
    /// plane are not contiguous (used on vectors of the V-cycle, a pass per V-cycle).
    pub fn scatter(&self, src: &[f64], dst: &mut [f64]) {
        let s = self.storage_dims();
        let st = self.strides();
        let mut idx = 0;
        for t0 in 0..s[0] {
            for t1 in 0..s[1] {
                let base = t0 * st[0] + t1 * st[1];
                for (t2, v) in src[idx..idx + s[2]].iter().enumerate() {
                    dst[base + t2 * st[2]] = *v;
                }
                idx += s[2];
            }
        }
    }

    /// `to` ← the operator `from` (C order, finalised) in storage order: the links of
    /// each storage axis, extra, bcd and the diagonal, value for value.
    pub fn copy_operator(&self, from: &Stencil, to: &mut Stencil) {
        for t in 0..3 {
            self.gather(&from.link[self.axes[t]], &mut to.link[t]);
        }
        self.gather(&from.extra, &mut to.extra);
        self.gather(&from.bcd, &mut to.bcd);
        self.gather(&from.diag, &mut to.diag);
        self.gather(&from.inv_diag, &mut to.inv_diag);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thin_boxes_run_along_their_longest_axis() {
        let o = AxisOrder::for_box([112, 20, 10]);
        assert_eq!(o.storage_dims(), [20, 10, 112]);
        assert_eq!(o.storage([false, true, false]), [true, false, false]);
        // long rows, or the longest axis already innermost: C order
        assert!(AxisOrder::for_box([128, 32, 32]).is_identity());
        assert!(AxisOrder::for_box([8, 8, 24]).is_identity());
        assert!(AxisOrder::for_box([12, 18, 10]).is_identity());
        assert_eq!(AxisOrder::for_box([5, 30, 4]).storage_dims(), [5, 4, 30]);
    }

    /// Gather and scatter are inverse, and a storage cell holds the C-order cell with
    /// the same coordinates.
    #[test]
    fn gather_and_scatter_are_inverse() {
        let dims = [7, 3, 2];
        let o = AxisOrder::for_box(dims);
        assert_eq!(o.storage_dims(), [3, 2, 7]);
        let n = 42;
        let src: Vec<f64> = (0..n).map(|c| c as f64).collect();
        let mut s = vec![0.0; n];
        o.gather(&src, &mut s);
        // storage (t0, t1, t2) = C-order (i, j, k) = (t2, t0, t1)
        for t0 in 0..3 {
            for t1 in 0..2 {
                for t2 in 0..7 {
                    let c = (t2 * 3 + t0) * 2 + t1;
                    assert_eq!(s[(t0 * 2 + t1) * 7 + t2], src[c]);
                }
            }
        }
        let mut back = vec![0.0; n];
        o.scatter(&s, &mut back);
        assert_eq!(back, src);
        let c: Vec<f64> = o.c_indices().iter().map(|&c| c as f64).collect();
        assert_eq!(c, s);
    }
}
