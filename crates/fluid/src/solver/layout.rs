//! The staggered (MAC) layout: pressure, voidage and particle fields at cell centres, the
//! velocity component u_a on the faces normal to axis a. The faces of axis a form a box
//! of their own ("face grid"), C-ordered like the cells, with n_a + 1 faces along a on a
//! bounded axis and n_a on a periodic one (face q_a is the lower face of cell q_a).
//!
//! This module classifies every face — an unknown of the momentum equation, or fixed
//! (no-slip wall, solid cell, velocity inlet) — and labels the connected fluid regions to
//! find blocked inlets and pure-Neumann pressure regions.

use colloidem_core::Vec3;

use super::config::{Boundary, Face};

/// The faces of axis a below and above the cells of one row (i, j, ·) of the cell grid
/// ([`Layout::row_faces`]), so that a loop along the row needs no index arithmetic per
/// cell.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowFaces {
    lo: usize,
    hi: usize,
    along: bool,
    n: usize,
    wrap: bool,
}

impl RowFaces {
    /// Lower and upper face of cell k of the row (the same face on a periodic axis of one
    /// cell), as [`Layout::cell_faces`].
    #[inline]
    pub fn at(&self, k: usize) -> (usize, usize) {
        if !self.along {
            (self.lo + k, self.hi + k)
        } else if self.wrap && k + 1 == self.n {
            (self.lo + k, self.lo)
        } else {
            (self.lo + k, self.lo + k + 1)
        }
    }
}

/// The cells below and above the faces of one row (q0, q1, ·) of the face grid of axis a
/// ([`Layout::row_cells`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowCells {
    lo: Option<usize>,
    hi: Option<usize>,
    along: bool,
    n: usize,
    wrap: bool,
}

impl RowCells {
    /// The cells below and above face k of the row, as [`Layout::face_cells`].
    #[inline]
    pub fn at(&self, k: usize) -> (Option<usize>, Option<usize>) {
        if !self.along {
            return (self.lo.map(|c| c + k), self.hi.map(|c| c + k));
        }
        // along the row: face k lies between cells k − 1 and k of the cell row at `lo`
        let base = self.lo.unwrap_or(0);
        let hi = (k < self.n).then_some(base + k);
        let lo = if k > 0 {
            Some(base + k - 1)
        } else if self.wrap {
            Some(base + self.n - 1)
        } else {
            None
        };
        (lo, hi)
    }
}

/// What is on a domain face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum FaceBc {
    Periodic,
    Wall,
    /// Index into the configuration's boundaries.
    Bc(usize),
}

/// Grid geometry of the staggered layout.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    pub n: [usize; 3],
    pub h: [f64; 3],
    pub lo: Vec3,
    pub periodic: [bool; 3],
    pub ncell: usize,
    /// Face-grid dimensions per axis.
    pub fd: [[usize; 3]; 3],
    /// What is on each domain face ([`Face::index`] order).
    pub bc: [FaceBc; 6],
    /// Whether each domain face carries a pressure condition.
    pub pressure: [bool; 6],
}

impl Layout {
    pub fn new(
        n: [usize; 3],
        h: [f64; 3],
        lo: Vec3,
        periodic: [bool; 3],
        boundaries: &[Boundary],
    ) -> Self {
        let mut fd = [n; 3];
        for a in 0..3 {
            fd[a][a] = n[a] + usize::from(!periodic[a]);
        }
        let mut bc = [FaceBc::Wall; 6];
        for f in Face::ALL {
            if periodic[f.axis()] {
                bc[f.index()] = FaceBc::Periodic;
            }
        }
        let mut pressure = [false; 6];
        for (i, b) in boundaries.iter().enumerate() {
            bc[b.face().index()] = FaceBc::Bc(i);
            pressure[b.face().index()] = b.is_pressure();
        }
        Self {
            n,
            h,
            lo,
            periodic,
            ncell: n[0] * n[1] * n[2],
            fd,
            bc,
            pressure,
        }
    }

    #[inline]
    pub fn cell(&self, c: [usize; 3]) -> usize {
        (c[0] * self.n[1] + c[1]) * self.n[2] + c[2]
    }

    #[inline]
    pub fn cell_coords(&self, c: usize) -> [usize; 3] {
        let n = self.n;
        [c / (n[1] * n[2]), (c / n[2]) % n[1], c % n[2]]
    }

    #[inline]
    pub fn nface(&self, a: usize) -> usize {
        self.fd[a][0] * self.fd[a][1] * self.fd[a][2]
    }

    #[inline]
    pub fn face(&self, a: usize, q: [usize; 3]) -> usize {
        let d = self.fd[a];
        (q[0] * d[1] + q[1]) * d[2] + q[2]
    }

    #[inline]
    pub fn face_coords(&self, a: usize, f: usize) -> [usize; 3] {
        let d = self.fd[a];
        [f / (d[1] * d[2]), (f / d[2]) % d[1], f % d[2]]
    }

    /// Area of a face normal to `a`.
    #[inline]
    pub fn area(&self, a: usize) -> f64 {
        let h = self.h;
        h[(a + 1) % 3] * h[(a + 2) % 3]
    }

    /// Cell volume.
    #[inline]
    pub fn volume(&self) -> f64 {
        self.h[0] * self.h[1] * self.h[2]
    }

    /// The cells below and above face `q` of axis `a` (the same cell on a periodic axis
    /// of one cell).
    #[inline]
    pub fn face_cells(&self, a: usize, q: [usize; 3]) -> (Option<usize>, Option<usize>) {
        let na = self.n[a];
        let lo = if q[a] > 0 {
            Some(q[a] - 1)
        } else if self.periodic[a] {
            Some(na - 1)
        } else {
            None
        };
        let hi = if q[a] < na { Some(q[a]) } else { None };
        let at = |p: usize| {
            let mut c = q;
            c[a] = p;
            self.cell(c)
        };
        (lo.map(at), hi.map(at))
    }

    /// The domain face a face of axis `a` at position `qa` lies on, if any.
    #[inline]
    pub fn boundary_of(&self, a: usize, qa: usize) -> Option<Face> {
        if self.periodic[a] {
            None
        } else if qa == 0 {
            Some(Face::new(a, false))
        } else if qa == self.n[a] {
            Some(Face::new(a, true))
        } else {
            None
        }
    }

    /// Length along `a` of the momentum control volume of a face at `qa`: h_a inside,
    /// h_a/2 on a domain face.
    #[inline]
    pub fn cv_length(&self, a: usize, qa: usize) -> f64 {
        if self.boundary_of(a, qa).is_some() {
            0.5 * self.h[a]
        } else {
            self.h[a]
        }
    }

    /// Face-grid coordinates of the upper face (of axis `a`) of cell `c` (its lower
    /// face has the cell's own coordinates); on a periodic axis the last cell's upper
    /// face is the first one's lower face.
    #[inline]
    pub fn upper_face(&self, a: usize, c: [usize; 3]) -> [usize; 3] {
        let mut q = c;
        q[a] = if self.periodic[a] {
            (c[a] + 1) % self.n[a]
        } else {
            c[a] + 1
        };
        q
    }

    /// Lower and upper face (of axis `a`) of cell `c`.
    #[inline]
    pub fn cell_faces(&self, a: usize, c: [usize; 3]) -> (usize, usize) {
        (self.face(a, c), self.face(a, self.upper_face(a, c)))
    }

    /// The faces of axis `a` of the cells of row (i, j, ·).
    #[inline]
    pub fn row_faces(&self, a: usize, i: usize, j: usize) -> RowFaces {
        let (lo, hi) = self.cell_faces(a, [i, j, 0]);
        RowFaces {
            lo,
            hi,
            along: a == 2,
            n: self.n[2],
            wrap: self.periodic[2],
        }
    }

    /// The cells beside the faces of row (q0, q1, ·) of the face grid of axis `a`.
    #[inline]
    pub fn row_cells(&self, a: usize, q0: usize, q1: usize) -> RowCells {
        let (lo, hi) = if a == 2 {
            let c = Some(self.cell([q0, q1, 0]));
            (c, c)
        } else {
            self.face_cells(a, [q0, q1, 0])
        };
        RowCells {
            lo,
            hi,
            along: a == 2,
            n: self.n[2],
            wrap: self.periodic[2],
        }
    }

    /// Neighbour face of `q` (axis-a face grid) one step along `b` (`up` = +1), wrapping
    /// on periodic axes; None beyond a bounded end or when the axis has one periodic
    /// layer (the neighbour would be the face itself).
    #[inline]
    pub fn face_step(&self, a: usize, q: [usize; 3], b: usize, up: bool) -> Option<[usize; 3]> {
        let n = self.fd[a][b];
        let per = self.periodic[b];
        let mut r = q;
        if up {
            if q[b] + 1 < n {
                r[b] = q[b] + 1;
            } else if per && n > 1 {
                r[b] = 0;
            } else {
                return None;
            }
        } else if q[b] > 0 {
            r[b] = q[b] - 1;
        } else if per && n > 1 {
            r[b] = n - 1;
        } else {
            return None;
        }
        Some(r)
    }

    /// Centre of cell c.
    pub fn centre(&self, c: [usize; 3]) -> Vec3 {
        Vec3::new(
            self.lo.x + (c[0] as f64 + 0.5) * self.h[0],
            self.lo.y + (c[1] as f64 + 0.5) * self.h[1],
            self.lo.z + (c[2] as f64 + 0.5) * self.h[2],
        )
    }
}

/// Labels the connected components of the fluid cells (connected through unknown faces).
/// Returns the label per cell (`u32::MAX` for solid cells) and the number of components.
pub(crate) fn components(
    lay: &Layout,
    solid: &[bool],
    unknown: &[Vec<bool>; 3],
) -> (Vec<u32>, usize) {
    let mut label = vec![u32::MAX; lay.ncell];
    let mut stack = Vec::new();
    let mut ncomp = 0u32;
    for start in 0..lay.ncell {
        if solid[start] || label[start] != u32::MAX {
            continue;
        }
        label[start] = ncomp;
        stack.push(start);
        while let Some(c) = stack.pop() {
            let cc = lay.cell_coords(c);
            for a in 0..3 {
                let (flo, fhi) = lay.cell_faces(a, cc);
                for (f, up) in [(flo, false), (fhi, true)] {
                    if !unknown[a][f] {
                        continue;
                    }
                    let q = lay.face_coords(a, f);
                    let (lo, hi) = lay.face_cells(a, q);
                    let other = if up { hi } else { lo };
                    if let Some(o) = other {
                        if !solid[o] && label[o] == u32::MAX {
                            label[o] = ncomp;
                            stack.push(o);
                        }
                    }
                }
            }
        }
        ncomp += 1;
    }
    (label, ncomp as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The row helpers give the faces and cells of the per-element lookups, on bounded and
    /// periodic axes of one, two and more cells.
    #[test]
    fn row_lookups_match_the_element_lookups() {
        for (n, periodic) in [
            ([3, 4, 5], [false; 3]),
            ([2, 3, 2], [true; 3]),
            ([4, 1, 1], [false, true, true]),
            ([1, 2, 3], [true, false, true]),
        ] {
            let lay = Layout::new(n, [1.0; 3], Vec3::zeros(), periodic, &[]);
            for a in 0..3 {
                for i in 0..n[0] {
                    for j in 0..n[1] {
                        let rf = lay.row_faces(a, i, j);
                        for k in 0..n[2] {
                            assert_eq!(rf.at(k), lay.cell_faces(a, [i, j, k]), "{n:?} {a}");
                        }
                    }
                }
                let d = lay.fd[a];
                for q0 in 0..d[0] {
                    for q1 in 0..d[1] {
                        let rc = lay.row_cells(a, q0, q1);
                        for k in 0..d[2] {
                            assert_eq!(rc.at(k), lay.face_cells(a, [q0, q1, k]), "{n:?} {a}");
                        }
                    }
                }
            }
        }
    }
}
