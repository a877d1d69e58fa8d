//! A voxel classification of the box around a closed mesh: each cell is wholly outside,
//! wholly inside, or touched by the surface. It answers "is this point inside?" in a few
//! nanoseconds for all but the cells along the surface, where the exact (pseudo-normal)
//! test of parry is still needed.
//!
//! Built by marking every cell that a triangle's bounding box overlaps, then flood-filling
//! the unmarked cells through their faces: two face-adjacent unmarked cells are on the same
//! side of the surface (the segment between their centres lies in the two cells, and a
//! surface point on it would have marked one of them), so one exact test per connected
//! region classifies the whole region.

use parry3d_f64::math::Vector;

/// Most cells of a grid (1 byte each).
const MAX_CELLS: usize = 1 << 21;

/// What a cell of the grid is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Label {
    /// Wholly outside the solid.
    Outside,
    /// Wholly inside the solid.
    Inside,
    /// Touched by the surface (or by a triangle's bounding box): ask the mesh.
    Surface,
}

/// The cell labels over the mesh's box padded by one cell.
#[derive(Clone)]
pub(super) struct InsideGrid {
    lo: Vector,
    cell: f64,
    dims: [usize; 3],
    labels: Vec<Label>,
}

impl InsideGrid {
    /// The grid of the closed mesh with corners `lo`, `hi` and `triangles` (vertex
    /// triples); `inside` is the exact test, called once per connected region.
    pub(super) fn new(
        lo: Vector,
        hi: Vector,
        triangles: impl Iterator<Item = [Vector; 3]>,
        inside: impl Fn(Vector) -> bool,
    ) -> Self {
        let extent = hi - lo;
        let mut cell = (extent.x * extent.y * extent.z / MAX_CELLS as f64).cbrt();
        let dims = loop {
            // One cell of padding on each side.
            let dims = [extent.x, extent.y, extent.z].map(|e| (e / cell).ceil() as usize + 2);
            if dims.iter().product::<usize>() <= MAX_CELLS {
                break dims;
            }
            cell *= 1.1;
        };
        let lo = lo - Vector::splat(cell);
        let mut labels: Vec<Option<Label>> = vec![None; dims.iter().product()];
        let index = |i: [usize; 3]| (i[2] * dims[1] + i[1]) * dims[0] + i[0];
        // Cells a little beyond each triangle's box, so that a point on a cell boundary
        // marks both cells sharing it.
        let slack = 1e-9 * cell;
        let cell_of = |x: f64, k: usize| ((x / cell).floor().max(0.0) as usize).min(dims[k] - 1);
        for [a, b, c] in triangles {
            let tlo = a.min(b).min(c) - lo - Vector::splat(slack);
            let thi = a.max(b).max(c) - lo + Vector::splat(slack);
            let (i0, i1) = (
                [0, 1, 2].map(|k| cell_of(tlo[k], k)),
                [0, 1, 2].map(|k| cell_of(thi[k], k)),
            );
            for z in i0[2]..=i1[2] {
                for y in i0[1]..=i1[1] {
                    for x in i0[0]..=i1[0] {
                        labels[index([x, y, z])] = Some(Label::Surface);
                    }
                }
            }
        }
        let mut stack = Vec::new();
        for start in 0..labels.len() {
            if labels[start].is_some() {
                continue;
            }
            let [x, y, z] = [
                start % dims[0],
                start / dims[0] % dims[1],
                start / (dims[0] * dims[1]),
            ];
            let centre = lo + Vector::new(x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5) * cell;
            let label = if inside(centre) {
                Label::Inside
            } else {
                Label::Outside
            };
            labels[start] = Some(label);
            stack.push([x, y, z]);
            while let Some(i) = stack.pop() {
                for k in 0..3 {
                    for up in [false, true] {
                        let mut j = i;
                        match up {
                            true if i[k] + 1 < dims[k] => j[k] += 1,
                            false if i[k] > 0 => j[k] -= 1,
                            _ => continue,
                        }
                        let n = index(j);
                        if labels[n].is_none() {
                            labels[n] = Some(label);
                            stack.push(j);
                        }
                    }
                }
            }
        }
        Self {
            lo,
            cell,
            dims,
            labels: labels
                .into_iter()
                .map(|l| l.unwrap_or(Label::Surface))
                .collect(),
        }
    }

    /// The label of the cell holding `p` (outside the grid: `Outside`).
    pub(super) fn label(&self, p: Vector) -> Label {
        let mut index = 0;
        for k in (0..3).rev() {
            let i = ((p[k] - self.lo[k]) / self.cell).floor();
            if !(i >= 0.0 && i < self.dims[k] as f64) {
                return Label::Outside;
            }
            index = index * self.dims[k] + i as usize;
        }
        self.labels[index]
    }
}
